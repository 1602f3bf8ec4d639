"""Build rsl-rl runners from task configs; shared by train.py, play.py and evaluate.py."""

import json
import os

import torch
from rsl_rl.utils import resolve_callable

from legged_gym.utils.config import class_to_dict


def runner_cfg(train_cfg) -> dict:
    """The flat dict rsl-rl's runners take: runner keys at the top, algorithm/actor/critic below."""
    cfg = class_to_dict(train_cfg)
    out = dict(cfg.pop("runner"))
    out.update(cfg)
    out.pop("runner_class_name", None)
    return out


def make_runner(env, train_cfg, log_dir, device: str):
    """The task's runner; also lets CUDA float32 matmuls use TF32 as ``runner.tf32_matmul`` says."""
    torch.backends.cuda.matmul.allow_tf32 = bool(getattr(train_cfg.runner, "tf32_matmul", False))
    runner_class = resolve_callable(train_cfg.runner_class_name)
    return runner_class(env, runner_cfg(train_cfg), log_dir=log_dir, device=device)


def save_configs(log_dir: str, env_cfg, train_cfg, extra: dict):
    os.makedirs(log_dir, exist_ok=True)
    payload = {"env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg), **extra}
    with open(os.path.join(log_dir, "config.json"), "w") as f:
        json.dump(payload, f, indent=2, default=str)
