"""Build rsl-rl runners from task configs; shared by train.py, play.py and evaluate.py."""

import json
import os

import torch
from rsl_rl.utils import resolve_callable

from legged_gym.utils.config import class_to_dict
from rsl_rl_ext.algorithms.storage_size import planned_storage, storage_bytes

CPU_ENVS = 64  # more worlds than this on a CPU: a task sized for a GPU (CPU runs use 4 to 16)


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


def free_memory_bytes(device: str) -> int | None:
    """Memory free for new tensors: the card's (CUDA) or the machine's available memory (Linux's
    MemAvailable); None where it cannot be read."""
    if torch.device(device).type == "cuda":
        return torch.cuda.mem_get_info(device)[0]
    try:
        with open("/proc/meminfo") as f:
            fields = dict(line.split(":", 1) for line in f)
        return int(fields["MemAvailable"].split()[0]) * 1024
    except (OSError, KeyError, ValueError):
        return None


def check_rollout_fits(env, train_cfg, device: str):
    """ValueError, in one line naming the size and --num_envs, when the runner's rollout storage would
    not fit in the device's free memory; checked before the runner allocates it."""
    cfg = runner_cfg(train_cfg)
    need = storage_bytes(planned_storage(env, cfg))
    free = free_memory_bytes(device)
    if free is not None and need > free:
        fit = int(env.num_envs * free / need)
        where = "the card" if torch.device(device).type == "cuda" else "this machine"
        raise ValueError(f"the rollout storage of {env.num_envs} envs × {cfg['num_steps_per_env']} steps needs "
                         f"{_size(need)} and {where} has {_size(free)} free: pass a smaller --num_envs "
                         f"(at most {fit} would fit)")


def _size(num_bytes: int) -> str:
    return f"{num_bytes / 2**30:.1f} GiB" if num_bytes >= 2**30 else f"{num_bytes / 2**20:.1f} MiB"


def save_configs(log_dir: str, env_cfg, train_cfg, extra: dict):
    os.makedirs(log_dir, exist_ok=True)
    payload = {"env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg), **extra}
    with open(os.path.join(log_dir, "config.json"), "w") as f:
        json.dump(payload, f, indent=2, default=str)
