"""A once-per-iteration check that a rollout is finite, instead of rsl-rl's per-step NaN check.

rsl-rl's ``check_for_nan`` reads every observation group, the rewards and the dones back to the host
at every env step. The env already resets a world whose physics diverges (``WarpSim.unhealthy_worlds``),
so a non-finite value reaching the rollout is a bug worth stopping for, but it is enough to find it
once per iteration, before the update learns from it.
"""

from __future__ import annotations

import torch

from rsl_rl.storage import RolloutStorage


def assert_finite_rollout(storage: RolloutStorage) -> None:
    """Raise ValueError naming each non-finite field of the rollout; one host read.

    A float32 sum carries any NaN or inf through without a temporary as large as the field (it also
    trips on values so large that their sum overflows, which is a bug of its own).
    """
    fields = {f"observation group '{key}'": value for key, value in storage.observations.items()}
    fields["actions"] = storage.actions
    fields["rewards"] = storage.rewards
    finite = torch.isfinite(torch.stack([value.sum(dtype=torch.float32) for value in fields.values()])).tolist()
    bad = [name for name, ok in zip(fields, finite) if not ok]
    if bad:
        raise ValueError(f"the rollout holds NaN or inf in {', '.join(bad)}: the env or the policy produced "
                         "non-finite values (the env resets diverged physics, so look at the observations "
                         "and the policy's outputs).")
