"""Training killed where it stands: SIGKILL at a random control step or inside a checkpoint write, and
a second Ctrl-C. Each child process trains the teacher on the CPU with 4 envs (24-step iterations),
writing the latest checkpoint after every iteration, and ends itself at the chosen point; the run then
resumes in this process from its last checkpoint, having lost at most the iteration in progress, with
the same config and counters (the iteration, the env's step count and terrain levels, the optimisers'
states)."""

import json
import os
import random
import signal
import subprocess
import sys
import textwrap

import pytest
import torch

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import train as train_script
from legged_gym.utils import checkpoints

STEPS = 24  # the teacher's steps per iteration
ARGS = ["--task", "go2_parkour_teacher", "--num_envs", "4", "--device", "cpu", "--headless", "--seed", "5",
        "--experiment_name", "faults", "--set", "runner.latest_save_interval_s=0"]  # the latest: every iteration
RNG = random.Random(46)  # the kill points: random, the same on every run of the suite
KILL_STEP = RNG.randint(STEPS + 1, 2 * STEPS)  # a control step of iteration 1
KILL_WRITE = 3  # torch.save call k writes iteration k - 1's: iteration 2's, beside iteration 1's, the latest

# The child: train.py's main, its env's steps counted ("STEP n"); at the chosen point it ends itself.
CHILD = textwrap.dedent("""
    import os, signal, sys, torch
    from legged_gym.scripts import train
    mode, at, argv = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    real_setup, steps, writes = train.setup, [0], [0]

    def setup(args):
        runner, log_dir, iterations = real_setup(args)
        print("RUN", log_dir, flush=True)
        step = runner.env.step

        def counted(actions):
            steps[0] += 1
            print("STEP", steps[0], flush=True)
            if mode == "kill_at_step" and steps[0] == at:
                os.kill(os.getpid(), signal.SIGKILL)
            if mode == "ctrl_c_twice" and steps[0] == at:
                os.kill(os.getpid(), signal.SIGINT)
                os.kill(os.getpid(), signal.SIGINT)
            return step(actions)

        runner.env.step = counted
        return runner, log_dir, iterations

    save = torch.save

    def save_then_kill(obj, path):  # a checkpoint's temporary file written, not yet renamed into place
        save(obj, path)
        writes[0] += 1
        if mode == "kill_in_write" and writes[0] == at:
            os.kill(os.getpid(), signal.SIGKILL)

    train.setup, torch.save = setup, save_then_kill
    train.main(argv)
""")


def _child(tmp_path, mode: str, at: int) -> tuple[subprocess.CompletedProcess, str]:
    """Run the child; (its result, its run folder)."""
    env = {**os.environ, "LEGGED_GYM_LOG_ROOT": str(tmp_path / "logs"), "PYTHONPATH": LEGGED_GYM_ROOT_DIR}
    done = subprocess.run([sys.executable, "-c", CHILD, mode, str(at), *ARGS, "--max_iterations", "4"],
                          cwd=LEGGED_GYM_ROOT_DIR, env=env, capture_output=True, text=True, timeout=600)
    runs = [line.split(" ", 1)[1] for line in done.stdout.splitlines() if line.startswith("RUN ")]
    assert runs, done.stdout[-2000:] + done.stderr[-2000:]
    return done, runs[0]


def _config(run: str) -> dict:
    with open(os.path.join(run, "config.json")) as f:
        return json.load(f)


@pytest.mark.parametrize("mode, at, in_progress", [("kill_at_step", KILL_STEP, (KILL_STEP - 1) // STEPS),
                                                   ("kill_in_write", KILL_WRITE, KILL_WRITE - 1)])
def test_a_killed_run_resumes_from_its_last_checkpoint(tmp_path, monkeypatch, mode, at, in_progress):
    done, run = _child(tmp_path, mode, at)
    assert done.returncode == -signal.SIGKILL, done.stderr[-2000:]
    last = in_progress - 1  # only the iteration in progress is lost
    assert max(checkpoints.checkpoint_iterations(run)) == last
    saved = torch.load(os.path.join(run, f"model_{last}.pt"), weights_only=False)

    monkeypatch.setattr(checkpoints, "LOG_ROOT", str(tmp_path / "logs"))
    args = train_script.cli.train_parser().parse_args(ARGS + ["--max_iterations", "4", "--resume", "--load_run", run])
    runner, resumed, _ = train_script.setup(args)
    assert runner.current_learning_iteration == last + 1
    assert runner.env.common_step_counter == (last + 1) * STEPS  # the step-count schedules continue
    assert torch.equal(runner.env.level.cpu(), saved["env_state"]["terrain_level"].cpu())
    for name in ("optimizer", "estimator_optimizer", "adaptation_optimizer"):  # Adam's counts and moments
        loaded, kept = getattr(runner.alg, name).state_dict()["state"], saved[f"{name}_state_dict"]["state"]
        assert loaded.keys() == kept.keys() and all(torch.equal(loaded[k]["step"], kept[k]["step"]) for k in kept)
    before, now = _config(run), _config(resumed)
    assert now["resumed_from"] == os.path.join(run, f"model_{last}.pt")
    assert now["env_cfg"] == before["env_cfg"]
    flags = {k: before["train_cfg"]["runner"][k] for k in ("resume", "load_run")}  # what --resume sets
    assert {**now["train_cfg"], "runner": {**now["train_cfg"]["runner"], **flags}} == before["train_cfg"]


def test_a_second_ctrl_c_quits_at_once(tmp_path):
    done, run = _child(tmp_path, "ctrl_c_twice", STEPS + 6)
    assert done.returncode == -signal.SIGINT, done.stderr[-2000:]  # the default action: no save, no cleanup
    steps = [int(line.split()[1]) for line in done.stdout.splitlines() if line.startswith("STEP ")]
    assert steps[-1] == STEPS + 6  # not one step after
    assert done.stderr.count("SIGINT: stopping at the next control step") == 1
    assert "kept" not in done.stdout and checkpoints.checkpoint_iterations(run) == [0]
