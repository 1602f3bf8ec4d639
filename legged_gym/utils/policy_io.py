"""Load a trained teacher actor from model_N.pt for play and evaluation, with errors that say what is wrong."""

import json
import os
import pickle

from legged_gym.utils.checkpoints import CheckpointError
from legged_gym.utils.training import make_runner


def _trained_task(checkpoint_path: str) -> str:
    """Task named in the run's config.json (written by train.py), or 'unknown' without one."""
    config = os.path.join(os.path.dirname(checkpoint_path), "config.json")
    try:
        with open(config) as f:
            return json.load(f).get("task", "unknown")
    except (OSError, ValueError):
        return "unknown"


def load_teacher_policy(checkpoint_path: str, env, train_cfg):
    """The checkpoint's actor, built for `env` by the task's runner, in eval mode on the env's device.

    Raises CheckpointError when the file is missing or unreadable, or when its weights do not fit
    the actor this env and train config build (e.g. a checkpoint of another task or observation size).
    """
    if not os.path.isfile(checkpoint_path):
        raise CheckpointError(f"checkpoint {checkpoint_path} does not exist")
    device = str(env.device)
    runner = make_runner(env, train_cfg, log_dir=None, device=device)
    try:
        runner.load(checkpoint_path, load_cfg={"actor": True}, map_location=device)
    except RuntimeError as err:
        if "state_dict" not in str(err):  # torch.load's own failures: not a checkpoint at all
            raise CheckpointError(f"cannot read checkpoint {checkpoint_path}: {err}") from err
        raise CheckpointError(
            f"checkpoint {checkpoint_path} (trained for task '{_trained_task(checkpoint_path)}') does not fit "
            f"this actor ({train_cfg.actor.class_name}, {env.obs_buf.shape[1]} observations, "
            f"{env.num_actions} actions): {err}"
        ) from err
    except (KeyError, EOFError, ValueError, pickle.UnpicklingError) as err:
        raise CheckpointError(f"cannot read checkpoint {checkpoint_path}: {type(err).__name__}: {err}") from err
    actor = runner.alg.get_policy()
    actor.eval()
    return actor
