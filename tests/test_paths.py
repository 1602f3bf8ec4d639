"""Paths in what the project writes and ships: relative to the repository, never a machine's."""

import json
import os
import re
import subprocess

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import evaluate

# An absolute path of a machine, or a file beside the repository (this file's own patterns excepted).
STRAY = re.compile(r"(?<![\w<.])/(work|root|home|tmp|Users)/|\.\./shared|\bshared/(reference|go2|seed|device)\b")
BINARY = (".pt", ".png", ".jpg", ".mp4", ".xz", ".onnx")


def _tracked_text_files():
    try:
        names = subprocess.run(["git", "ls-files"], cwd=LEGGED_GYM_ROOT_DIR, capture_output=True, text=True,
                               check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [n for n in names if not n.endswith(BINARY) and "tfevents" not in n and n != "tests/test_paths.py"]


def test_no_tracked_file_names_a_machine_path_or_a_file_outside_the_repository():
    stray = []
    for name in _tracked_text_files():
        with open(os.path.join(LEGGED_GYM_ROOT_DIR, name), errors="replace") as f:
            stray += [f"{name}:{i}: {m.group(0)}" for i, line in enumerate(f, 1) if (m := STRAY.search(line))]
    assert not stray, "\n".join(stray[:20])


def test_an_evaluation_from_another_directory_records_repository_paths(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    teacher = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_parkour_teacher")
    evaluate.main(["--quick", "--teacher_check", teacher, "--device", "cpu", "--out", "check"])
    written = "".join((tmp_path / "check" / name).read_text() for name in ("teacher_check.json", "teacher_check.md"))
    assert LEGGED_GYM_ROOT_DIR not in written and str(tmp_path) not in written
    header = json.loads((tmp_path / "check" / "teacher_check.json").read_text())["header"]
    shipped = os.path.join("pretrained", "go2_parkour_teacher", "model_3296.pt")
    assert header["checkpoints"]["teacher"]["path"] == shipped


def test_an_export_from_another_directory_records_no_machine_path(tmp_path, monkeypatch):
    import shutil

    from legged_gym.scripts import play

    run = tmp_path / "teacher_run"
    shutil.copytree(os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_parkour_teacher"), run)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    play.main(["--task", "go2_parkour_teacher", "--load_run", str(run), "--device", "cpu", "--headless",
               "--num_envs", "1", "--steps", "2", "--video", "play.mp4"])
    metadata = [p for p in (run / "exported").iterdir() if p.suffix == ".json"]
    assert metadata
    for path in metadata:
        text = path.read_text()
        assert LEGGED_GYM_ROOT_DIR not in text and str(tmp_path) not in text, path.name
