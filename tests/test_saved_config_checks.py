"""Bad input read back from files is one line naming the file and what is wrong, never a traceback or a
silently wrong result: a run's config.json (each value checked as --set checks one, and the env config's
counts), the result files --merge, --rs_displacement and --seed_spread read, and --curves labels. Nothing
here builds an env: every error comes before one."""

import json
import os

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.runs import RunSpec, compose
from legged_gym.runs.checkpoints import saved_run
from legged_gym.scripts import evaluate, slim_checkpoint
from legged_gym.utils.cli import error_line
from legged_gym.utils.config import set_value
from legged_gym.utils.task_registry import task_registry

PRETRAINED = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained")
CHECKPOINTS = {"go2_multiview": "model_234.pt", "go2_parkour_teacher": "model_3296.pt"}


def _run(tmp_path, shipped: str, edits: dict, name: str = "run") -> str:
    """A copy of a shipped run (its model linked) whose config.json has `edits` ("env_cfg.sim.dt": value)."""
    run = tmp_path / name
    run.mkdir()
    os.symlink(os.path.join(PRETRAINED, shipped, CHECKPOINTS[shipped]), run / CHECKPOINTS[shipped])
    with open(os.path.join(PRETRAINED, shipped, "config.json")) as f:
        config = json.load(f)
    for dotted, value in edits.items():
        *sections, key = dotted.split(".")
        section = config
        for part in sections:
            section = section[part]
        section[key] = value
    (run / "config.json").write_text(json.dumps(config))
    return str(run)


def _one_line(call) -> str:
    with pytest.raises(SystemExit) as exit_info:
        call()
    message = str(exit_info.value.code)
    assert message.startswith("error: ") and "\n" not in message, message
    return message


@pytest.mark.parametrize("shipped, dotted, value, message", [
    ("go2_multiview", "env_cfg.sim.dt", "x", "env_cfg.sim.dt: expected a float like its default 0.005, got 'x'"),
    ("go2_multiview", "env_cfg.env.num_goals", "eight",
     "env_cfg.env.num_goals: expected a int like its default 8, got 'eight'"),
    ("go2_multiview", "env_cfg.terrain", None, "env_cfg.terrain: expected a section of keys (a JSON object), got None"),
    ("go2_multiview", "env_cfg.env.episode_length_s", float("nan"),
     "env_cfg.env.episode_length_s: expected a finite number, got nan"),
    ("go2_multiview", "env_cfg.exo_camera.offset", [0.27, float("inf"), 1.03],
     "env_cfg.exo_camera.offset: expected a finite number, got [0.27, inf, 1.03]"),
    ("go2_parkour_teacher", "env_cfg.env.num_goals", -3, "env.num_goals must be a whole number ≥ 2, got -3"),
    ("go2_parkour_teacher", "env_cfg.env.num_goals", 1, "env.num_goals must be a whole number ≥ 2, got 1"),
    ("go2_multiview", "env_cfg.sim.decimation", 0, "sim.decimation must be a whole number ≥ 1, got 0"),
    ("go2_parkour_teacher", "train_cfg.actor", "x",
     "train_cfg.actor: expected a section of keys (a JSON object), got 'x'"),  # the value, not an object's repr
])
def test_a_bad_value_in_a_runs_config_is_one_line_naming_the_file_and_the_key(tmp_path, shipped, dotted, value,
                                                                              message):
    """compose (play, evaluate, sim2sim's export) and saved_run (a resume's check, slim_checkpoint) refuse it."""
    run = _run(tmp_path, shipped, {dotted: value})
    expected = f"{os.path.join(run, 'config.json')}: {message}"
    for read in (lambda: compose(RunSpec(checkpoint=run)), lambda: saved_run(run)):
        with pytest.raises(ValueError) as err:
            read()
        assert error_line(err.value) == expected


def test_the_scripts_stop_on_a_bad_config_before_building_anything(tmp_path, capsys):
    """slim_checkpoint and evaluate --teacher_check (whose --quick line says the sizes it uses)."""
    run = _run(tmp_path, "go2_parkour_teacher", {"env_cfg.sim.dt": "x"})
    expected = f"error: {os.path.join(run, 'config.json')}: env_cfg.sim.dt: expected a float like its default 0.005"
    assert _one_line(lambda: slim_checkpoint.main([run, str(tmp_path / "slim")])).startswith(expected)
    assert not os.path.exists(tmp_path / "slim")
    message = _one_line(lambda: evaluate.main(["--teacher_check", run, "--device", "cpu", "--quick", "--num_envs", "2",
                                               "--steps", "5", "--out", str(tmp_path / "out")]))
    assert message.startswith(expected)
    assert "[evaluate] --quick: 2 envs, 5 steps, 1 s episodes" in capsys.readouterr().out


def test_what_saved_runs_legitimately_differ_in_still_loads(tmp_path):
    """An int for a float, a list for a tuple, a run's name as load_run (-1 by default) and a teacher trained
    with --delay (no delay switch) load as they are."""
    run = _run(tmp_path, "go2_parkour_teacher", {"env_cfg.env.episode_length_s": 20, "env_cfg.commands.lin_vel_x":
                                                 [0.3, 0.8], "train_cfg.runner.load_run": "Dec01_run",
                                                 "env_cfg.control.delay_switch_env_steps": None})
    env_cfg, train_cfg, _ = compose(RunSpec(checkpoint=run))
    assert env_cfg.env.episode_length_s == 20.0 and isinstance(env_cfg.env.episode_length_s, float)
    assert env_cfg.commands.lin_vel_x == [0.3, 0.8] and train_cfg.runner.load_run == "Dec01_run"
    assert env_cfg.control.delay_switch_env_steps is None


