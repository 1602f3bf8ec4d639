"""The loop of play.py --viewer web: the policy's rollout, live on a page that viser serves.

The env, the policy and the mirror are stepped in the caller's thread alone; the page's controls
queue requests (page.ControlPanel) that the loop applies between control steps. The rollout runs at
real time at most (one control step per env.dt). Ctrl-C stops the loop at its next turn and the server
with it (a second Ctrl-C raises KeyboardInterrupt at once); a closed page
leaves it serving (the next page opened picks up the live rollout) unless `exit_on_close`, which
stops once no page has been open for EXIT_GRACE_S (a reload is not a close).
"""

import contextlib
import math
import signal
import socket
import threading
import time

import torch
import viser

from legged_gym.sensors.dropout import DropoutMode
from legged_gym.sim.mirror import WorldMirror
from legged_gym.utils.video import GREEN, RED, depth_slots
from legged_gym.viewer.page import ControlPanel
from legged_gym.viewer.scene import GOAL_LIFT, MirrorScene

HOST = "localhost"  # reached from another machine through an SSH forward (README), never exposed
EXIT_GRACE_S = 5.0  # s without a page before --exit_on_close stops: a reload under load takes seconds
CAMERA_OFFSET = (-2.0, -2.0, 1.5)  # a new page's camera: behind the robot, to its right, above
EGO_COLOR = (60, 120, 255)


