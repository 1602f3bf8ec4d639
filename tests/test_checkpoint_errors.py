"""Bad checkpoints give one line and a non-zero exit in every script: a truncated file, and a file of
the wrong kind (a student where a teacher is asked for, a teacher where a student is)."""

import os
import shutil

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import evaluate, play, slim_checkpoint, train

PRETRAINED = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained")


@pytest.fixture(scope="module")
def truncated(tmp_path_factory):
    """The onboard-only student's run folder with its model_234.pt cut to its first 4 kB."""
    run = tmp_path_factory.mktemp("truncated")
    source = os.path.join(PRETRAINED, "go2_multiview_ego")
    shutil.copy(os.path.join(source, "config.json"), run / "config.json")
    with open(os.path.join(source, "model_234.pt"), "rb") as f:
        (run / "model_234.pt").write_bytes(f.read(4096))
    return str(run)


def _one_line_error(call, match: str):
    with pytest.raises(SystemExit) as exit_info:
        call()
    message = str(exit_info.value.code)
    assert message.startswith("error: ") and match in message and "\n" not in message, message


def test_a_truncated_checkpoint_is_one_line_in_every_script(truncated, tmp_path):
    match = "(truncated, or not a torch checkpoint)"
    _one_line_error(lambda: play.main(["--task", "go2_multiview_ego", "--load_run", truncated, "--device", "cpu",
                                       "--headless", "--num_envs", "1", "--steps", "1"]), match)
    _one_line_error(lambda: evaluate.main(["--quick", "--table", "--baseline", truncated, "--device", "cpu",
                                           "--out", str(tmp_path)]), match)
    _one_line_error(lambda: slim_checkpoint.main([truncated, str(tmp_path / "slim")]), match)
    _one_line_error(lambda: train.main(["--task", "go2_multiview_ego", "--resume", "--load_run", truncated,
                                        "--device", "cpu", "--num_envs", "2"]), match)


def test_a_student_as_teacher_and_a_teacher_as_student_are_named():
    student = os.path.join(PRETRAINED, "go2_multiview")
    _one_line_error(lambda: train.main(["--task", "go2_multiview", "--teacher", student, "--device", "cpu",
                                        "--num_envs", "2"]), "is a student checkpoint")
    _one_line_error(lambda: play.main(["--task", "go2_multiview", "--load_run",
                                       os.path.join(PRETRAINED, "go2_parkour_teacher"), "--device", "cpu", "--headless",
                                       "--num_envs", "1", "--steps", "1"]), "is a teacher checkpoint")


def test_a_run_of_an_unknown_task_is_named(tmp_path):
    """A run whose config.json names a task this install does not register (another fork's, a typo)."""
    import json

    run = tmp_path / "unknown"
    run.mkdir()
    source = os.path.join(PRETRAINED, "go2_multiview_ego")
    shutil.copy(os.path.join(source, "model_234.pt"), run / "model_234.pt")
    with open(os.path.join(source, "config.json")) as f:
        config = json.load(f)
    (run / "config.json").write_text(json.dumps({**config, "task": "go2_elsewhere"}))
    _one_line_error(lambda: slim_checkpoint.main([str(run), str(tmp_path / "slim")]), "unknown task 'go2_elsewhere'")
    _one_line_error(lambda: evaluate.main(["--quick", "--table", "--baseline", str(run), "--device", "cpu",
                                           "--out", str(tmp_path)]), "trained for task 'go2_elsewhere'")


