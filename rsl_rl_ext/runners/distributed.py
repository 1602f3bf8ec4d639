"""rsl-rl's multi-GPU setup, extended to CPU ranks over gloo (so the same code is tested without GPUs).

rsl-rl reads WORLD_SIZE / RANK / LOCAL_RANK (as torchrun sets them) and joins an NCCL process group
on `cuda:LOCAL_RANK`. On the CPU the ranks join a gloo group instead; everything else (parameter
broadcast at the start, gradient all-reduce, rank-0 logging and checkpoints) is rsl-rl's own path.
"""

import os

import torch


class CpuCapableDistributed:
    """Mixin for rsl-rl runners: `_configure_multi_gpu` that also accepts `device="cpu"` (gloo)."""

    def _configure_multi_gpu(self) -> None:
        world = int(os.getenv("WORLD_SIZE", "1"))
        if world == 1 or torch.device(self.device).type == "cuda":
            return super()._configure_multi_gpu()
        self.gpu_world_size = world
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        self.cfg["multi_gpu"] = {
            "global_rank": self.gpu_global_rank,
            "local_rank": self.gpu_local_rank,
            "world_size": world,
        }
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank, world_size=world)
