"""Parkour task logic that is pure tensor math: waypoints, heading targets, commands, curriculum."""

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
