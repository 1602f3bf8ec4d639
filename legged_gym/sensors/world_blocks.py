"""Per-world settings over equal blocks of worlds: one env evaluates a model under several conditions
at once (R_s^e radii, remote-dropout modes), block g of G holding worlds [g·N/G, (g+1)·N/G)."""

import torch


def block_values(setting, num_worlds: int, name: str) -> tuple:
    """The per-block values of a setting: a single value (one block) or a tuple/list of G values, G
    dividing num_worlds."""
    values = tuple(setting) if isinstance(setting, (list, tuple)) else (setting,)
    if not values or num_worlds % len(values):
        raise ValueError(f"{name}: {setting!r} must be one value or one per equal block of the {num_worlds} worlds")
    return values


def block_of_world(num_blocks: int, num_worlds: int, device) -> torch.Tensor:
    """(num_worlds,) long: the block of each world."""
    return torch.arange(num_worlds, device=device) // (num_worlds // num_blocks)
