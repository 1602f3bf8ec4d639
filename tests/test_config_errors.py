"""Bad values of train.py's --set and --env_set (and evaluate.py's --set), --load_run or --checkpoint without
--resume, and slim_checkpoint.py's --steps below 1 or a negative --atol: each is one line and a non-zero exit
before anything is built. They were a traceback deep in rsl-rl, the network constructors or the terrain
generators, or were ignored (a run from scratch, a float16 check over no step)."""

import copy
import os
import subprocess
import sys

import pytest
from test_output_paths import TEACHER, _one_line_error

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import evaluate, slim_checkpoint, train
from legged_gym.utils import checkpoints
from legged_gym.utils.config import set_value
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import check_train_cfg

TEACHER_ARGS = ["--task", "go2_parkour_teacher", "--num_envs", "2", "--device", "cpu", "--max_iterations", "1"]
STUDENT_ARGS = ["--task", "go2_multiview_ego", "--num_envs", "2", "--device", "cpu", "--max_iterations", "1"]
TYPES = "parkour, hurdle, flat, step, gap, demo"


@pytest.fixture(autouse=True)
def log_root(tmp_path, monkeypatch):
    monkeypatch.setattr(checkpoints, "LOG_ROOT", str(tmp_path / "logs"))


@pytest.mark.parametrize("assignment, message", [
    ("terrain.num_rows=abc", "terrain.num_rows must be a whole number ≥ 1, got 'abc'"),
    ("terrain.num_cols=0", "terrain.num_cols must be a whole number ≥ 1, got 0"),
    ("terrain.horizontal_scale=0", "terrain.horizontal_scale must be a number > 0 (m), got 0"),
    ("terrain.y_range=0.4", "terrain.y_range must be [lo, hi] (m) with lo ≤ hi, got 0.4"),
    ('terrain.proportions={"lava": 1}', f"terrain.proportions must be a {{type: share}} dict over {TYPES}"),
    ("terrain.only_type=stairs", f"terrain.only_type must be one of {TYPES}, got 'stairs'"),
    ("terrain.difficulty=2", "terrain.difficulty must be a number in [0, 1], got 2"),
    ("terrain.seed=abc", "terrain.seed must be a whole number ≥ 0, got 'abc'"),
])
def test_a_terrain_key_whose_default_is_none_takes_what_its_preset_field_takes(assignment, message):
    _one_line_error(lambda: train.main(TEACHER_ARGS + ["--env_set", assignment]), message)


def test_a_negative_bound_on_first_frames_is_refused():
    _one_line_error(lambda: train.main(STUDENT_ARGS + ["--env_set", "depth.max_first_frames=-3"]),
                    "--env_set depth.max_first_frames: the most worlds a frame starts at once, 0 for no bound, got -3")


def test_a_negative_starting_level_is_refused():
    tiny = ["--env_set", "terrain.num_rows=1", "--env_set", "terrain.num_cols=1"]
    _one_line_error(lambda: train.main(TEACHER_ARGS + tiny + ["--env_set", "terrain.max_init_terrain_level=-1"]),
                    "terrain.max_init_terrain_level = -1 must be ≥ 0")


def test_an_unknown_env_assignment_is_refused_with_the_curriculum_on_too():
    """The curriculum places envs by level and never reads env_assignment; a typo there would surface only
    when the run is evaluated with the curriculum off."""
    _one_line_error(lambda: train.main(TEACHER_ARGS + ["--env_set", "terrain.env_assignment=by_row"]),
                    "terrain.env_assignment must be one of ('in_turn', 'by_column'), got 'by_row'")


