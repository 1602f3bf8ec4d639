"""The shipped models: each folder of pretrained/ resolves to one readable checkpoint of the task its
config.json names, with the training settings its name promises (the R_s^t students' radius and laws)."""

import os
import re

import pytest

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.runs.checkpoints import saved_run
from legged_gym.utils.checkpoints import checkpoint_kind, read_checkpoint, resolve_model, run_config
from legged_gym.utils.task_registry import task_registry

PRETRAINED = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained")
MODELS = sorted(d for d in os.listdir(PRETRAINED) if os.path.isdir(os.path.join(PRETRAINED, d)))
TRAINING_ITERATIONS = {"go2_parkour_teacher": 3297}  # else the students' 235


def test_every_shipped_model_is_documented():
    """pretrained/README.md names every folder (`name/` or a brace list such as `go2_multiview_rs0.{1,2}/`)."""
    with open(os.path.join(PRETRAINED, "README.md")) as f:
        readme = f.read()
    named = {m.group(1) + choice for m in re.finditer(r"`(\w[\w.]*)\{([\d,]+)\}", readme)
             for choice in m.group(2).split(",")}
    named |= set(re.findall(r"`(\w[\w.]*)/", readme))
    assert set(MODELS) <= named


@pytest.mark.parametrize("model", MODELS)
def test_model_folder_holds_its_task_checkpoint(model):
    checkpoint = resolve_model(os.path.join(PRETRAINED, model))
    config = run_config(checkpoint)
    assert config["task"] in task_registry.task_classes
    saved = read_checkpoint(checkpoint, mmap=True)
    assert checkpoint_kind(saved) == ("teacher" if config["task"] == "go2_parkour_teacher" else "student")
    iteration = int(re.fullmatch(r"model_(\d+)\.pt", os.path.basename(checkpoint)).group(1))
    assert saved["iter"] == iteration
    if saved.get("weights_only"):  # finished: the whole training budget
        assert iteration + 1 == TRAINING_ITERATIONS.get(model, 235)
    else:  # still training: resumable, with its optimiser
        assert any(k.startswith("optimizer") for k in saved), model
    assert not [v for v in _strings(config) if os.path.isabs(v)], "a path of the training machine"


def _strings(value):
    """Every string inside a parsed JSON value."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict | list):
        for item in value.values() if isinstance(value, dict) else value:
            yield from _strings(item)


@pytest.mark.parametrize("model", [m for m in MODELS if re.fullmatch(r"go2_multiview_rs0\.\d", m)])
def test_rs_students_were_trained_at_their_radius(model):
    env_cfg = saved_run(resolve_model(os.path.join(PRETRAINED, model)))["env_cfg"]  # in today's sections
    depth, exo, dropout = env_cfg["depth"], env_cfg["exo_camera"], env_cfg["remote_dropout"]
    assert exo["sphere_radius"] == pytest.approx(float(model.rsplit("rs", 1)[1]))
    laws = env_cfg["env"].get("training_laws", "paper")  # a run from before the choice: the paper's
    assert (exo["sphere_law"], exo["resample"], depth["cameras"]) == (laws, "frame", "both")
    assert (dropout["mode"], depth["use_remote_flag"]) == ("random", True)
