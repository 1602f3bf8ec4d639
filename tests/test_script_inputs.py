"""Bad input to the user-facing scripts is refused in one line (argparse's usage and error line, or
`error: ...`) before any env or physics is built: a run name that leaves its experiment's folder (by flag
or by --set), a run to load without --resume, a log
writer whose package is missing, an --out that is a folder, an endless physics step, a non-finite
camera shift, a rollout whose episode recorder cannot fit, a --versus run that does not exist, an
export's model file given for a checkpoint; and tools/web_viewer_screenshot.py finds its run and picture
from any working folder."""

import importlib.util
import os

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import deploy, play, sim2sim, sim_go2, train
from legged_gym.utils import checkpoints, cli
from test_output_paths import TEACHER, _one_line_error

TRAIN = ["--device", "cpu", "--num_envs", "2", "--max_iterations", "1"]
PLAY = ["--load_run", TEACHER, "--device", "cpu", "--headless", "--no_export", "--steps", "1"]


class Built(Exception):
    """Raised in place of building an env: a test reached it, so the refusal came too late."""


@pytest.fixture
def no_env(monkeypatch):
    """Building an env (train.py's, play.py's) fails the test: a refusal must come before it."""
    def built(*args, **kwargs):
        raise Built("an env was built before the refusal")

    monkeypatch.setattr(train.task_registry, "make_env", built)
    monkeypatch.setattr(play, "make_env_and_policy", built)


def _usage_error(parse, argv: list, message: str, capsys):
    with pytest.raises(SystemExit) as err:
        parse(argv)
    assert err.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize("name", ["../../../escape", "a/b", "/abs", ".", "..", ""])
def test_train_refuses_a_run_name_that_is_no_folder_name(name, tmp_path, monkeypatch, capsys, no_env):
    monkeypatch.setattr(checkpoints, "LOG_ROOT", str(tmp_path / "logs"))
    _usage_error(train.main, [*TRAIN, "--run_name", name],
                 f"argument --run_name: a run name is one folder name (no '/', not '.', '..' or empty), got {name!r}",
                 capsys)
    assert os.listdir(tmp_path) == []  # no run folder left behind


@pytest.mark.parametrize("assignment, message", [
    ("runner.run_name=../../escape", "runner.run_name is one folder name"),
    ("runner.experiment_name=../../escape", "runner.experiment_name is one folder name"),
    ("runner.experiment_name=", "runner.experiment_name is one folder name"),
    ("runner.load_run=/nonexistent", "runner.load_run = '/nonexistent' only picks what --resume continues from"),
    ("runner.checkpoint=5", "runner.checkpoint = 5 only picks what --resume continues from")])
def test_train_refuses_a_runner_set_that_the_flags_refuse(assignment, message, tmp_path, monkeypatch, no_env):
    """--set reaches the runner's keys past the flags' checks: the composed runner is checked as well."""
    monkeypatch.setattr(checkpoints, "LOG_ROOT", str(tmp_path / "logs"))
    _one_line_error(lambda: train.main([*TRAIN, "--set", assignment]), f"error: {message}")
    assert os.listdir(tmp_path) == []


def test_a_plain_run_name_is_taken():
    assert cli.train_parser().parse_args(["--run_name", "gap_v2.1"]).run_name == "gap_v2.1"


@pytest.mark.parametrize("flags, package", [(["--logger", "wandb"], "wandb"),
                                            (["--logger", "tensorboard"], "tensorboard"),
                                            (["--set", "runner.logger=neptune"], "neptune")])
def test_train_refuses_a_logger_whose_package_is_missing(flags, package, tmp_path, monkeypatch, no_env):
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == package else find_spec(name, *a))
    monkeypatch.setattr(checkpoints, "LOG_ROOT", str(tmp_path / "logs"))
    _one_line_error(lambda: train.main([*TRAIN, *flags]),
                    f"error: --logger {flags[1].split('=')[-1]} needs the {package} package (pip install {package})")
    assert os.listdir(tmp_path) == []  # no run folder with only a config.json


@pytest.mark.parametrize("script", [deploy, sim_go2])
def test_deploy_and_sim_go2_check_out_before_the_run(script, tmp_path):
    _one_line_error(lambda: script.main(["--policy", str(tmp_path / "policy.json"), "--out", str(tmp_path)]),
                    f"error: --out {tmp_path} is a folder, not a file")


@pytest.mark.parametrize("value", ["1e-300", "1e-6", "9.99e-6"])
def test_sim2sim_refuses_a_physics_step_too_small_to_end(value, capsys):
    _usage_error(sim2sim.sim2sim_parser().parse_args, ["--policy", "p.json", "--timestep", value],
                 f"argument --timestep: a physics step is at least 1e-05 s (2,000 per 20 ms control step), got {value}",
                 capsys)


@pytest.mark.parametrize("value", ["0", "-0.005", "nan", "inf"])
def test_sim2sim_still_refuses_a_physics_step_that_is_no_positive_number(value, capsys):
    _usage_error(sim2sim.sim2sim_parser().parse_args, ["--policy", "p.json", "--timestep", value],
                 f"argument --timestep: must be a number > 0, got {value}", capsys)


def test_sim2sim_takes_the_smallest_physics_step():
    assert sim2sim.sim2sim_parser().parse_args(["--policy", "p.json", "--timestep", "1e-5"]).timestep == 1e-5