def test_a_corrupt_state_dict_a_malformed_config_and_a_slim_into_its_own_folder_are_refused(tmp_path):
    """A checkpoint whose actor_state_dict is no dict, a config.json that is no object (or whose env_cfg is
    a list), a student task resumed from a teacher run, and slimming a run into its own folder (which would
    replace the full checkpoint) are each one line, and the run's files stay as they were."""
    import json

    import torch

    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    shutil.copy(os.path.join(PRETRAINED, "go2_parkour_teacher", "config.json"), corrupt / "config.json")
    torch.save({"actor_state_dict": 1}, corrupt / "model_0.pt")
    _one_line_error(lambda: evaluate.main(["--quick", "--teacher_check", str(corrupt), "--device", "cpu",
                                           "--out", str(tmp_path / "out")]), "its actor_state_dict is a int")
    _one_line_error(lambda: slim_checkpoint.main([str(corrupt), str(tmp_path / "slim")]), "not a state dict")
    torch.save({"actor_state_dict": {}, "iter": "x"}, corrupt / "model_0.pt")
    _one_line_error(lambda: train.main(["--resume", "--load_run", str(corrupt), "--device", "cpu", "--num_envs", "2"]),
                    "its iteration count is 'x', not a whole number")
    teacher_weights = torch.load(os.path.join(PRETRAINED, "go2_parkour_teacher", "model_3296.pt"), weights_only=False)
    name = next(iter(teacher_weights["actor_state_dict"]))
    teacher_weights["actor_state_dict"][name] = teacher_weights["actor_state_dict"][name] * float("nan")
    torch.save(teacher_weights, corrupt / "model_0.pt")
    _one_line_error(lambda: evaluate.main(["--quick", "--teacher_check", str(corrupt), "--device", "cpu",
                                           "--out", str(tmp_path / "out")]), f"its policy's {name} holds NaN")
    _one_line_error(lambda: train.main(["--set", "runner.max_iterations=-3", "--device", "cpu", "--num_envs", "2"]),
                    "runner.max_iterations must be a whole number ≥ 1, got -3")
    (tmp_path / "table.json").write_text(json.dumps({"header": 5, "rows": 5}))
    _one_line_error(lambda: evaluate.main(["--merge", str(tmp_path / "table.json"), "--out", str(tmp_path / "m")]),
                    "is not a result file of evaluate.py")

    for name, config in (("number", 5), ("listed", {"task": "go2_parkour_teacher", "env_cfg": [1]})):
        run = tmp_path / name
        run.mkdir()
        shutil.copy(os.path.join(PRETRAINED, "go2_multiview_ego", "model_234.pt"), run / "model_234.pt")
        (run / "config.json").write_text(json.dumps(config))
        _one_line_error(lambda r=run: slim_checkpoint.main([str(r), str(tmp_path / "slim")]), "its config.json")

    teacher = tmp_path / "teacher_run"
    shutil.copytree(os.path.join(PRETRAINED, "go2_multiview_ego"), teacher)
    before = (teacher / "model_234.pt").read_bytes()
    _one_line_error(lambda: slim_checkpoint.main([str(teacher), str(teacher)]), "is the checkpoint's own folder")
    assert (teacher / "model_234.pt").read_bytes() == before


@pytest.mark.parametrize("flags", [[], ["--fp32"]])
def test_a_slim_of_weights_that_fit_no_network_is_refused(tmp_path, flags):
    """A teacher whose saved layer has another width than its task builds: slim_checkpoint.py says so in
    one line (with --fp32 too, which skips the float16 check but not the load) and writes no model."""
    import torch

    misfit = tmp_path / "misfit"
    misfit.mkdir()
    shutil.copy(os.path.join(PRETRAINED, "go2_parkour_teacher", "config.json"), misfit / "config.json")
    saved = torch.load(os.path.join(PRETRAINED, "go2_parkour_teacher", "model_3296.pt"), weights_only=False)
    name = next(k for k, v in saved["actor_state_dict"].items() if v.dim() == 2)
    saved["actor_state_dict"][name] = saved["actor_state_dict"][name][:-1]
    torch.save(saved, misfit / "model_3296.pt")
    _one_line_error(lambda: slim_checkpoint.main([str(misfit), str(tmp_path / "slim"), "--steps", "2", *flags]),
                    f"size mismatch for {name}")
    assert not (tmp_path / "slim" / "model_3296.pt").exists()
