"""The Unitree Go2 as a controller sees it through SDK 2: its motors' order, joint ranges, torque limits
and state rate, and the conversions between its messages and the deploy runtime's RobotState and
joint targets (docs/deploy.md gives each fact's source).

The export names its joints (`joint_order`); the robot's messages index motors 0…11 as FR, FL, RR, RL,
each hip, thigh, calf. `JointMap` maps one onto the other by name, so an export in any joint order
drives the right motors.
"""

from dataclasses import dataclass

import numpy as np

from legged_gym.deploy.crc import crc
from legged_gym.deploy.go2_idl import HEAD, LEVEL_LOW, MOTOR_SERVO, LowCmd_, LowState_
from legged_gym.deploy.observations import RobotState

LEGS = ("FR", "FL", "RR", "RL")  # the motors' leg order (unitree_sdk2_python, go2 unitree_legged_const.py)
MOTOR_JOINTS = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in ("hip", "thigh", "calf"))
RUNTIME_FEET = ("FL", "FR", "RL", "RR")  # RobotState.foot_contact's order
JOINT_RANGE = {"hip": (-1.0472, 1.0472), "front_thigh": (-1.5708, 3.4907), "rear_thigh": (-0.5236, 4.5379),
               "calf": (-2.7227, -0.83776)}  # rad (the Go2 URDF)
TORQUE_LIMIT = {"hip": 23.7, "thigh": 23.7, "calf": 45.43}  # N·m (the Go2 URDF)


def _joint_class(joint: str) -> str:
    leg, part = joint.split("_")[:2]
    return f"{'front' if leg[0] == 'F' else 'rear'}_thigh" if part == "thigh" else part


@dataclass(frozen=True)
class RobotProfile:
    """What the controller must know of a robot: its motors by name, their limits, how often it
    publishes its state, and whether its `tick` is a clock the camera streams are stamped on."""

    name: str
    state_period_s: float  # between two LowState_ messages
    tick_s: float | None  # seconds per LowState_.tick, None: the controller keeps time on its host's clock
    motor_joints: tuple = MOTOR_JOINTS
    foot_contact_threshold: float | None = None  # foot_force reading of a contact; None: unknown, to be given

    @property
    def joint_range(self) -> np.ndarray:
        """(12, 2) rad, in motor order."""
        return np.array([JOINT_RANGE[_joint_class(j)] for j in self.motor_joints])

    @property
    def torque_limit(self) -> np.ndarray:
        """(12,) N·m, in motor order."""
        return np.array([TORQUE_LIMIT[j.split("_")[1]] for j in self.motor_joints])


# The real Go2: a 500 Hz low-level loop (Unitree's Go2 examples write every 2 ms); its foot_force scale
# and tick unit are not in the sources, so the host clock keeps time and the contact threshold must be
# given for the robot (deploy.py --contact_threshold).
GO2 = RobotProfile("Go2", state_period_s=0.002, tick_s=None)
# The simulated Go2 (legged_gym/eval/sim_go2.py): 200 Hz physics, its tick in milliseconds of simulated
# time, its foot_force the contact force in whole newtons (training's contact threshold is 2 N).
SIMULATED_GO2 = RobotProfile("simulated Go2", state_period_s=0.005, tick_s=0.001, foot_contact_threshold=2.0)


class JointMap:
    """Export joint order ↔ motor index, by joint name."""

    def __init__(self, joint_order, profile: RobotProfile):
        missing = sorted(set(profile.motor_joints) - set(joint_order))
        unknown = sorted(set(joint_order) - set(profile.motor_joints))
        if missing or unknown or len(joint_order) != len(profile.motor_joints):
            raise ValueError(f"the export's joints {list(joint_order)} are not the {profile.name}'s 12 "
                             f"(missing {missing}, unknown {unknown})")
        self.motor = np.array([profile.motor_joints.index(j) for j in joint_order])  # export i → motor
        feet = [j.split("_")[0] for j in profile.motor_joints[::3]]
        self.foot = np.array([feet.index(leg) for leg in RUNTIME_FEET])  # runtime foot k → message slot

    def to_motors(self, values) -> np.ndarray:
        """(12,) in export order → (12,) in motor order."""
        out = np.empty(len(self.motor))
        out[self.motor] = values
        return out

    def to_export(self, values) -> np.ndarray:
        """(12,) in motor order → (12,) in export order."""
        return np.asarray(values, dtype=np.float64)[self.motor]


def robot_state(message: LowState_, joints: JointMap, contact_threshold: float) -> RobotState:
    """What the deploy runtime reads of a LowState_, in the export's joint order."""
    motors = message.motor_state[: len(joints.motor)]
    imu = message.imu_state
    return RobotState(base_quat_wxyz=np.asarray(imu.quaternion, dtype=np.float64),
                      base_ang_vel=np.asarray(imu.gyroscope, dtype=np.float64),
                      joint_pos=joints.to_export([m.q for m in motors]),
                      joint_vel=joints.to_export([m.dq for m in motors]),
                      foot_contact=np.asarray(message.foot_force, dtype=np.float64)[joints.foot] >= contact_threshold)


def _f32(values) -> list:
    """Values as the message will carry them (float32), so that a command equals its wire form."""
    return [float(v) for v in np.asarray(values, dtype=np.float32)]


def low_cmd(q, kp, kd, dq=0.0, tau=0.0) -> LowCmd_:
    """A LowCmd_ for the first len(q) motors (motor order): PD servo mode, crc filled in."""
    n = len(q)
    q, dq, tau, kp, kd = (_f32(np.broadcast_to(np.asarray(v, dtype=np.float64), (n,))) for v in (q, dq, tau, kp, kd))
    message = LowCmd_(head=list(HEAD), level_flag=LEVEL_LOW)
    for m in range(n):
        message.motor_cmd[m].mode = MOTOR_SERVO
        message.motor_cmd[m].q, message.motor_cmd[m].dq, message.motor_cmd[m].tau = q[m], dq[m], tau[m]
        message.motor_cmd[m].kp, message.motor_cmd[m].kd = kp[m], kd[m]
    message.crc = crc(message)
    return message


def damping_cmd(kd: float, num_motors: int = 12) -> LowCmd_:
    """No stiffness, only damping: the joints give way slowly instead of holding or dropping."""
    return low_cmd(np.zeros(num_motors), 0.0, kd)


def crc_ok(message) -> bool:
    return crc(message) == message.crc
