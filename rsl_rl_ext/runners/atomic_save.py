"""Checkpoint writes that an interruption (SIGTERM at a time limit, a full disk) cannot tear."""

import os

import torch


def save_atomically(obj, path: str) -> None:
    """torch.save to ``path + ".tmp"``, then rename: an interrupted save never leaves a torn file."""
    tmp = path + ".tmp"
    torch.save(obj, tmp)
    os.replace(tmp, path)
