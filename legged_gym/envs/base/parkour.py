"""Parkour task logic that is pure tensor math: which tile each env runs on, waypoints, heading targets,
commands, the terrain curriculum."""

import torch

from legged_gym.utils.math import wrap_to_pi


def advance_goals(goal_idx, reach_timer, dist_to_goal, threshold: float, delay_steps: int, num_goals: int):
    """A goal counts once the base stayed within `threshold` of it for more than `delay_steps` steps.

    Returns the new (goal index, timer); the index saturates at `num_goals` (all reached).
    """
    inside = (dist_to_goal < threshold) & (goal_idx < num_goals)
    reach_timer = torch.where(inside, reach_timer + 1, torch.zeros_like(reach_timer))
    reached = reach_timer > delay_steps
    goal_idx = goal_idx + reached.long()
    reach_timer = torch.where(reached, torch.zeros_like(reach_timer), reach_timer)
    return goal_idx, reach_timer


def goal_at(goals, index):
    """goals (N, G, 3), index (N,) → (N, 3); indices past the end read the last goal."""
    idx = index.clamp(max=goals.shape[1] - 1)
    return goals.gather(1, idx.view(-1, 1, 1).expand(-1, 1, goals.shape[2])).squeeze(1)


def heading_error(target_xy, base_xy, yaw):
    """Δψ = heading of (target − base) minus the base yaw, wrapped to [−π, π)."""
    d = target_xy - base_xy
    return wrap_to_pi(torch.atan2(d[:, 1], d[:, 0]) - yaw)


def sample_commands(n: int, vel_range, generator, device):
    lo, hi = vel_range
    return lo + (hi - lo) * torch.rand(n, generator=generator, device=device)


def update_levels(level, distance, command, episode_length_s: float, up_ratio: float, down_ratio: float,
                  num_levels: int, generator):
    """Baseline curriculum: up when walked > up·v_cmd·T, down when < down·v_cmd·T.

    A robot that passes the top level is sent to a random level, so the hardest tiles never empty.
    """
    threshold = command * episode_length_s
    level = level + (distance > up_ratio * threshold).long() - (distance < down_ratio * threshold).long()
    random_level = torch.randint(0, num_levels, level.shape, generator=generator, device=level.device)
    return torch.where(level >= num_levels, random_level, level.clamp(min=0))


ENV_ASSIGNMENTS = ("in_turn", "by_column")


def assign_tiles(n: int, shape: tuple[int, int], terrain_cfg, generator, device) -> tuple[torch.Tensor, torch.Tensor]:
    """(level, column) (N,) of each env on the rows × cols tiles of `shape`, by the terrain config: with the
    curriculum a random level up to max_init_terrain_level; else `env_assignment` "by_column" (the released
    evaluation's: rows drawn) or "in_turn" (every tile gets envs in turn). The worlds split into
    `condition_blocks` blocks, each taking the tiles of a standalone run of its size."""
    rows, cols = shape
    blocks = terrain_cfg.condition_blocks
    if blocks < 1 or n % blocks:
        raise ValueError(f"terrain.condition_blocks = {blocks} must be ≥ 1 and divide num_envs = {n}")
    if terrain_cfg.env_assignment not in ENV_ASSIGNMENTS:  # also with the curriculum, which does not read it
        raise ValueError(f"terrain.env_assignment must be one of {ENV_ASSIGNMENTS}, got {terrain_cfg.env_assignment!r}")
    size = n // blocks
    local = torch.arange(n, device=device) % size
    column = torch.div(local * cols, size, rounding_mode="floor")
    if terrain_cfg.curriculum:
        if terrain_cfg.max_init_terrain_level < 0:
            raise ValueError(f"terrain.max_init_terrain_level = {terrain_cfg.max_init_terrain_level} must be ≥ 0 "
                             "(the highest level an env starts on)")
        max_init = min(terrain_cfg.max_init_terrain_level, rows - 1)
        return torch.randint(0, max_init + 1, (n,), generator=generator, device=device), column
    if terrain_cfg.env_assignment == "by_column":
        return torch.randint(0, rows, (size,), generator=generator, device=device).repeat(blocks), column
    flat = local % (rows * cols)  # "in_turn"
    return flat // cols, flat % cols


def restored_levels(saved, num_envs: int, num_levels: int, device) -> torch.Tensor:
    """Each env's level from a checkpoint's saved levels (M,): env i of N takes entry ⌊i·M/N⌋, so a resume
    with another num_envs keeps each column's share of the levels. A ValueError for levels this terrain
    has not."""
    saved = torch.as_tensor(saved, device=device).long()
    if saved.ndim != 1 or saved.numel() == 0:
        raise ValueError(f"checkpoint terrain levels must be a non-empty 1-D tensor, got shape {tuple(saved.shape)}")
    if int(saved.min()) < 0 or int(saved.max()) >= num_levels:
        raise ValueError(f"checkpoint terrain levels span {int(saved.min())}…{int(saved.max())}, but this "
                         f"terrain has levels 0…{num_levels - 1} (terrain config changed?)")
    index = torch.div(torch.arange(num_envs, device=device) * saved.numel(), num_envs, rounding_mode="floor")
    return saved[index]
