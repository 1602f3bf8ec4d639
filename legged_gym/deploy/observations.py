"""The policy's observation built from raw robot state, as a program on the robot builds it.

Written against the export's metadata (`<run>/exported/<teacher|student>.json`, written by play.py),
not against the training env: the proprioceptive terms in their order and sizes, the scales, the
default joint angles, the history length and which of its slots are zeroed, the scandot grid. NumPy
only; one robot (no batch axis), as on the robot.

Per control step (50 Hz): `observe(state, ...)` returns the inputs of the exported networks
(`proprio`, `history`, and for the teacher `scandots`), then `ActionMapper.targets(action)` turns the
policy's action into joint position targets for the PD loop. `reset()` starts an episode.
"""

from dataclasses import dataclass

import numpy as np

NUM_JOINTS = 12  # the Go2's, in the metadata's joint_order


def euler_xyz(quat_wxyz: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a unit quaternion q = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return float(roll), float(pitch), float(yaw)


def heading_error(target_xy, base_xy, yaw: float) -> float:
    """Heading of (target − base) minus the base yaw, wrapped to [−π, π)."""
    d = np.asarray(target_xy, dtype=np.float64) - np.asarray(base_xy, dtype=np.float64)
    return float(np.remainder(np.arctan2(d[1], d[0]) - yaw + np.pi, 2 * np.pi) - np.pi)


@dataclass
class RobotState:
    """What the robot measures at one control step."""

    base_quat_wxyz: np.ndarray  # (4,) IMU orientation, world frame
    base_ang_vel: np.ndarray  # (3,) rad/s, gyro, base frame
    joint_pos: np.ndarray  # (12,) rad, in the metadata's joint_order
    joint_vel: np.ndarray  # (12,) rad/s
    foot_contact: np.ndarray  # (4,) bool, FL FR RL RR: contact force above the threshold this step


@dataclass
class Command:
    """What the robot is told: a forward speed, and (teacher only) the heading errors to its next two
    waypoints; the student predicts those from depth, so it is given zeros there."""

    speed: float  # m/s
    delta_yaw: float = 0.0  # rad, to the current waypoint
    delta_next_yaw: float = 0.0  # rad, to the one after
    flat_terrain: bool = False  # the env's terrain class flag (False on an obstacle course)


# Each proprio term from (state, command, observer, filtered contacts), by its metadata name.
PROPRIO_TERMS = {
    "ang_vel": lambda st, cmd, ob, contact: np.asarray(st.base_ang_vel) * ob.scales["ang_vel"],
    "roll": lambda st, cmd, ob, contact: [euler_xyz(st.base_quat_wxyz)[0]],
    "pitch": lambda st, cmd, ob, contact: [euler_xyz(st.base_quat_wxyz)[1]],
    "delta_yaw": lambda st, cmd, ob, contact: [cmd.delta_yaw],
    "delta_next_yaw": lambda st, cmd, ob, contact: [cmd.delta_next_yaw],
    "command": lambda st, cmd, ob, contact: [cmd.speed],
    "not_flat": lambda st, cmd, ob, contact: [0.0 if cmd.flat_terrain else 1.0],
    "flat": lambda st, cmd, ob, contact: [1.0 if cmd.flat_terrain else 0.0],
    "dof_pos": lambda st, cmd, ob, contact: np.asarray(st.joint_pos) - ob.default_pos,
    "dof_vel": lambda st, cmd, ob, contact: np.asarray(st.joint_vel) * ob.scales["dof_vel"],
    "last_action": lambda st, cmd, ob, contact: ob.last_action,
    "contact": lambda st, cmd, ob, contact: contact.astype(np.float64) - 0.5,
}


class Observer:
    """Builds proprio, its history and the scandots from RobotState, one step at a time."""

    def __init__(self, metadata: dict):
        obs = metadata["observation"]
        self.terms = [(name, int(size)) for name, size in obs["proprio_terms"]]
        self.num_proprio = sum(size for _, size in self.terms)
        start, stop = obs["slices"]["proprio"]
        if stop - start != self.num_proprio:
            raise ValueError(f"proprio_terms add up to {self.num_proprio}, the proprio slice to {stop - start}")
        missing = [name for name, _ in self.terms if name not in PROPRIO_TERMS]
        if missing:
            raise ValueError(f"the metadata asks for proprio terms this runtime does not know: {missing}")
        self.scales = obs["scales"]
        self.default_pos = np.asarray(metadata["default_joint_angles"], dtype=np.float64)
        self.history_len = int(obs["history_len"])
        self.zeroed = slice(*obs["history_zeroed"])
        scan = obs.get("scandots")
        self.scan_points = None if scan is None else np.stack(
            np.meshgrid(scan["x_points"], scan["y_points"], indexing="ij"), axis=-1).reshape(-1, 2)
        self.scan = scan
        self.reset()

    def reset(self):
        """A new episode: no last action, no contact memory, the history refilled at the next frames."""
        self.last_action = np.zeros(NUM_JOINTS)
        self.last_contact = np.zeros(4, dtype=bool)
        self.history = np.zeros((self.history_len, self.num_proprio))
        self.step = 0  # observations since the reset

    def record_action(self, action: np.ndarray):
        """The policy's (clipped) action of this step: the next observation's last-action term."""
        self.last_action = np.asarray(action, dtype=np.float64).copy()

    def proprio(self, state: RobotState, command: Command) -> np.ndarray:
        """The proprioceptive vector, term by term in the metadata's order."""
        contact = np.asarray(state.foot_contact, dtype=bool)
        # The contact filter: contact now or at the previous step; the first frame after a reset has none.
        filtered = np.zeros(4, dtype=bool) if self.step == 0 else contact | self.last_contact
        self.last_contact = contact if self.step > 0 else np.zeros(4, dtype=bool)
        inputs = (state, command, self, filtered)
        return np.concatenate([np.asarray(PROPRIO_TERMS[name](*inputs), dtype=np.float64) for name, _ in self.terms])

    def scandots(self, base_pos: np.ndarray, heights: np.ndarray) -> np.ndarray:
        """The teacher's terrain input from the heights (m, world z) under `scan_world_xy`'s points."""
        sc = self.scan
        return np.clip(base_pos[2] - sc["height_offset_m"] - np.asarray(heights), -sc["clip"], sc["clip"])

    def scan_world_xy(self, base_xy: np.ndarray, yaw: float) -> np.ndarray:
        """(P, 2) world xy of the scan points: the grid in the base's yaw frame around the base."""
        c, s = np.cos(yaw), np.sin(yaw)
        px, py = self.scan_points[:, 0], self.scan_points[:, 1]
        return np.stack([c * px - s * py, s * px + c * py], axis=1) + np.asarray(base_xy)[:2]

    def observe(self, state: RobotState, command: Command) -> dict:
        """{"proprio", "history"} for this step (the history as the policy reads it: the frames before
        this one), then this frame is pushed into the history (its zeroed slots cleared)."""
        clip = self.scales["clip_observations"]
        proprio = self.proprio(state, command)
        out = {"proprio": np.clip(proprio, -clip, clip), "history": np.clip(self.history.reshape(-1), -clip, clip)}
        frame = proprio.copy()
        frame[self.zeroed] = 0.0
        if self.step <= 1:  # the first two frames of an episode fill the whole history
            self.history[:] = frame
        else:
            self.history = np.concatenate([self.history[1:], frame[None]], axis=0)
        self.step += 1
        return out


class ActionMapper:
    """Policy action → joint position targets: clipped, delayed by `action_delay_steps` control steps,
    scaled about the default pose; the PD loop tracks the targets with the metadata's kp and kd."""

    def __init__(self, metadata: dict):
        self.clip = float(metadata["action_clip"])
        self.scale = float(metadata["action_scale"])
        self.delay = int(metadata["action_delay_steps"])
        self.default_pos = np.asarray(metadata["default_joint_angles"], dtype=np.float64)
        self.reset()

    def reset(self):
        self.queue = np.zeros((self.delay + 1, NUM_JOINTS))

    def clipped(self, action: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(action, dtype=np.float64), -self.clip, self.clip)

    def targets(self, action: np.ndarray) -> np.ndarray:
        """Joint targets of this control step for the policy's `action`."""
        self.queue = np.concatenate([self.queue[1:], self.clipped(action)[None]], axis=0)
        return self.default_pos + self.scale * self.queue[0]
