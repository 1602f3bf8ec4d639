"""What keeps a robot safe around the policy: the export checked against the robot before anything
moves, a stand-up from wherever the joints are to the policy's default pose, joint targets clamped to
the joint ranges and to what the motors' torque limits allow, and a watchdog deadline.
"""

import numpy as np

from legged_gym.deploy.go2 import JointMap, RobotProfile


class ExportMismatch(ValueError):
    """The export cannot drive this robot; the message says why, in one line."""


def gains(metadata: dict) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd) per joint in the export's order: a scalar or one value per joint."""
    n = len(metadata["joint_order"])
    try:
        return tuple(np.broadcast_to(np.asarray(metadata[k], dtype=np.float64), (n,)).copy() for k in ("kp", "kd"))
    except ValueError:
        raise ExportMismatch(f"the export's kp and kd must be one number or {n}, got {metadata['kp']!r}, "
                             f"{metadata['kd']!r}") from None


def check_export(metadata: dict, profile: RobotProfile) -> JointMap:
    """The export's joints, default pose, gains and rates against the robot's; its JointMap if they fit."""
    try:
        joints = JointMap(metadata["joint_order"], profile)
    except ValueError as err:
        raise ExportMismatch(str(err)) from None
    default = joints.to_motors(metadata["default_joint_angles"])
    low, high = profile.joint_range.T
    outside = [profile.motor_joints[m] for m in np.flatnonzero((default < low) | (default > high))]
    if outside:
        raise ExportMismatch(f"the export's default pose is outside the {profile.name}'s joint ranges at {outside}")
    kp, kd = gains(metadata)
    if not (np.isfinite(kp).all() and np.isfinite(kd).all() and (kp > 0).all() and (kd >= 0).all()):
        raise ExportMismatch(f"the export's PD gains must be finite, kp > 0 and kd ≥ 0, got kp {metadata['kp']}, "
                             f"kd {metadata['kd']}")
    control_dt, period = float(metadata["control_dt"]), profile.state_period_s
    ratio = control_dt / period
    if not (control_dt > 0 and ratio >= 1 and abs(ratio - round(ratio)) < 1e-6):
        raise ExportMismatch(f"the export's control step {control_dt:g} s is not a whole number of the "
                             f"{profile.name}'s state periods ({period:g} s)")
    return joints


class StandUp:
    """Joint targets moving linearly from the measured pose to the default pose over `seconds`."""

    def __init__(self, start: np.ndarray, default: np.ndarray, seconds: float, t0: float):
        self.start, self.default = np.asarray(start, dtype=np.float64), np.asarray(default, dtype=np.float64)
        self.seconds, self.t0 = float(seconds), float(t0)

    def fraction(self, t: float) -> float:
        return 1.0 if self.seconds <= 0 else float(np.clip((t - self.t0) / self.seconds, 0.0, 1.0))

    def targets(self, t: float) -> np.ndarray:
        a = self.fraction(t)
        return (1.0 - a) * self.start + a * self.default

    def done(self, t: float) -> bool:
        return self.fraction(t) >= 1.0


def clamp_targets(targets, q, dq, kp, kd, joint_range, torque_limit) -> np.ndarray:
    """Targets within the joint ranges, then within the band where the PD torque at the measured state,
    kp (target − q) − kd dq, stays inside ±torque_limit (all arrays in one joint order)."""
    low, high = np.asarray(joint_range, dtype=np.float64).T
    t = np.clip(targets, low, high)
    kp, kd, q, dq = (np.asarray(v, dtype=np.float64) for v in (kp, kd, q, dq))
    return np.clip(t, q + (kd * dq - torque_limit) / kp, q + (kd * dq + torque_limit) / kp)


class Watchdog:
    """Expires when `feed` has not been called for `deadline_s` (on a monotonic clock)."""

    def __init__(self, deadline_s: float, now: float):
        self.deadline_s, self.last = float(deadline_s), float(now)

    def feed(self, now: float):
        self.last = float(now)

    def remaining(self, now: float) -> float:
        return self.last + self.deadline_s - now

    def expired(self, now: float) -> bool:
        return self.remaining(now) < 0
