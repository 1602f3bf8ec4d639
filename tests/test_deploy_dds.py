"""The controller and the simulated Go2 as two processes over DDS on the loopback interface.

`deploy.py --sim` runs the controller in its own process and the simulated Go2 (sim_go2.py) in a second
one; they meet on a DDS domain of their own per test. The shipped teacher and the combined student are
exported by play.py into a tmp copy of their run folders. Checked: the teacher crosses a gap tile and
the student a step tile at difficulty 0.5 with the outcome sim2sim gives on the same tile and seed; a
remote stream cut mid-episode sets b_t = 0 with a zero remote image from the next frame on and the
student walks on; a state stream that stops (the episode's end, or a probe) brings the damping command
within the watchdog's deadline.
"""

import json
import os
import shutil
import subprocess
import sys
import zlib
from concurrent.futures import ThreadPoolExecutor

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import sim2sim

SCRIPTS = os.path.join(LEGGED_GYM_ROOT_DIR, "legged_gym", "scripts")
ENV = {**os.environ, "PYTHONPATH": LEGGED_GYM_ROOT_DIR, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
RUN_TIMEOUT_S = 600  # every wait is bounded: a hung process fails the test instead of the suite
MODELS = {"teacher": ("go2_parkour_teacher", "teacher.json"), "student": ("go2_multiview", "student.json")}


def domain_of(name: str) -> int:
    """A DDS domain of the test's own (10…209), so that two runs never hear each other."""
    return 10 + zlib.crc32(f"{name}{os.getpid()}".encode()) % 200


def _export(kind: str, root) -> str:
    model, metadata = MODELS[kind]
    run = root / model
    shutil.copytree(os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", model), run)
    subprocess.run([sys.executable, os.path.join(SCRIPTS, "play.py"), "--task", model, "--load_run", str(run),
                    "--headless", "--device", "cpu", "--num_envs", "1", "--steps", "1"],
                   env=ENV, check=True, capture_output=True, timeout=RUN_TIMEOUT_S)
    return str(run / "exported" / metadata)


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """{teacher, student}: the shipped models' exports, made by play.py side by side."""
    root = tmp_path_factory.mktemp("runs")
    with ThreadPoolExecutor(2) as pool:
        paths = dict(zip(MODELS, pool.map(lambda kind: _export(kind, root), MODELS)))
    return paths


def start_deploy(policy: str, out, name: str, *extra) -> subprocess.Popen:
    argv = [sys.executable, os.path.join(SCRIPTS, "deploy.py"), "--policy", policy, "--sim",
            "--domain", str(domain_of(name)), "--out", str(out), *extra]
    return subprocess.Popen(argv, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(process: subprocess.Popen, out) -> dict:
    try:
        log, _ = process.communicate(timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        log, _ = process.communicate()
        pytest.fail(f"deploy.py --sim did not end in {RUN_TIMEOUT_S} s:\n{log}")
    assert process.returncode == 0, log
    with open(out) as f:
        return {**json.load(f), "log": log}


def assert_damped_within(episode: dict, deadline: float):
    """After the simulated Go2's last state: damping commands from the watchdog's deadline on (within
    a control step and the transport), each with a valid CRC, and nothing else after the first."""
    arrivals = episode["after_state_stop"]
    damping = [a for a in arrivals if a["damping"]]
    assert damping and all(a["crc_ok"] for a in arrivals), arrivals
    first = damping[0]["after_s"]
    assert deadline <= first <= deadline + 0.25, arrivals
    assert all(a["damping"] for a in arrivals if a["after_s"] >= first)
    assert len(damping) >= 5  # held every control step (20 ms)


@pytest.mark.parametrize("kind, terrain, extra", [("teacher", "gap", ()), ("student", "step", ("--rd", "off"))])
def test_over_dds_the_episode_ends_as_in_sim2sim(exports, tmp_path, kind, terrain, extra):
    """The same tile and seed in both: sim2sim's episode (in this process, meanwhile) and the DDS one,
    which adds the controller's 2 s stand-up before the policy starts. When the episode is over the
    simulated Go2 falls silent, and the controller damps after --sim's state deadline, 1 s."""
    out = tmp_path / "run.json"
    process = start_deploy(exports[kind], out, f"outcome-{kind}", "--terrain", terrain, "--difficulty", "0.5",
                           "--seed", "1", *extra)
    (reference,) = sim2sim.main(["--policy", exports[kind], "--terrain", terrain, "--difficulty", "0.5",
                                 "--seed", "1", "--episodes", "1", *extra])
    run = finish(process, out)
    episode, controller = run["episode"], run["controller"]
    assert (episode["outcome"], episode["goals"]) == (reference.outcome, reference.goals), run["log"]
    assert episode["outcome"] == "all goals"
    assert controller["policy_start"] == pytest.approx(2.0) and controller["bad_crc"] == episode["bad_crc"] == 0
    policy_steps = episode["steps"] - int(round(2.0 / 0.02))
    assert abs(policy_steps - reference.steps) <= 0.1 * reference.steps  # the same pace, within 10%
    assert controller["reason"] == "no rt/lowstate for 1000 ms"
    assert_damped_within(episode, 1.0)


def test_a_cut_remote_stream_sets_b_t_to_zero_and_a_stopped_state_brings_damping(exports, tmp_path):
    """The student walks on its onboard camera after the remote stream is cut; then the state stream
    stops and the watchdog (0.5 s) damps."""
    out = tmp_path / "cut.json"
    cut_at, stop_at, deadline = 1.5, 3.5, 0.5
    run = finish(start_deploy(exports["student"], out, "cut", "--stand_s", "0.5", "--terrain", "step", "--rd", "off",
                              "--cut_remote_at", str(cut_at), "--stop_state_at", str(stop_at),
                              "--state_timeout", str(deadline), "--hold_s", "0.6"), out)
    with open(exports["student"]) as f:
        metadata = json.load(f)
    # a frame reaches the controller its latency after capture, so the last remote frame that arrives
    # before the cut was captured that long before it (20 ms under the paper's laws, 100 ms under the released)
    latency_s = metadata["depth"]["latency_steps"] * metadata["control_dt"]
    steps = [s for s in run["trace"] if s["phase"] == "policy" and s["fresh"]]  # the encoder's steps
    before = [s for s in steps if s["ego_stamp"] < cut_at - latency_s - 1e-9]
    after = [s for s in steps if s["ego_stamp"] >= cut_at - latency_s - 1e-9]
    assert len(before) >= 5 and len(after) >= 15
    assert all(s["b_t"] == 1.0 and not s["exo_zero"] for s in before)
    assert all(s["b_t"] == 0.0 and s["exo_zero"] for s in after)  # from the first frame delivered after the cut
    episode = run["episode"]
    assert episode["outcome"] == "state stopped"  # no fall on the onboard camera alone
    track, dt = episode["forward_m"], episode["track_dt"]
    assert track[-1] - track[int(cut_at / dt)] > 0.5  # still walking: over 0.5 m in the 2 s after the cut
    assert run["controller"]["reason"] == "no rt/lowstate for 500 ms"
    assert_damped_within(episode, deadline)
