"""The size of the rollout storage a runner will allocate, known before it allocates it.

rsl-rl's runners build their algorithm's ``RolloutStorage`` in ``construct_algorithm``: at 4,096 envs a
student's is about 10 GiB, more than many machines have free. ``planned_storage_bytes`` builds the same
storage on PyTorch's meta device (shapes and dtypes, no memory), so a training script can refuse a run
that would not fit before it starts allocating.
"""

from __future__ import annotations

import torch
from rsl_rl.algorithms import Distillation
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import resolve_callable
from tensordict import TensorDict


def storage_bytes(storage: RolloutStorage) -> int:
    """Bytes of every buffer of the storage (all steps, all envs, in their dtypes), with PPO's action
    distribution parameters (a Gaussian's mean and std per action) that rsl-rl allocates at the first step."""
    total = 0
    for value in vars(storage).values():
        tensors = value.values() if isinstance(value, TensorDict) else value if isinstance(value, tuple) else [value]
        total += sum(t.numel() * t.element_size() for t in tensors if isinstance(t, torch.Tensor))
    if storage.training_type == "rl" and storage.distribution_params is None:
        total += 2 * storage.actions.numel() * storage.actions.element_size()
    return total


def storage_bytes_per_env(storage: RolloutStorage) -> int:
    return storage_bytes(storage) // storage.num_envs


def planned_storage(env, cfg: dict) -> RolloutStorage:
    """The storage the runner of `cfg` (rsl-rl's flat runner dict) will allocate for `env`, on the meta
    device: the algorithm's own storage template (``storage_template``, where it has one) and kind."""
    alg_class = resolve_callable(cfg["algorithm"]["class_name"])
    obs = env.get_observations()
    template = alg_class.storage_template(obs, cfg) if hasattr(alg_class, "storage_template") else obs
    kind = "distillation" if issubclass(alg_class, Distillation) else "rl"
    return RolloutStorage(kind, env.num_envs, cfg["num_steps_per_env"], template, [env.num_actions], "meta")