@pytest.mark.parametrize("args, assignment, message", [
    (TEACHER_ARGS, "runner.num_steps_per_env=0", "runner.num_steps_per_env must be a whole number ≥ 1, got 0"),
    (STUDENT_ARGS, "algorithm.gradient_length=-5", "algorithm.gradient_length must be a whole number ≥ 1, got -5"),
    (TEACHER_ARGS, "algorithm.num_mini_batches=0", "algorithm.num_mini_batches must be a whole number ≥ 1, got 0"),
    (TEACHER_ARGS, "runner.save_interval=0", "runner.save_interval must be a whole number ≥ 1, got 0"),
    (TEACHER_ARGS, "algorithm.dagger_update_freq=0", "algorithm.dagger_update_freq must be a whole number ≥ 1, got 0"),
    (TEACHER_ARGS, "actor.hidden_dims=[]",
     "actor.hidden_dims must be a non-empty list of layer widths ≥ 1 (-1: the layer's input width), got []"),
    (STUDENT_ARGS, "student.hidden_dims=[0]", "student.hidden_dims must be a non-empty list of layer widths"),
    (TEACHER_ARGS, "algorithm.class_name=nope",
     "algorithm.class_name = 'nope' imports no class (not a name in rsl_rl); name one as module.path:ClassName"),
    (TEACHER_ARGS, "algorithm.class_name=rsl_rl_ext.algorithms.nope:PPOROA",
     "imports no class (No module named 'rsl_rl_ext.algorithms.nope')"),
    (STUDENT_ARGS, "student.class_name=rsl_rl_ext.modules.student:Nope",
     "imports no class (module 'rsl_rl_ext.modules.student' has no attribute 'Nope')"),
    (TEACHER_ARGS, 'actor.distribution_cfg={"class_name": "nope"}', "actor.distribution_cfg.class_name = 'nope'"),
    (STUDENT_ARGS, "algorithm.class_name=rsl_rl.algorithms:PPO",
     "algorithm.class_name = 'rsl_rl.algorithms:PPO' is no Distillation, which this task's "
     "'rsl_rl_ext.algorithms.dagger:DAgger' is: name a subclass of rsl_rl.algorithms.distillation.Distillation"),
    (TEACHER_ARGS, "actor.class_name=torch.nn:Linear", "actor.class_name = 'torch.nn:Linear' is no MLPModel"),
])
def test_a_training_value_rsl_rl_would_fail_on_is_refused_before_anything_is_built(args, assignment, message):
    _one_line_error(lambda: train.main(args + ["--set", assignment]), message)


def test_evaluate_checks_its_set_values_as_train_does(tmp_path):
    _one_line_error(lambda: evaluate.main(["--quick", "--teacher_check", TEACHER, "--device", "cpu", "--out",
                                           str(tmp_path), "--set", "actor.hidden_dims=[]"]),
                    "actor.hidden_dims must be a non-empty list of layer widths")


@pytest.mark.parametrize("flag, value", [("--load_run", "a_run"), ("--checkpoint", "5")])
def test_load_run_or_checkpoint_without_resume_is_refused_not_ignored(flag, value):
    _one_line_error(lambda: train.main(TEACHER_ARGS + [flag, value]),
                    f"{flag} only picks what --resume continues from: add --resume")