def check_port(port: int):
    """ValueError "port N is in use" if a server listens on it (checked as asyncio binds: SO_REUSEADDR,
    so a port left in TIME_WAIT by a stopped server counts as free)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            raise ValueError(f"port {port} is in use") from None


def _frustums(env, cameras) -> list:
    """(camera id, name, vertical fov in rad, aspect) of each depth camera the policy reads."""
    if not cameras:
        return []
    c = env.cfg.depth_camera
    return [(getattr(env.scene, f"{name}_camera"), name, math.radians(c.fovy_deg), c.width / c.height)
            for name in cameras]


class WebViewer:
    """A viser server on `port` showing one world of `env` (the page picks which) as `policy` drives
    every world; `paused` starts it paused (a test's first frame, or a look before the first step),
    `exit_on_close` has `run` return once the last page has closed."""

    def __init__(self, env, policy, port: int = 8080, paused: bool = False, exit_on_close: bool = False):
        check_port(port)
        self.server = viser.ViserServer(host=HOST, port=port, label="multiview-parkour", verbose=False)
        try:
            if self.server.get_port() != port:  # viser moves on to the next free port; we were asked for this one
                raise ValueError(f"port {port} is in use")
            self._build(env, policy, port, paused, exit_on_close)
        except BaseException:  # a half-built viewer (or a Ctrl-C meanwhile) leaves no server behind
            self.server.stop()
            raise

    def _build(self, env, policy, port: int, paused: bool, exit_on_close: bool):
        self.env, self.policy, self.port, self.exit_on_close = env, policy, port, exit_on_close
        self.exo = "exo" in policy.cameras
        self.mirror = WorldMirror(env.scene, world=0)
        self.scene = MirrorScene(self.server, self.mirror, env.cfg.env.num_goals, _frustums(env, policy.cameras))
        self.panel = ControlPanel(self.server, env.num_envs, tuple(env.images.shape[-2:]) if policy.cameras else None,
                                  env.dropout.cfg.mode if self.exo else None,
                                  float(env.depth.exo_pose.radius[0, 0]) if self.exo else None, paused)
        self.obs = env.get_observations()
        self.steps, self.rate, self._last_step = 0, 0.0, None
        camera = self.server.initial_camera  # a new page's view (and its "Reset View"): the robot at the origin
        camera.position, camera.look_at = CAMERA_OFFSET, (0.0, 0.0, 0.3)
        self.show()
        self.server.on_client_connect(self._connected)
        self.server.on_client_disconnect(self._disconnected)

    @property
    def url(self) -> str:
        return f"http://localhost:{self.port}"

    # ---- pages (viser's threads) -----------------------------------------------------------
    def _connected(self, client):
        print(f"[viewer] a page connected ({len(self.server.get_clients())} open)")

    def _disconnected(self, client):
        still = "" if self.exit_on_close else f"; still serving at {self.url}"
        print(f"[viewer] a page closed ({len(self.server.get_clients())} open){still}")

    # ---- the loop (the caller's thread) ----------------------------------------------------
    def run(self, stop: threading.Event):
        """Step and show until `stop` is set (or, with `exit_on_close`, the last page has closed)."""
        env, panel = self.env, self.panel
        due, seen, alone_since = time.perf_counter(), False, None
        while not stop.is_set():
            requests, single = panel.take()
            changed = self._apply(requests)
            if single or not panel.paused:
                self.step()
                changed = True
            if changed:
                self.show()
            if self.exit_on_close:
                open_now = bool(self.server.get_clients())
                seen |= open_now
                alone_since = None if open_now else alone_since or time.perf_counter()
                if seen and alone_since is not None and time.perf_counter() - alone_since > EXIT_GRACE_S:
                    print("[viewer] the last page closed: stopping")
                    return
            if panel.paused:
                self._last_step = None
                panel.wait(0.05)
            else:
                due = max(due + env.dt, time.perf_counter() - env.dt)  # real time, no catching up after a stall
                time.sleep(max(0.0, due - time.perf_counter()))

    def step(self):
        obs, _, dones, _ = self.env.step(self.policy.act(self.obs))
        self.policy.reset(dones.bool())  # a new episode starts from a zero recurrent state
        self.obs = obs
        self.steps += 1
        now = time.perf_counter()
        if self._last_step is not None:  # steps per second of wall time, smoothed (50 is real time)
            self.rate = 0.9 * self.rate + 0.1 / max(now - self._last_step, 1e-6)
        self._last_step = now

    def _apply(self, requests: dict) -> bool:
        """The page's requests onto the env; whether any was made."""
        env = self.env
        if "world" in requests:
            self.mirror.world = min(max(requests["world"], 0), env.num_envs - 1)
        if "dropout" in requests:
            env.dropout.set_mode(requests["dropout"])
        if "rs" in requests:
            env.depth.exo_pose.set_radius(requests["rs"])
        if requests.get("reset"):
            self.obs = env.reset()
            self.policy.reset(torch.ones(env.num_envs, dtype=torch.bool, device=env.device))
            self.steps = 0
        return bool(requests)

    def show(self):
        """Sync the mirror to the followed world and send the frame: scene, status, depth images."""
        env, w = self.env, self.mirror.world
        self.mirror.sync()
        goals = env.env_goals[w]
        ix, iy = env.scene.cell_index(goals[:, :2])
        lifted = torch.cat([goals[:, :2], env.scene.heights[env.tile_ids[w], ix, iy, None] + GOAL_LIFT], dim=1)
        goal_index = int(env.goal_idx[w])
        connected = bool(env.remote_flag[w, 0] > 0) if self.exo else True
        colors = [(GREEN if connected else RED) if name == "exo" else EGO_COLOR for name in self.policy.cameras]
        self.scene.update(lifted.cpu().numpy(), goal_index, colors)
        base = self.mirror.data.qpos[:3].copy()
        if self.panel.follow.value:
            self.scene.center(base)
        self.panel.show(self._status(w, goal_index, base), depth_slots(env, self.policy.cameras, w)
                        if self.policy.cameras else ())

    def _status(self, w: int, goal_index: int, base) -> str:
        env = self.env
        state = "paused" if self.panel.paused else f"{self.rate:.0f} steps/s"
        lines = [f"step {self.steps} ({state})", f"world {w} of {env.num_envs}",
                 f"t {float(env.episode_length_buf[w]) * env.dt:.2f} s, goals {goal_index}/{env.cfg.env.num_goals}",
                 "base {:.3f} {:.3f} {:.3f} m".format(*base)]
        if self.exo:
            lines.append(f"b_t {int(env.remote_flag[w, 0])}, dropout {DropoutMode.parse(env.dropout.cfg.mode).value}, "
                         f"R_s {float(env.depth.exo_pose.radius[w, 0]):.2f} m")
        return "  \n".join(lines)

    def close(self):
        self.server.stop()


def serve(env, policy, port: int = 8080, exit_on_close: bool = False, stop: threading.Event | None = None) -> int:
    """Serve the live rollout on `port` until Ctrl-C, `stop` or (with `exit_on_close`) the last page's
    close; stops the server cleanly either way. Returns the control steps played since the last reset."""
    viewer = WebViewer(env, policy, port, exit_on_close=exit_on_close)
    print(f"[viewer] serving {viewer.url}; from another machine: ssh -L {port}:localhost:{port} USER@HOST, "
          f"then open {viewer.url} there. Ctrl-C stops")
    stop = stop or threading.Event()
    try:
        with ctrl_c_sets(stop) as interrupted:
            viewer.run(stop)
        if interrupted.is_set():
            print("[viewer] Ctrl-C: stopping")
    except KeyboardInterrupt:  # the second Ctrl-C
        print("[viewer] Ctrl-C again: stopping at once")
    finally:
        viewer.close()
    return viewer.steps


@contextlib.contextmanager
def ctrl_c_sets(stop: threading.Event):
    """While the block runs in the main thread, Ctrl-C sets `stop` (and the event yielded) instead of raising
    KeyboardInterrupt, which, raised inside a finaliser (a Warp array's, say), is lost; the next Ctrl-C
    raises as usual. In another thread (no handler may be set there) it changes nothing."""
    interrupted = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield interrupted
        return

    def first_ctrl_c(signum, frame):
        interrupted.set()
        stop.set()
        signal.signal(signal.SIGINT, signal.default_int_handler)

    previous = signal.signal(signal.SIGINT, first_ctrl_c)
    try:
        yield interrupted
    finally:
        signal.signal(signal.SIGINT, previous)
