"""Ranks under torchrun: one simulator per rank on its own device, rank-distinct seeds, rank-0 logs."""

import os

import torch


def ranks() -> tuple:
    """(world size, global rank, local rank) from torchrun's environment (1, 0, 0 when not launched by it)."""
    return int(os.getenv("WORLD_SIZE", "1")), int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0"))


def leave_process_group():
    """Destroy the process group a multi-rank run joined, before the interpreter exits: left to
    interpreter teardown, gloo's threads can abort a rank ("terminate called without an active
    exception", exit -6), and torchrun then reports the whole run as failed."""
    if torch.distributed.is_available() and torch.distributed.is_initialized():
        torch.distributed.destroy_process_group()


def rank_device(device: str, local_rank: int) -> str:
    """Each rank simulates and learns on its own GPU (`cuda:LOCAL_RANK`); CPU ranks share the CPU."""
    return f"cuda:{local_rank}" if torch.device(device).type == "cuda" else device