@pytest.mark.parametrize("steps", ["0", "-3"])
def test_slim_checkpoint_refuses_a_float16_check_over_no_step(steps, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        slim_checkpoint.main([TEACHER, str(tmp_path / "slim"), "--steps", steps])
    message = capsys.readouterr().err
    assert err.value.code == 2 and f"argument --steps: must be a positive integer, got {steps}" in message
    assert not (tmp_path / "slim").exists()


@pytest.mark.parametrize("atol", ["-0.1", "nan", "inf"])
def test_slim_checkpoint_refuses_a_tolerance_no_action_gap_can_meet(atol, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        slim_checkpoint.main([TEACHER, str(tmp_path / "slim"), "--atol", atol])
    assert err.value.code == 2 and f"argument --atol: must be a number ≥ 0, got {atol}" in capsys.readouterr().err
    assert not (tmp_path / "slim").exists()


@pytest.mark.parametrize("flag, assignment, message", [
    ("--env_set", "terrain.num_rows=abc", "error: terrain.num_rows must be a whole number ≥ 1, got 'abc'"),
    ("--set", "runner.num_steps_per_env=0", "error: runner.num_steps_per_env must be a whole number ≥ 1, got 0"),
])
def test_the_script_prints_the_line_and_no_traceback(flag, assignment, message, tmp_path):
    """As a user runs train.py: the line last on stderr, exit status 1, no traceback."""
    env = {**os.environ, "LEGGED_GYM_LOG_ROOT": str(tmp_path / "logs"), "PYTHONPATH": LEGGED_GYM_ROOT_DIR}
    script = os.path.join(LEGGED_GYM_ROOT_DIR, "legged_gym", "scripts", "train.py")
    done = subprocess.run([sys.executable, script, *TEACHER_ARGS, flag, assignment], env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.splitlines()[-1] == message


def test_the_training_benchmark_checks_its_set_values_as_train_does(tmp_path):
    """benchmarks/bench_train.py (and bench_student.py through it): a bad --set is one line, no traceback."""
    env = {**os.environ, "PYTHONPATH": LEGGED_GYM_ROOT_DIR}
    script = os.path.join(LEGGED_GYM_ROOT_DIR, "benchmarks", "bench_train.py")
    for assignment, message in (("algorithm.nope=1", "error: --set: algorithm.nope: the config has no such key"),
                                ("runner.num_steps_per_env=0",
                                 "error: --set: runner.num_steps_per_env must be a whole number ≥ 1, got 0")):
        done = subprocess.run([sys.executable, script, "--device", "cpu", "--num_envs", "2", "--set", assignment],
                              env=env, capture_output=True, text=True, timeout=600, cwd=tmp_path)
        assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
        assert done.stderr.splitlines()[-1] == message


def test_the_update_profile_refuses_a_student_task(tmp_path):
    """benchmarks/profile_update.py profiles PPO's minibatch updates: a DAgger task is one line, no env built."""
    env = {**os.environ, "PYTHONPATH": LEGGED_GYM_ROOT_DIR}
    script = os.path.join(LEGGED_GYM_ROOT_DIR, "benchmarks", "profile_update.py")
    done = subprocess.run([sys.executable, script, "--device", "cpu", "--num_envs", "2", "--task", "go2_multiview_ego"],
                          env=env, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.splitlines()[-1] == ("error: go2_multiview_ego trains by DAgger; bench_train.py times a "
                                            "student's update by part")


def test_a_class_of_the_registered_family_passes_the_check():
    """rsl-rl's PPO is the family of the teacher's PPOROA: naming it is a choice, not a typo."""
    _, registered = task_registry.get_cfgs("go2_parkour_teacher")
    chosen = copy.deepcopy(registered)
    set_value(chosen, "algorithm.class_name", "rsl_rl.algorithms:PPO")
    check_train_cfg(chosen, registered)
    set_value(chosen, "actor.distribution_cfg", {"class_name": "rsl_rl.modules:BetaDistribution"})
    check_train_cfg(chosen, registered)  # any of rsl-rl's distributions may replace the Gaussian
    set_value(chosen, "algorithm.class_name", "rsl_rl.algorithms:Distillation")
    with pytest.raises(ValueError, match="is no PPO"):
        check_train_cfg(chosen, registered)


@pytest.mark.parametrize("script, args, typo", [(train, ["--task", "go2_parkour_teacher"], "--num_env"),
                                                (evaluate, ["--table", "--quick"], "--num_env"),
                                                (slim_checkpoint, [TEACHER, "slim"], "--ste")])
def test_a_flag_abbreviation_is_a_usage_error_not_the_flag(script, args, typo, capsys):
    """argparse took --num_env for --num_envs: a typo ran as the flag it resembles."""
    with pytest.raises(SystemExit) as err:
        script.main(args + [typo, "2"])
    message = capsys.readouterr().err
    assert err.value.code == 2 and f"unrecognized arguments: {typo} 2" in message


@pytest.mark.parametrize("script, seed", [(train, "-1"), (evaluate, str(2**32)), (evaluate, "abc")])
def test_a_seed_numpy_cannot_take_is_a_usage_error(script, seed, capsys):
    """It was numpy's "Seed must be between 0 and 2**32 - 1", after the env's terrain had started to build."""
    args = ["--task", "go2_parkour_teacher"] if script is train else ["--table", "--quick"]
    with pytest.raises(SystemExit) as err:
        script.main(args + ["--seed", seed])
    message = capsys.readouterr().err
    assert err.value.code == 2 and "argument --seed:" in message and seed in message
