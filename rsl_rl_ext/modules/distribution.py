"""rsl-rl's Gaussian action distribution, sampled without a host sync.

``torch.normal(mean, std)`` (what ``Normal.sample`` calls) checks ``std >= 0`` on the host, a GPU
synchronisation at every rollout step and a call that cannot be captured into a CUDA graph. The
std here is clamped to [1e-6, max] by construction, so ``mean + std · ε`` with ε ~ N(0, 1) draws
from the same law without the check.
"""

import torch
from rsl_rl.modules import GaussianDistribution


class SyncFreeGaussianDistribution(GaussianDistribution):
    def sample(self) -> torch.Tensor:
        mean = self.mean
        return mean + self.std * torch.randn_like(mean)
