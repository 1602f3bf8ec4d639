"""play.py --viewer web in a real headless browser (Debian's Chromium, driven by Playwright), on the CPU.

The pretrained go2_multiview student (GRU, both cameras) plays 2 gap worlds, served from a thread on
localhost; the page is read as a person sees it: the 3D view renders the scene, both depth images are
the ones the policy receives (pixel for pixel), the status line counts the steps, and pause / resume,
single step, reset, the followed world, remote dropout and R_s act on the env. Then two pages at once,
a clean stop (loop thread joined, port free), a stop on the last page's close (--exit_on_close),
Ctrl-C on `play.py --viewer web` of the teacher, and the errors for a bad or busy port.

Without Chromium (or viser, Playwright) the browser tests skip locally and fail under CI (CI=true).
"""

import _thread
import base64
import os
import re
import shutil
import socket
import threading
import time

import cv2
import numpy as np
import pytest
import torch

from legged_gym.scripts import play

CI = bool(os.environ.get("CI"))
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
# Software WebGL (SwiftShader) in new headless mode; no background traffic towards a closed network.
BROWSER_ARGS = ["--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run"]
TIMEOUT_S = 30.0


def _need(module: str):
    """The module, or a skip (locally) / a failure (CI) that says what to install."""
    try:
        return __import__(module, fromlist=["_"])
    except ImportError:
        message = f"{module} is missing: pip install -e '.[test]'"
        if CI:
            pytest.fail(message)
        pytest.skip(message)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(condition, what: str, timeout: float = TIMEOUT_S):
    """`condition()`'s first value that is not None or False, polled for `timeout` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value is not None and value is not False:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


@pytest.fixture(scope="module")
def driver():
    return _need("legged_gym.viewer.driver")


@pytest.fixture(scope="module")
def browser():
    sync_api = _need("playwright.sync_api")
    if not os.path.exists(CHROMIUM):
        message = f"no Chromium at {CHROMIUM}: apt-get install chromium (.ci/run does)"
        if CI:
            pytest.fail(message)
        pytest.skip(message)
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def student():
    """(env, policy, base positions (N, 3) right after the env's reset) of the pretrained combined-vision
    student on 2 gap worlds."""
    args = play.play_parser().parse_args(["--task", "go2_multiview", "--load_run", "pretrained/go2_multiview",
                                          "--device", "cpu", "--num_envs", "2", "--terrain", "gap",
                                          "--difficulty", "0.5"])
    env, _, policy, _ = play.make_env_and_policy(args)
    assert policy.kind == "student" and policy.cameras == ("ego", "exo")
    return env, policy, env.base_pos.clone()


def serve_in_thread(driver, env, policy, **kwargs):
    """(viewer, stop event, loop thread): a WebViewer on a free port, started paused, run in a thread."""
    viewer = driver.WebViewer(env, policy, free_port(), paused=True, **kwargs)
    stop = threading.Event()
    thread = threading.Thread(target=viewer.run, args=(stop,), daemon=True)
    thread.start()
    return viewer, stop, thread


@pytest.fixture(scope="module")
def served(driver, student):
    env, policy, _ = student
    viewer, stop, thread = serve_in_thread(driver, env, policy)
    yield viewer
    stop.set()
    thread.join(TIMEOUT_S)
    viewer.close()


def open_page(browser, url: str):
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.set_default_timeout(TIMEOUT_S * 1000)
    page.goto(url)
    page.locator("p", has_text=re.compile(r"^step \d+")).wait_for()
    return page


@pytest.fixture(scope="module")
def page(browser, served):
    page = open_page(browser, served.url)
    yield page
    page.close()


def status(page) -> dict:
    """The status line as the page shows it."""
    text = page.locator("p", has_text=re.compile(r"^step \d+")).inner_text()
    out = {"step": int(re.search(r"step (\d+)", text)[1]), "paused": "(paused)" in text,
           "world": int(re.search(r"world (\d+) of", text)[1]),
           "base": np.array(re.search(r"base (\S+) (\S+) (\S+) m", text).groups(), float)}
    radio = re.search(r"b_t (\d), dropout (\w+), R_s (\S+) m", text)
    if radio:
        out.update(b_t=int(radio[1]), dropout=radio[2], rs=float(radio[3]))
    return out


def wait_for_step(page, step: int) -> dict:
    return wait_until(lambda: (s := status(page))["step"] == step and s, f"step {step} on the page")


def button(page, name: str):
    return page.get_by_role("button", name=name, exact=True)


def pause(page):
    if not status(page)["paused"]:
        button(page, "Pause").click()
    wait_until(lambda: status(page)["paused"], "the paused status")


def depth_images(page) -> list:
    """The depth images on the page, decoded from the PNG bytes the page holds (RGB)."""
    encoded = page.evaluate("""() => Promise.all(Array.from(document.querySelectorAll("img[src^='blob:']"))
        .map(async img => { const bytes = new Uint8Array(await (await fetch(img.src)).arrayBuffer());
                            let s = ""; for (const b of bytes) s += String.fromCharCode(b); return btoa(s); }))""")
    decoded = [cv2.imdecode(np.frombuffer(base64.b64decode(e), np.uint8), cv2.IMREAD_COLOR) for e in encoded]
    return [cv2.cvtColor(img, cv2.COLOR_BGR2RGB) for img in decoded]


def expected_depth(env, policy, world: int) -> list:
    """What the page must show for `world`: video.depth_slots, one labelled image each, as the panel makes them."""
    from legged_gym.utils.video import depth_slots, panel_column
    from legged_gym.viewer.page import DEPTH_ROWS

    shape = tuple(env.images.shape[-2:])
    return [panel_column([(np.zeros(shape) if img is None else img, label, color)], DEPTH_ROWS)
            for img, label, color in depth_slots(env, policy.cameras, world)]


def assert_depth_shown(page, env, policy, world: int):
    def same():
        shown = depth_images(page)
        return len(shown) == 2 and all(np.array_equal(a, b) for a, b in zip(shown, expected_depth(env, policy, world)))
    wait_until(same, f"world {world}'s ego and exo images on the page")


def canvas_pixels(page) -> np.ndarray:
    png = page.locator("canvas").first.screenshot()
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)


def test_the_mirror_holds_the_camera_poses_of_its_world(student):
    """The frustums are drawn where the followed world's depth images are taken from: the exo camera at
    the base plus that world's perturbed offset, in its perturbed orientation."""
    from legged_gym.sim.mirror import WorldMirror

    env, _, _ = student
    env.depth.exo_pose.set_radius(0.3)  # every world a different pose
    mirror = WorldMirror(env.scene, world=1)
    mirror.sync()
    exo, pose = env.scene.exo_camera, env.depth.exo_pose
    np.testing.assert_allclose(mirror.data.cam_xpos[exo], (env.base_pos[1] + pose.offset[1]).numpy(), atol=1e-5)
    np.testing.assert_allclose(mirror.data.cam_xmat[exo].reshape(3, 3), pose.rotation[1].numpy(), atol=1e-5)
    assert not torch.allclose(pose.offset[0], pose.offset[1])
    env.depth.exo_pose.set_radius(0.0)


class OneTurn(threading.Event):
    """A stop event that lets WebViewer.run make exactly one turn of its loop."""

    def __init__(self):
        super().__init__()
        self.asked = 0

    def is_set(self) -> bool:
        self.asked += 1
        return self.asked > 1


def test_a_pause_after_the_last_frame_reaches_the_status_line(driver, student):
    """A Pause click that lands after the loop drew its last running frame (here: before the loop's
    turn) is redrawn by that turn: the status says paused, with no step made. Before the fix the page
    kept "N steps/s" until something else changed, and the next Pause click found no such button."""
    env, policy, _ = student
    viewer = driver.WebViewer(env, policy, free_port(), paused=False)
    try:
        assert "(paused)" not in viewer.panel.status.content
        viewer.panel._toggle_pause()  # as viser's thread does on a click
        viewer.run(OneTurn())
        assert "(paused)" in viewer.panel.status.content and viewer.steps == 0
        assert viewer.panel.pause.label == "Resume"
    finally:
        viewer.close()


# ---- the page ---------------------------------------------------------------------------------------
def test_the_page_renders_the_scene_and_both_depth_images(page, student):
    env, policy, _ = student
    pause(page)  # a still frame to compare with the env
    view = wait_until(lambda: px if (px := canvas_pixels(page)).std() > 20 else None, "the 3D view to render")
    colours = len(np.unique(view.reshape(-1, 3) // 16, axis=0))
    assert colours > 20, f"the 3D view has {colours} colours: not a scene"  # terrain, robot, goals, frustums
    assert_depth_shown(page, env, policy, world=0)
    ego, exo = depth_images(page)
    assert ego.shape == exo.shape == (116, 174, 3) and ego.std() > 20  # a real depth image, 2 × 58 × 87


def test_pause_step_and_reset_act(page, served, student):
    env, policy, reset_base = student
    pause(page)
    button(page, "Resume").click()  # it runs: the steps count up
    first = status(page)["step"]
    wait_until(lambda: status(page)["step"] >= first + 5, "the steps to count up while running")
    button(page, "Pause").click()
    wait_until(lambda: status(page)["paused"] and button(page, "Resume").is_visible(), "the pause")
    before = status(page)
    time.sleep(0.3)
    assert status(page)["step"] == before["step"] == served.steps  # paused: nothing moves
    button(page, "Step").click()
    after = wait_for_step(page, before["step"] + 1)
    time.sleep(0.3)
    assert status(page)["step"] == before["step"] + 1  # exactly one step per click
    assert np.abs(after["base"] - before["base"]).max() > 1e-3  # the robot moved (mm on the page)
    np.testing.assert_allclose(after["base"], env.base_pos[0].numpy(), atol=1e-3)

    button(page, "Reset").click()
    reset = wait_for_step(page, 0)
    np.testing.assert_allclose(reset["base"], reset_base[0].numpy(), atol=1e-3)  # back at the spawn
    torch.testing.assert_close(env.base_pos, reset_base)
    hidden = policy.model.get_hidden_state()
    assert hidden is None or not hidden[0].any()  # the GRU starts over with its episode
    assert served.steps == 0 and reset["paused"]


def test_world_dropout_and_rs_controls_act_on_the_env(page, served, student):
    env, policy, _ = student
    pause(page)
    field = page.get_by_label("World", exact=True)
    field.fill("1")
    field.press("Enter")
    shown = wait_until(lambda: (s := status(page))["world"] == 1 and s, "world 1 on the page")
    assert served.mirror.world == 1
    np.testing.assert_allclose(shown["base"], env.base_pos[1].numpy(), atol=1e-3)
    assert_depth_shown(page, env, policy, world=1)

    for mode, b_t in (("full", 0), ("off", 1)):
        page.get_by_label("Remote dropout", exact=True).click()
        page.get_by_role("option", name=mode, exact=True).click()
        wait_until(lambda mode=mode: status(page)["dropout"] == mode, f"dropout {mode} on the page")
        assert env.dropout.cfg.mode == mode and bool(env.dropout.connected.all()) == bool(b_t)
        start = status(page)["step"]
        steps = env.cfg.depth.update_interval + env.cfg.depth.latency_steps  # the next frame, delivered
        for _ in range(steps):
            button(page, "Step").click()
        wait_for_step(page, start + steps)
        assert status(page)["b_t"] == b_t and (env.remote_flag[:, 0] == b_t).all()
        assert_depth_shown(page, env, policy, world=1)  # "exo: DROPPED", black, then the image again

    slider = page.get_by_role("slider")
    for key, radius in (("End", 1.0), ("Home", 0.0)):
        slider.press(key)
        wait_until(lambda radius=radius: status(page)["rs"] == radius, f"R_s {radius} on the page")
        pose = env.depth.exo_pose
        assert (pose.radius == radius).all()
        displacement = (pose.offset - pose.nominal_offset).norm(dim=1)
        assert (displacement <= radius + 1e-6).all() and ((displacement > 0).all() or radius == 0)


def test_a_second_page_does_not_break_the_first(page, browser, served):
    pause(page)
    second = open_page(browser, served.url)
    start = status(page)["step"]
    assert status(second)["step"] == start
    button(second, "Step").click()  # the controls are shared: both pages see the step
    wait_for_step(page, start + 1)
    wait_for_step(second, start + 1)
    second.close()
    time.sleep(0.5)
    button(page, "Step").click()  # the first page still drives the rollout and sees it
    wait_for_step(page, start + 2)
    assert len(served.server.get_clients()) == 1


# ---- stopping ---------------------------------------------------------------------------------------
def test_the_server_stops_cleanly(driver, student):
    env, policy, _ = student
    viewer, stop, thread = serve_in_thread(driver, env, policy)
    time.sleep(0.2)
    stop.set()
    thread.join(TIMEOUT_S)
    assert not thread.is_alive()
    viewer.close()
    driver.check_port(viewer.port)  # free again: nothing listens on it


def test_exit_on_close_stops_when_the_last_page_closes(driver, browser, student, monkeypatch):
    env, policy, _ = student
    # a reload on the suite's two loaded cores (two test workers, Chromium) has taken over the 5 s grace
    monkeypatch.setattr(driver, "EXIT_GRACE_S", 15.0)
    viewer, stop, thread = serve_in_thread(driver, env, policy, exit_on_close=True)
    page = open_page(browser, viewer.url)
    page.reload()  # a reload is not a close
    page.locator("p", has_text=re.compile(r"^step \d+")).wait_for()
    time.sleep(driver.EXIT_GRACE_S + 0.5)
    assert thread.is_alive()
    page.close()
    thread.join(driver.EXIT_GRACE_S + TIMEOUT_S)
    assert not thread.is_alive() and not stop.is_set()
    viewer.close()
    driver.check_port(viewer.port)


def test_ctrl_c_stops_play_web_cleanly(driver, monkeypatch, capsys):
    """play.py --viewer web on the teacher (no cameras), in this (the main) thread; Ctrl-C once it serves."""
    run = driver.WebViewer.run

    def interrupted_run(self, stop):
        """The loop, with a Ctrl-C once it has stepped (and `stop` after 60 s: a lost one fails, not hangs)."""
        threading.Thread(target=lambda: (wait_until(lambda: self.steps > 0, "a step", 60), _thread.interrupt_main()),
                         daemon=True).start()
        fallback = threading.Timer(60.0, stop.set)
        fallback.start()
        try:
            return run(self, stop)
        finally:
            fallback.cancel()

    monkeypatch.setattr(driver.WebViewer, "run", interrupted_run)
    port = free_port()
    steps = play.main(["--viewer", "web", "--port", str(port), "--device", "cpu", "--num_envs", "1",
                       "--load_run", "pretrained/go2_parkour_teacher", "--terrain", "gap"])
    assert steps > 0  # it ran (not paused) until the Ctrl-C
    out = capsys.readouterr().out
    assert f"serving http://localhost:{port}" in out and f"ssh -L {port}:localhost:{port}" in out
    assert "Ctrl-C: stopping" in out
    driver.check_port(port)


# ---- errors -----------------------------------------------------------------------------------------
def test_a_busy_port_is_a_one_line_error(driver):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(SystemExit) as err:  # refused before any env is built
            play.main(["--viewer", "web", "--port", str(port), "--device", "cpu"])
    assert str(err.value) == f"error: port {port} is in use"


@pytest.mark.parametrize("argv, message", [(["--port", "0"], "a port is in 1…65535, got 0"),
                                           (["--port", "abc"], "argument --port: not a whole number: 'abc'"),
                                           (["--viewer", "vr"], "invalid choice: 'vr'")])
def test_a_bad_port_or_viewer_is_a_usage_error(argv, message, capsys):
    with pytest.raises(SystemExit):
        play.play_parser().parse_args(argv)
    err = capsys.readouterr().err
    assert message in err and "_port" not in err


def test_recording_flags_are_refused_with_the_web_viewer(tmp_path):
    with pytest.raises(SystemExit, match="--video: for a recorded rollout; --viewer web shows a live one"):
        play.main(["--viewer", "web", "--video", str(tmp_path / "x.mp4"), "--device", "cpu"])
