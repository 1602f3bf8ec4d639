"""What a sim-to-sim robustness run changes against training: physics, sensor noise, action latency
(`Probe`) and the remote camera (`VisionProbe`)."""

from dataclasses import dataclass

import mujoco
import numpy as np

from legged_gym.deploy import RobotState

# Observation noise per unit of --obs_noise, uniform in ±scale as legged_gym's noise_scales (its
# legged_robot_config.py: ang_vel 0.2, dof_pos 0.01, dof_vel 1.5, gravity 0.05, here on roll and pitch).
NOISE_SCALES = {"ang_vel": 0.2, "joint_pos": 0.01, "joint_vel": 1.5, "tilt": 0.05}


@dataclass
class Probe:
    """What a robustness run changes against training: physics settings, sensor noise, action latency."""

    cone: str | None = None  # "pyramidal" or "elliptic" (training: elliptic)
    solver_iterations: int | None = None  # training: 4
    timestep: float | None = None  # s (training: 0.005); control_dt must be a whole number of steps
    obs_noise: float = 0.0  # level: 1 is legged_gym's noise scales
    action_latency: int = 0  # control steps between the runtime's joint targets and the motors


def noisy(state: RobotState, level: float, rng: np.random.Generator) -> RobotState:
    """The robot's measurements with uniform noise of `level` × NOISE_SCALES; the tilt as a small rotation."""
    if level == 0.0:
        return state
    u = lambda scale, n: level * scale * rng.uniform(-1.0, 1.0, n)  # noqa: E731
    droll, dpitch = u(NOISE_SCALES["tilt"], 2)
    tilt = np.zeros(4)
    mujoco.mju_euler2Quat(tilt, np.array([droll, dpitch, 0.0]), "xyz")
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, state.base_quat_wxyz, tilt)
    return RobotState(base_quat_wxyz=quat, base_ang_vel=state.base_ang_vel + u(NOISE_SCALES["ang_vel"], 3),
                      joint_pos=state.joint_pos + u(NOISE_SCALES["joint_pos"], 12),
                      joint_vel=state.joint_vel + u(NOISE_SCALES["joint_vel"], 12), foot_contact=state.foot_contact)

@dataclass
class VisionProbe:
    """The remote camera against training: its dropout mode, R_s, and a shift of its nominal pose."""

    rd: str | None = None  # random | off | full (default: the run's training mode)
    sphere_radius: float | None = None  # R_s, m (default: the run's R_s^t)
    exo_shift: tuple = (0.0, 0.0, 0.0)  # m, added to the nominal world-frame offset from the base
