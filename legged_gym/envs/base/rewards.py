"""The paper's 13 reward terms, one function each, on a `RewardState` snapshot of the env.

The per-step reward is dt · Σ wᵢ rᵢ, clipped at 0 (only_positive_rewards), weights in
Go2ParkourCfg.rewards.scales. Each function returns one value per env (N,) and is registered by
`@reward_term` where it is defined; `check_scales` holds a task's scales to the registry when the env
is built. A new term: the function here (and a `RewardState` field if it needs new state, filled by
`LeggedRobot._reward_state`), and its weight in the config's `rewards.scales` (0 switches it off).
"""

from dataclasses import dataclass

import torch

REWARD_TERMS = {}  # name → function of a RewardState, filled by @reward_term


def reward_term(fn):
    """Register `fn` as the reward term of its name."""
    REWARD_TERMS[fn.__name__] = fn
    return fn


@dataclass
class RewardState:
    base_lin_vel_world: torch.Tensor  # (N, 3)
    base_lin_vel_body: torch.Tensor  # (N, 3)
    base_ang_vel_body: torch.Tensor  # (N, 3)
    goal_dir_xy: torch.Tensor  # (N, 2) unit vector from the base to the current goal
    command_vel: torch.Tensor  # (N,) v_cmd
    delta_yaw: torch.Tensor  # (N,) Δψ_g
    dof_pos_error: torch.Tensor  # (N, 12) q − q0
    dof_vel: torch.Tensor  # (N, 12)
    last_dof_vel: torch.Tensor  # (N, 12)
    dt: float  # control step, s
    hip_ids: torch.Tensor  # (4,) hip columns of the joint vectors
    penalised_contact_force: torch.Tensor  # (N, B, 3) thigh and calf bodies
    actions: torch.Tensor  # (N, 12)
    last_actions: torch.Tensor  # (N, 12)
    torques: torch.Tensor  # (N, 12)
    last_torques: torch.Tensor  # (N, 12)
    foot_contact_force: torch.Tensor  # (N, 4, 3) world frame
    foot_contact: torch.Tensor  # (N, 4) bool, filtered contact C_i
    foot_on_edge: torch.Tensor  # (N, 4) bool, edge mask M at each foot's cell


@reward_term
def tracking_goal_vel(s: RewardState) -> torch.Tensor:
    """r_vel_xy = min(⟨v_xy, ĝ⟩, v_cmd) / v_cmd (world-frame velocity toward the current goal)."""
    along = (s.base_lin_vel_world[:, :2] * s.goal_dir_xy).sum(dim=1)
    return torch.minimum(along, s.command_vel) / (s.command_vel + 1e-5)


@reward_term
def tracking_yaw(s: RewardState) -> torch.Tensor:
    """r_ψ = exp(−|Δψ_g|)."""
    return torch.exp(-s.delta_yaw.abs())


@reward_term
def lin_vel_z(s: RewardState) -> torch.Tensor:
    """r_vel_z = v_z² (body frame)."""
    return s.base_lin_vel_body[:, 2].square()


@reward_term
def ang_vel_xy(s: RewardState) -> torch.Tensor:
    """r_ω_xy = ‖ω_xy‖² (body frame)."""
    return s.base_ang_vel_body[:, :2].square().sum(dim=1)


@reward_term
def dof_error(s: RewardState) -> torch.Tensor:
    """r_Δq = ‖q − q0‖²."""
    return s.dof_pos_error.square().sum(dim=1)


@reward_term
def dof_acc(s: RewardState) -> torch.Tensor:
    """r_q̈ = ‖(q̇_{k−1} − q̇_k)/dt‖²."""
    return ((s.last_dof_vel - s.dof_vel) / s.dt).square().sum(dim=1)


@reward_term
def hip_pos(s: RewardState) -> torch.Tensor:
    """r_hip = Σ_hips (q − q0)²."""
    return s.dof_pos_error[:, s.hip_ids].square().sum(dim=1)


@reward_term
def collision(s: RewardState) -> torch.Tensor:
    """r_collision = #{thigh, calf bodies with ‖f‖ > 0.1 N}."""
    return (s.penalised_contact_force.norm(dim=-1) > 0.1).float().sum(dim=1)


@reward_term
def action_rate(s: RewardState) -> torch.Tensor:
    """r_a = ‖a_k − a_{k−1}‖₂ (the norm, not its square, as the baseline)."""
    return (s.actions - s.last_actions).norm(dim=1)


@reward_term
def delta_torques(s: RewardState) -> torch.Tensor:
    """r_Δτ = ‖τ_k − τ_{k−1}‖²."""
    return (s.torques - s.last_torques).square().sum(dim=1)


@reward_term
def torques(s: RewardState) -> torch.Tensor:
    """r_τ = ‖τ_k‖²."""
    return s.torques.square().sum(dim=1)


@reward_term
def feet_stumble(s: RewardState) -> torch.Tensor:
    """r_stumble = 1 if any foot has ‖f_xy‖ > 4·|f_z| (hitting a vertical face), else 0."""
    f = s.foot_contact_force
    return (f[..., :2].norm(dim=-1) > 4 * f[..., 2].abs()).any(dim=1).float()


@reward_term
def feet_edge(s: RewardState) -> torch.Tensor:
    """r_clearance = Σ_feet C_i · M(p_i): feet in contact on an edge cell."""
    return (s.foot_contact & s.foot_on_edge).float().sum(dim=1)


def check_scales(scales: dict) -> None:
    """ValueError unless `scales` weighs every registered term, and nothing else (a misspelt name
    would otherwise be a term silently left out, or a KeyError at the first step)."""
    unknown, missing = sorted(set(scales) - set(REWARD_TERMS)), sorted(set(REWARD_TERMS) - set(scales))
    if unknown or missing:
        raise ValueError("rewards.scales: " + "; ".join(
            ([f"unknown term(s) {unknown}"] if unknown else [])
            + ([f"no weight for {missing} (0 switches a term off)"] if missing else []))
            + f"; the terms are {sorted(REWARD_TERMS)}")


def total_reward(s: RewardState, scales: dict, only_positive: bool):
    """(reward (N,), dt-scaled terms (N, T)): dt · Σ wᵢ rᵢ, clipped at 0; the columns follow the
    order of `scales` (terms of weight 0 are not computed)."""
    terms = torch.stack([REWARD_TERMS[name](s) * (w * s.dt) for name, w in scales.items() if w != 0], dim=1)
    reward = terms.sum(dim=1)
    if only_positive:
        reward = reward.clamp(min=0.0)
    return reward, terms