def test_set_refuses_a_non_finite_number():
    _, train_cfg = task_registry.get_cfgs("go2_parkour_teacher")
    with pytest.raises(ValueError, match=r"^algorithm.learning_rate: expected a finite number, got nan$"):
        set_value(train_cfg, "algorithm.learning_rate", float("nan"))


# ---- result files read back --------------------------------------------------------------------
HEADER = {"card": "cpu", "command": "evaluate.py --table --baseline ego", "protocol": "paper", "num_envs": 256,
          "steps": 1500, "seed": 1, "quick": False, "checkpoints": {"baseline": {"path": "/runs/ego/model_9.pt"}}}
SUMMARY = {"overall": {"num_episodes": 0}, "num_unfinished": 0}
GRID = {"header": {**HEADER, "checkpoints": {"R_s^t=0.0": {"path": "/runs/rs0/model_9.pt"}}}, "rs_train": [0.0],
        "cells": [{"rs_train": 0.0, "rs_eval": 0.0, "summary": SUMMARY}]}
NO_PROTOCOL = {k: v for k, v in GRID["header"].items() if k != "protocol"}


@pytest.mark.parametrize("flag, result, message", [
    ("--merge", {"header": {}, "rows": [1, 2]}, "result header lacks ['card', 'checkpoints', 'command']"),
    ("--merge", {"header": HEADER, "rows": [1, 2]}, "rows[0] is not a row of evaluate.py (not a JSON object)"),
    ("--merge", {"header": HEADER, "rows": [{"key": "baseline"}]},
     "rows[0] is not a row of evaluate.py (no 'summary')"),
    ("--merge", {"header": HEADER, "rows": [{"key": "nope", "summary": None}]},
     "rows[0] has key 'nope', not a row of the comparison table"),
    ("--merge", {"header": HEADER, "rows": [{"key": "baseline", "summary": {"runs": []}}]},
     "rows[0].summary is not a summary of evaluate.py (no 'overall')"),
    ("--merge", {"header": {k: v for k, v in HEADER.items() if k != "checkpoints"}, "rows": []},
     "result header lacks ['checkpoints']"),
    ("--merge", {"header": {**HEADER, "checkpoints": {"baseline": {}}}, "rows": []},
     "header.checkpoints.baseline names no checkpoint (no 'path')"),
    ("--merge", {"header": {**HEADER, "protocol": "bogus"}, "rows": []},
     "header.protocol is 'bogus', not one of evaluate.py's protocols (paper, reference, released)"),
    ("--merge", {**GRID, "cells": "x"}, "cells is a str, not a list of cells"),
    ("--rs_displacement", {**GRID, "cells": "x"}, "cells is a str, not a list of cells"),
    ("--merge", {**GRID, "cells": [{"rs_eval": 0.0, "summary": SUMMARY}]},
     "cells[0] is not a cell of evaluate.py (no 'rs_train')"),
    ("--merge", {**GRID, "cells": [{"rs_train": 0.25, "rs_eval": 0.0, "summary": SUMMARY}]},
     "cells[0].rs_train is 0.25, not one of the grid's radii"),
    ("--rs_displacement", {**GRID, "header": NO_PROTOCOL}, "header has no protocol, one of evaluate.py's protocols"),
])
def test_a_malformed_result_file_is_one_line_naming_it(tmp_path, flag, result, message):
    path = tmp_path / "result.json"
    path.write_text(json.dumps(result))
    line = _one_line(lambda: evaluate.main([flag, str(path), "--out", str(tmp_path / "out")]))
    assert line.startswith(f"error: {flag}: {path}: {message}"), line


def test_a_table_without_a_seed_gives_no_spread(tmp_path):
    for name in ("a", "b"):
        header = {k: v for k, v in HEADER.items() if k != "seed" or name == "a"}
        (tmp_path / f"{name}.json").write_text(json.dumps({"header": header, "rows": []}))
    line = _one_line(lambda: evaluate.main(["--seed_spread", str(tmp_path / "a.json"), str(tmp_path / "b.json"),
                                            "--out", str(tmp_path / "out")]))
    assert line == f"error: {tmp_path / 'b.json'} records no seed in its header"


@pytest.mark.parametrize("label", ["../../x", "/abs", "a/b", ".", "..", ""])
def test_a_curves_label_that_is_no_folder_name_is_refused(tmp_path, label):
    item = f"{label}={tmp_path}"
    line = _one_line(lambda: evaluate.main(["--curves", item, "--out", str(tmp_path / "out")]))
    assert line.startswith(f"error: --curves {item}: the label {label!r} is not a name"), line
    assert not os.path.exists(tmp_path / "out" / "curves")


def test_a_key_under_its_older_and_its_new_name_must_agree(tmp_path):
    """control.decimation is sim.decimation now (runs/migrate.py): a config.json giving both with different
    values is refused in one line naming it (which one the run had is unknown), by play's lenient reading too;
    giving both alike loads."""
    run = _run(tmp_path, "go2_multiview", {"env_cfg.control.decimation": 2, "env_cfg.sim.decimation": 4})
    for read in (lambda: compose(RunSpec(checkpoint=run)), lambda: compose(RunSpec(checkpoint=run, strict=False)),
                 lambda: saved_run(run)):
        with pytest.raises(ValueError) as err:
            read()
        assert error_line(err.value) == (f"{os.path.join(run, 'config.json')}: env_cfg gives control.decimation "
                                         "(the older name) and sim.decimation with different values (2, 4): keep one")
    alike = _run(tmp_path, "go2_multiview", {"env_cfg.control.decimation": 4, "env_cfg.sim.decimation": 4}, "alike")
    assert compose(RunSpec(checkpoint=alike))[0].sim.decimation == 4
