"""Log folders and checkpoints: logs/<experiment>/<date_run>/model_N.pt, as legged_gym."""

import json
import os
import pickle
import re
from datetime import datetime

import torch

from legged_gym import LEGGED_GYM_ROOT_DIR

LOG_ROOT = os.environ.get("LEGGED_GYM_LOG_ROOT", os.path.join(LEGGED_GYM_ROOT_DIR, "logs"))
_MODEL_RE = re.compile(r"^model_(\d+)\.pt$")


class CheckpointError(FileNotFoundError):
    pass


def recorded_path(path: str) -> str:
    """A path as results, exports and logs record it: relative to the repository root when it lies inside
    it (the same on every machine), otherwise as the user gave it."""
    inside = os.path.relpath(os.path.abspath(path), LEGGED_GYM_ROOT_DIR)
    return path if inside.startswith(os.pardir) else inside


def read_checkpoint(path: str, map_location="cpu", mmap: bool = False) -> dict:
    """torch.load of a model_N.pt; CheckpointError for a missing, truncated or foreign file, so every
    script reports it in one line."""
    if not os.path.isfile(path):
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        saved = torch.load(path, map_location=map_location, weights_only=False, mmap=mmap)
    except (OSError, RuntimeError, EOFError, ValueError, pickle.UnpicklingError, AttributeError, ImportError) as err:
        raise CheckpointError(f"cannot read checkpoint {path} (truncated, or not a torch checkpoint): "
                              f"{type(err).__name__}: {err}") from err
    if not isinstance(saved, dict) or not {"actor_state_dict", "student_state_dict"} & set(saved):
        raise CheckpointError(f"{path} is neither a teacher (actor_state_dict) nor a student "
                              "(student_state_dict) checkpoint")
    if not isinstance(saved.get("iter", 0), int):
        raise CheckpointError(f"{path}: its iteration count is {saved['iter']!r}, not a whole number")
    for key, value in saved.items():
        if key.endswith("_state_dict") and not isinstance(value, dict):
            raise CheckpointError(f"{path}: its {key} is a {type(value).__name__}, not a state dict (a corrupt "
                                  "or foreign checkpoint)")
    for key in ("actor_state_dict", "student_state_dict"):
        bad = [name for name, t in saved.get(key, {}).items()
               if isinstance(t, torch.Tensor) and t.is_floating_point() and not bool(torch.isfinite(t).all())]
        if bad:
            raise CheckpointError(f"{path}: its policy's {bad[0]} holds NaN or inf weights (a diverged training); "
                                  "use an earlier checkpoint")
    return saved


def checkpoint_kind(saved: dict) -> str:
    """"student" (a DAgger checkpoint) or "teacher" (a PPO one) of a read checkpoint."""
    return "student" if "student_state_dict" in saved else "teacher"


def new_run_dir(experiment: str, run_name: str = "", root: str | None = None) -> str:
    root = LOG_ROOT if root is None else root
    stamp = datetime.now().strftime("%b%d_%H-%M-%S")
    return os.path.join(root, experiment, stamp + (f"_{run_name}" if run_name else ""))


def _runs(experiment_dir: str) -> list:
    if not os.path.isdir(experiment_dir):
        raise CheckpointError(f"no runs: {experiment_dir} does not exist")
    runs = sorted(d for d in os.listdir(experiment_dir) if os.path.isdir(os.path.join(experiment_dir, d)))
    if not runs:
        raise CheckpointError(f"no runs in {experiment_dir}")
    return runs


def checkpoint_iterations(run_dir: str) -> list:
    return sorted(n for f in os.listdir(run_dir) if (n := model_iteration(f)) is not None)


def model_iteration(path: str) -> int | None:
    """N of a model_N.pt path (the iteration it was saved at), else None."""
    m = _MODEL_RE.match(os.path.basename(path))
    return int(m.group(1)) if m else None


def resolve_checkpoint(experiment: str, load_run=None, checkpoint=None, root: str | None = None) -> str:
    """Path of model_N.pt: run `load_run` (default latest, or a path), iteration `checkpoint` (default last)."""
    root = LOG_ROOT if root is None else root
    if load_run is not None and os.path.isfile(str(load_run)):
        if checkpoint not in (None, -1, "-1"):
            raise CheckpointError(f"--checkpoint {checkpoint} with a checkpoint file ({load_run}): give the run "
                                  "folder with --checkpoint, or the file alone")
        return str(load_run)
    exp_dir = os.path.join(root, experiment)
    if load_run not in (None, -1, "-1") and not os.path.isdir(str(load_run)) \
            and not os.path.isdir(os.path.join(exp_dir, str(load_run))):
        raise CheckpointError(f"run '{load_run}' not found (neither a path nor a run in {exp_dir})")
    if load_run in (None, -1, "-1"):
        run_dir = os.path.join(exp_dir, _runs(exp_dir)[-1])
    elif os.path.isdir(str(load_run)):
        run_dir = str(load_run)
    else:
        run_dir = os.path.join(exp_dir, str(load_run))
        if not os.path.isdir(run_dir):
            raise CheckpointError(f"run '{load_run}' not found in {exp_dir}; runs: {', '.join(_runs(exp_dir))}")
    its = checkpoint_iterations(run_dir)
    if not its:
        raise CheckpointError(f"no model_N.pt in {run_dir}")
    it = its[-1] if checkpoint in (None, -1) else int(checkpoint)
    if it not in its:
        raise CheckpointError(f"model_{it}.pt not in {run_dir}; available: {its}")
    return os.path.join(run_dir, f"model_{it}.pt")


def resolve_model(spec: str) -> str:
    """model_N.pt of a checkpoint file, or the last one of a run folder; CheckpointError otherwise."""
    if os.path.isfile(spec):
        return spec
    if os.path.isdir(spec):
        return resolve_checkpoint("", spec)
    raise CheckpointError(f"checkpoint {spec} does not exist (pass a run folder or a model_N.pt)")


def run_config(checkpoint: str) -> dict:
    """The run's config.json (written by train.py next to its checkpoints) as saved: task, env and train
    configs (legged_gym.runs.checkpoints.saved_run has them in today's keys). `checkpoint` is a model_N.pt
    or the run folder itself."""
    run_dir = checkpoint if os.path.isdir(checkpoint) else os.path.dirname(os.path.abspath(checkpoint))
    path = os.path.join(run_dir, "config.json")
    try:
        with open(path) as f:
            config = json.load(f)
    except OSError as err:
        raise CheckpointError(f"checkpoint {checkpoint}: no readable config.json beside it ({err.strerror}), "
                              "so its task is unknown") from err
    except ValueError as err:
        raise CheckpointError(f"checkpoint {checkpoint}: its config.json is not valid JSON ({err})") from err
    if not isinstance(config, dict) or "task" not in config:
        raise CheckpointError(f"checkpoint {checkpoint}: its config.json names no task")
    if not isinstance(config["task"], str):
        raise CheckpointError(f"checkpoint {checkpoint}: its config.json's task is not a name: {config['task']!r}")
    for section in ("env_cfg", "train_cfg"):
        if not isinstance(config.get(section, {}), dict):
            raise CheckpointError(f"checkpoint {checkpoint}: its config.json's {section} is not a section "
                                  f"(a JSON object) but {type(config[section]).__name__}")
    return config
