"""Build rsl-rl runners from task configs; shared by train.py, play.py and evaluate.py."""

import json
import os

import torch
from rsl_rl.modules.distribution import Distribution
from rsl_rl.utils import resolve_callable

from legged_gym.utils.config import class_to_dict
from rsl_rl_ext.algorithms.storage_size import planned_storage, storage_bytes

CPU_ENVS = 64  # more worlds than this on a CPU: a task sized for a GPU (CPU runs use 4 to 16)
# Training-config counts and the least each takes where a config has them: rsl-rl divides by them, allocates
# or iterates over them, so a 0 or a negative one (of --set) fails, or learns nothing, far from the flag.
COUNTS = dict.fromkeys(("runner.max_iterations", "runner.num_steps_per_env", "runner.save_interval",
                        "algorithm.num_learning_epochs", "algorithm.num_mini_batches", "algorithm.gradient_length",
                        "algorithm.dagger_update_freq"), 1)
# Env-config counts and their least values: the env sizes its buffers by them, divides by them (physics steps
# per control step, frames) or ends an episode once num_goals are reached, so a 0 or a negative one (of a
# run's config.json) fails far from it or, for num_goals, scores every episode a success; the share of goals
# reached counts the num_goals − 1 steps between them (0/0 for one goal).
ENV_COUNTS = {"env.num_envs": 1, "env.num_goals": 2, "env.history_len": 1, "sim.decimation": 1,
              "depth.update_interval": 1}


def runner_cfg(train_cfg) -> dict:
    """The flat dict rsl-rl's runners take: runner keys at the top, algorithm/actor/critic below."""
    cfg = class_to_dict(train_cfg)
    out = dict(cfg.pop("runner"))
    out.update(cfg)
    out.pop("runner_class_name", None)
    return out


def class_family(cls: type) -> type:
    """The class a replacement of `cls` must derive from: its nearest rsl-rl ancestor (PPO, Distillation,
    OnPolicyRunner, MLPModel, …), whose interface the runner and the algorithm call, or `cls` itself where
    it has none; for a distribution, rsl-rl's Distribution (any of rsl-rl's may replace another)."""
    if issubclass(cls, Distribution):
        return Distribution
    for base in cls.__mro__:
        if base.__module__.split(".")[0] == "rsl_rl":
            return base
    return cls


def check_train_cfg(train_cfg, registered=None):
    """ValueError, in one line naming the key and what it takes, for a training-config value (of --set, or of
    a saved config.json) that would fail deep in building a runner or a policy, or in the first iteration: a
    count below 1 (COUNTS), hidden_dims that are no non-empty list of layer widths, a class_name that
    imports nothing or, given the task's `registered` train config, a class outside the registered one's
    family (class_family: e.g. a PPO for a student's Distillation). compose checks every run's train
    config with it, before anything is built on it."""
    defaults = dict(_entries(class_to_dict(registered))) if registered is not None else {}
    check_counts(train_cfg, COUNTS)
    for dotted, value in _entries(class_to_dict(train_cfg)):
        name = dotted.rsplit(".", 1)[-1]
        if name == "hidden_dims" and not (isinstance(value, list) and value and all(
                isinstance(w, int) and not isinstance(w, bool) and (w >= 1 or w == -1) for w in value)):
            raise ValueError(f"{dotted} must be a non-empty list of layer widths ≥ 1 (-1: the layer's input "
                             f"width), got {value!r}")
        if name.endswith("class_name"):
            try:
                cls = resolve_callable(value)
            except (ImportError, AttributeError, ValueError, TypeError) as err:  # ValueError: a bare name
                reason = "not a name in rsl_rl" if isinstance(err, ValueError) else err  # rsl-rl lacks
                raise ValueError(f"{dotted} = {value!r} imports no class ({reason}); name one as "
                                 "module.path:ClassName") from None
            _check_family(dotted, value, cls, defaults.get(dotted))


def check_counts(cfg, counts: dict) -> None:
    """ValueError, in one line naming the key, unless each SECTION.KEY of `counts` that `cfg` has is a whole
    number of at least its value there (COUNTS of a train config, ENV_COUNTS of an env config)."""
    for dotted, least in counts.items():
        section, key = dotted.split(".")
        value = getattr(getattr(cfg, section, None), key, least)  # a config without the key
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= least):
            raise ValueError(f"{dotted} must be a whole number ≥ {least}, got {value!r}")


def _check_family(dotted: str, value, cls, default) -> None:
    """ValueError unless `cls` (what `value` imports) derives from the family of the registered class
    `default`."""
    if default is None or value == default:
        return
    family = class_family(resolve_callable(default))
    if not (isinstance(cls, type) and issubclass(cls, family)):
        raise ValueError(f"{dotted} = {value!r} is no {family.__name__}, which this task's {default!r} is: "
                         f"name a subclass of {family.__module__}.{family.__qualname__}")


def _entries(cfg: dict, prefix: str = ""):
    """(dotted key, value) of every value of a nested config dict that is no dict itself."""
    for key, value in cfg.items():
        if isinstance(value, dict):
            yield from _entries(value, f"{prefix}{key}.")
        else:
            yield prefix + key, value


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
                         f"{memory_size(need)} and {where} has {memory_size(free)} free: pass a smaller --num_envs "
                         f"(at most {fit} would fit)")


def memory_size(num_bytes: int) -> str:
    """A byte count as the errors print it (GiB, or MiB below one)."""
    return f"{num_bytes / 2**30:.1f} GiB" if num_bytes >= 2**30 else f"{num_bytes / 2**20:.1f} MiB"


def save_configs(log_dir: str, env_cfg, train_cfg, extra: dict):
    os.makedirs(log_dir, exist_ok=True)
    payload = {"env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg), **extra}
    with open(os.path.join(log_dir, "config.json"), "w") as f:
        json.dump(payload, f, indent=2, default=str)