@pytest.mark.parametrize("shift", [["nan", "0", "0"], ["0", "inf", "0"], ["0", "0", "nan"]])
def test_sim2sim_refuses_a_camera_shift_that_is_not_finite(shift, capsys):
    bad = next(v for v in shift if v != "0")
    _usage_error(sim2sim.sim2sim_parser().parse_args, ["--policy", "p.json", "--exo_shift", *shift],
                 f"argument --exo_shift: must be a finite number, got {bad}", capsys)
    assert sim2sim.sim2sim_parser().parse_args(["--policy", "p.json", "--exo_shift", "0", "-0.5", "1"]).exo_shift == [
        0.0, -0.5, 1.0]


@pytest.fixture
def export_folder(tmp_path):
    """<run>/exported/ with a teacher export's files (their contents are not read before the refusal)."""
    folder = tmp_path / "run" / "exported"
    folder.mkdir(parents=True)
    for name in ("teacher.json", "teacher.onnx", "teacher.pt"):
        (folder / name).write_text("{}\n")
    return folder


@pytest.mark.parametrize("name", ["teacher.onnx", "teacher.pt"])
def test_sim2sim_names_the_export_metadata_for_an_export_model_file(name, export_folder):
    _one_line_error(lambda: sim2sim.main(["--policy", str(export_folder / name)]),
                    f"error: --policy {export_folder / name} is a model file of an export, not a checkpoint: pass the "
                    f"export's metadata ({export_folder / 'teacher.json'}) or the run folder ({export_folder.parent})")
    assert sorted(os.listdir(export_folder)) == ["teacher.json", "teacher.onnx", "teacher.pt"]  # no exported/exported


def test_sim2sim_refuses_an_onnx_file_outside_an_export(tmp_path):
    onnx = tmp_path / "policy.onnx"
    onnx.write_text("")
    _one_line_error(lambda: sim2sim.main(["--policy", str(onnx)]),
                    f"error: --policy {onnx} is a model file of an export, not a checkpoint: pass the export's "
                    "metadata (its <name>.json)")


def test_play_refuses_a_rollout_whose_episode_recorder_cannot_fit(monkeypatch, no_env):
    monkeypatch.setattr(play, "free_memory_bytes", lambda device: 2**30)
    _one_line_error(lambda: play.main([*PLAY, "--steps", "1000000000000"]),
                    "error: --steps 1000000000000 × 1 env(s): the episode recorder would need ",
                    "(1,000,000,000,000 episodes) and cpu has 1.0 GiB free: pass a smaller --steps or --num_envs")
    play.check_recorder_fits(16, 1500, "cpu")  # an evaluation's size fits in 1 GiB


def test_play_versus_finds_both_checkpoints_before_the_first_rollout(tmp_path, no_env):
    _one_line_error(lambda: play.main([*PLAY, "--versus", "go2_parkour_teacher=/nonexistent"]),
                    "error: run '/nonexistent' not found")
    truncated = tmp_path / "model_1.pt"
    truncated.write_bytes(b"PK\x03\x04 not a whole checkpoint")
    _one_line_error(lambda: play.main([*PLAY, "--versus", f"go2_parkour_teacher={truncated}"]),
                    f"error: cannot read checkpoint {truncated}")
    student = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_multiview", "model_234.pt")
    _one_line_error(lambda: play.main([*PLAY, "--versus", f"go2_parkour_teacher={student}"]),
                    f"error: checkpoint {student} is a student checkpoint (trained for task 'go2_multiview'), but "
                    "this task plays a teacher")


@pytest.fixture
def screenshot_tool(monkeypatch, tmp_path):
    """tools/web_viewer_screenshot.py as a module, run from a folder outside the repository."""
    spec = importlib.util.spec_from_file_location(
        "web_viewer_screenshot", os.path.join(LEGGED_GYM_ROOT_DIR, "tools", "web_viewer_screenshot.py"))
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    monkeypatch.chdir(tmp_path)
    return tool


def test_the_screenshot_tool_finds_its_run_and_picture_from_another_folder(screenshot_tool, monkeypatch):
    pytest.importorskip("playwright")
    assert screenshot_tool.OUT == os.path.join(LEGGED_GYM_ROOT_DIR, "docs", "images", "web_viewer.png")

    def reached(args, cfgs, saved=None):  # in place of the env: the run found is the repository's
        raise Built(cfgs[2])

    monkeypatch.setattr(play, "make_env_and_policy", reached)
    with pytest.raises(Built) as found:
        screenshot_tool.main(["--out", "picture.png"])  # (the default, in docs/, is left alone)
    assert str(found.value) == os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_multiview", "model_234.pt")


def test_the_screenshot_tool_refuses_a_folder_out_and_a_missing_run(screenshot_tool, tmp_path, monkeypatch, no_env):
    _one_line_error(lambda: screenshot_tool.main(["--out", str(tmp_path)]),
                    f"error: --out {tmp_path} is a folder, not a file")
    monkeypatch.setattr(screenshot_tool, "RUN", str(tmp_path / "nope"))
    _one_line_error(lambda: screenshot_tool.main(["--out", "picture.png"]),
                    f"error: run '{tmp_path / 'nope'}' not found")
