"""`compose`: a run's env and train configs from its four layers (see the package docstring)."""

import copy
from dataclasses import dataclass

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.runs.checkpoints import apply_saved_run, saved_run
from legged_gym.runs.command_line import apply_command_line
from legged_gym.runs.variants import TRAIN
from legged_gym.utils.checkpoints import CheckpointError, recorded_path
from legged_gym.utils.config import set_value
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import check_train_cfg


@dataclass(frozen=True)
class RunSpec:
    """What a run is made of. task: the registered task (None: the saved run's); checkpoint: a model_N.pt
    or run folder whose config.json is layered over the task (None: none); variant: Train, Play or
    Evaluation (runs/variants.py); args: the command line's flags (argparse.Namespace; None: none).
    strict: a checkpoint without a readable config.json is a CheckpointError; not strict (play), it
    and a run of another task leave the registered configs, and the provenance says why."""

    task: str | None = None
    checkpoint: str | None = None
    variant: object = TRAIN
    args: object = None
    strict: bool = True


def compose(spec: RunSpec):
    """(env_cfg, train_cfg, provenance) of a run: the registered task, the saved run, the variant, the
    command line, in that order. provenance: the task, the checkpoint and its config.json (None where
    none was layered, and why in "note"), what the variant recorded and the flags applied. The train config
    is checked (check_train_cfg): a bad value fails here in one line, before an env or a runner is built."""
    saved, note = _saved(spec)
    task = spec.task or (saved or {}).get("task")
    if task is None:
        raise ValueError("a run needs a task: name one or give a checkpoint whose config.json names it")
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    registered = copy.deepcopy(train_cfg)
    if saved is not None and saved["task"] != task:
        saved, note = None, f"{spec.checkpoint} was trained for task '{saved['task']}', not '{task}'"
    if saved is not None:
        apply_saved_run(saved, env_cfg, train_cfg, spec.checkpoint)
    provenance = {"task": task, "checkpoint": spec.checkpoint and recorded_path(spec.checkpoint),
                  "saved_run": saved is not None, "note": note, **spec.variant.apply(env_cfg)}
    for key, value in getattr(spec.variant, "assignments", ()):  # an evaluation's --set
        set_value(train_cfg, key, value)
    provenance["flags"] = [] if spec.args is None else apply_command_line(spec.args, env_cfg, train_cfg)
    check_train_cfg(train_cfg, registered)
    return env_cfg, train_cfg, provenance


def _saved(spec: RunSpec):
    """(the saved run's migrated config.json or None, why none)."""
    if spec.checkpoint is None:
        return None, None
    try:  # checked as it is applied (apply_saved_run): a run of another task is not applied
        return saved_run(spec.checkpoint, check=False), None
    except CheckpointError as err:
        if spec.strict:
            raise
        return None, str(err)
