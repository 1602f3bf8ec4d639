"""Every script checks its output paths before its work starts: a file where a folder is written, a
folder where a file is, or a path under a file is one line at once, not an error after the run."""

import os

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import evaluate, play, sim2sim, slim_checkpoint, train
from legged_gym.utils import checkpoints
from legged_gym.utils.outputs import check_folder

PRETRAINED = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained")
TEACHER = os.path.join(PRETRAINED, "go2_parkour_teacher")


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "hostname"
    path.write_text("a file, not a folder\n")
    return str(path)


def _one_line_error(call, *match: str):
    with pytest.raises(SystemExit) as err:
        call()
    message = str(err.value.code)
    assert message.startswith("error: ") and "\n" not in message and all(m in message for m in match), message


def test_evaluate_out_that_is_a_file(a_file):
    _one_line_error(lambda: evaluate.main(["--quick", "--teacher_check", TEACHER, "--device", "cpu", "--out", a_file]),
                    f"--out {a_file} is a file, not a folder")


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="no /proc here")
def test_evaluate_out_where_no_folder_can_be_made():
    """os.access grants root every folder, and /proc to anyone: the check makes (and removes) a folder."""
    _one_line_error(lambda: evaluate.main(["--quick", "--teacher_check", TEACHER, "--device", "cpu", "--out",
                                           "/proc/nope"]), "--out /proc/nope: nothing can be written in /proc")


def test_the_write_check_leaves_nothing_behind(tmp_path):
    check_folder(str(tmp_path / "out"), "--out")
    assert os.listdir(tmp_path) == []


def test_play_video_strip_and_export_paths(a_file, tmp_path):
    argv = ["--load_run", TEACHER, "--device", "cpu", "--headless", "--num_envs", "1", "--steps", "1"]
    folder = tmp_path / "a_folder.mp4"
    folder.mkdir()
    _one_line_error(lambda: play.main([*argv, "--video", str(folder)]), f"--video {folder} is a folder, not a file")
    _one_line_error(lambda: play.main([*argv, "--video", os.path.join(a_file, "play.mp4")]),
                    f"--video {a_file} is a file, not a folder")
    _one_line_error(lambda: play.main([*argv, "--video", str(tmp_path / "v.mp4"), "--strip",
                                       os.path.join(a_file, "strip.png")]), "--strip")


def test_sim2sim_out_video_and_strip(a_file, tmp_path):
    for flag, name in (("--out", "out.json"), ("--video", "v.mp4"), ("--strip", "s.png")):
        folder = tmp_path / name
        folder.mkdir()
        _one_line_error(lambda: sim2sim.main(["--policy", TEACHER, flag, str(folder)]),  # noqa: B023
                        f"{flag} {folder} is a folder, not a file")
    _one_line_error(lambda: sim2sim.main(["--policy", TEACHER, "--out", os.path.join(a_file, "r.json")]),
                    f"--out {a_file} is a file, not a folder")


def test_train_log_folder_under_a_file(a_file, monkeypatch):
    monkeypatch.setattr(checkpoints, "LOG_ROOT", a_file)
    _one_line_error(lambda: train.main(["--num_envs", "2", "--device", "cpu", "--max_iterations", "1"]),
                    "the log folder", f"{a_file} is a file, not a folder")


def test_slim_checkpoint_out_dir_that_is_a_file(a_file):
    _one_line_error(lambda: slim_checkpoint.main([TEACHER, a_file]), f"out_dir {a_file} is a file, not a folder")


@pytest.mark.parametrize("flag, value", [("--speed", "nan"), ("--speed", "inf"), ("--speed", "-1"),
                                         ("--seconds", "nan"), ("--seconds", "0")])
def test_sim2sim_refuses_a_speed_or_length_that_is_not_a_positive_number(flag, value, capsys):
    with pytest.raises(SystemExit) as err:
        sim2sim.sim2sim_parser().parse_args(["--policy", TEACHER, flag, value])
    assert err.value.code == 2 and f"argument {flag}: must be a number > 0, got {value}" in capsys.readouterr().err


@pytest.mark.parametrize("script, flag, path", [(play, "--video", "v.txt"), (sim2sim, "--video", "v.avi"),
                                                (sim2sim, "--strip", "s.gif"), (play, "--strip", "s.gif")])
def test_a_video_or_strip_path_of_another_format_is_refused_before_the_rollout(script, flag, path, tmp_path, capsys):
    parser = play.play_parser() if script is play else sim2sim.sim2sim_parser()
    with pytest.raises(SystemExit) as err:
        parser.parse_args(["--load_run" if script is play else "--policy", TEACHER, flag, str(tmp_path / path)])
    assert err.value.code == 2 and f"argument {flag}:" in capsys.readouterr().err
