"""The robot-side controller: an export drives a Go2 through its low-level DDS interface.

It reads `rt/lowstate` (LowState_), builds the observation with the deploy runtime in the export's
joint order (mapped by name from the robot's motor order), runs the ONNX policy at the export's control
step and writes PD joint targets with the export's gains to `rt/lowcmd` (LowCmd_, with its CRC). A
student takes its depth from two streams (frames.py); the scandot teacher, which no robot sensor can
feed, takes its waypoint headings and terrain heights from a TeacherInputs_ topic.

Phases: stand-up (the joints move from where they are to the default pose), then the policy. Safety:
targets clamped to the joint ranges and the torque limits; a watchdog that switches to a damping
command, held for `hold_s` and then the run ends, when the robot's state stops arriving for
`state_timeout_s` (host clock), or when the policy's inputs (onboard frames, teacher inputs) are older
than `input_timeout_s` on the robot's clock. Ctrl-C, a non-finite action or any error in a step end
the same way.

Time: a robot whose `tick` is a clock (the simulated Go2) is run on it, so that a simulation slower
than real time is controlled as if it were not; the real Go2 is run on the host's monotonic clock, its
camera frames stamped on arrival.
"""

import time
from dataclasses import dataclass

import numpy as np

from legged_gym.deploy.frames import DdsDepthSource, StudentFrames
from legged_gym.deploy.go2 import RobotProfile, crc_ok, damping_cmd, low_cmd, robot_state
from legged_gym.deploy.go2_idl import LOW_CMD_TOPIC, LOW_STATE_TOPIC, LowCmd_, LowState_
from legged_gym.deploy.observations import ActionMapper, Command, Observer
from legged_gym.deploy.export import Export
from legged_gym.deploy.student import StudentRuntime
from legged_gym.deploy.parkour_idl import EGO_DEPTH_TOPIC, EXO_DEPTH_TOPIC, TEACHER_INPUTS_TOPIC, TeacherInputs_
from legged_gym.deploy.safety import ExportMismatch, StandUp, Watchdog, check_export, clamp_targets, gains

NS = 1e-9


@dataclass
class ControllerCfg:
    speed: float  # m/s, the commanded forward speed
    stand_s: float = 2.0  # stand-up duration (unitree_rl_gym's deploy_real moves to the default pose in 2 s)
    state_timeout_s: float = 0.1  # host seconds without a LowState_ before damping
    input_timeout_s: float = 0.5  # robot seconds an onboard frame or the teacher inputs may age
    damping_kd: float = 5.0  # N·m·s/rad (the Kd of Unitree's Go2 stand example)
    hold_s: float = 2.0  # how long the damping command is sent before the run ends
    connect_timeout_s: float = 30.0  # for the first LowState_
    contact_threshold: float | None = None  # foot_force reading of a contact (default: the profile's)


class Clock:
    """The controller's time: the robot's tick when it is a clock, else the host's monotonic clock."""

    def __init__(self, tick_s: float | None):
        self.tick_s, self.tick_time = tick_s, 0.0

    def observe(self, state: LowState_):
        if self.tick_s is not None:
            self.tick_time = state.tick * self.tick_s

    def __call__(self) -> float:
        return time.monotonic() if self.tick_s is None else self.tick_time


class TeacherPolicy:
    """The scandot teacher: its heading errors and terrain heights from the TeacherInputs_ topic."""

    def __init__(self, export: Export, bus, observer: Observer, clock: Clock):
        self.network = export.networks["policy"]
        self.reader = bus.reader(TEACHER_INPUTS_TOPIC, TeacherInputs_)
        self.points = len(observer.scan_points)
        self.observer, self.clock, self.inputs = observer, clock, None
        self.stamped_on_arrival = clock.tick_s is None

    def reset(self):
        pass

    def poll(self):
        for message in self.reader.take():
            if len(message.terrain_height_m) != self.points:
                raise ExportMismatch(f"the teacher inputs carry {len(message.terrain_height_m)} terrain heights, "
                                     f"the export's scan has {self.points} points")
            stamp = self.clock() if self.stamped_on_arrival else message.stamp_ns * NS
            self.inputs = (stamp, message)

    def stale(self, now: float, timeout_s: float) -> str | None:
        if self.inputs is None or now - self.inputs[0] > timeout_s:
            return f"no teacher inputs on {TEACHER_INPUTS_TOPIC} for {timeout_s:g} s"
        return None

    def command(self, speed: float) -> Command:
        m = self.inputs[1]
        return Command(speed=speed, delta_yaw=m.delta_yaw, delta_next_yaw=m.delta_next_yaw)

    def act(self, obs: dict) -> tuple[np.ndarray, dict]:
        m = self.inputs[1]
        scan = self.observer.scandots(np.array([0.0, 0.0, m.base_height_m]), np.asarray(m.terrain_height_m))
        action = self.network(proprio=obs["proprio"][None], history=obs["history"][None], scandots=scan[None])[0][0]
        return action, {}


class StudentPolicy:
    """The depth student: its encoder on each new onboard frame (with the remote frame of the same
    capture, or b_t = 0), its actor every step."""

    def __init__(self, export: Export, bus, clock: Clock, onboard=None):
        metadata = export.metadata
        if "ego" not in metadata["depth"]["cameras"]:
            raise ExportMismatch("the controller times a student's frames by its onboard camera; this export "
                                 f"reads only {metadata['depth']['cameras']}")
        self.runtime = StudentRuntime(metadata, export.networks["encoder"], export.networks["actor"])
        self.frames = StudentFrames(metadata["depth"])
        arrival = clock if clock.tick_s is None else None  # a host clock stamps frames as they come
        self.onboard = onboard or DdsDepthSource(bus, EGO_DEPTH_TOPIC, arrival)
        self.remote = DdsDepthSource(bus, EXO_DEPTH_TOPIC, arrival) if self.frames.remote else None

    def reset(self):
        self.runtime.reset()

    def poll(self):
        self.frames.add(ego=self.onboard.poll(), exo=self.remote.poll() if self.remote else ())

    def stale(self, now: float, timeout_s: float) -> str | None:
        ego = self.frames.ego
        if ego is None or now - ego.stamp_s > timeout_s:
            return f"no onboard depth frame for {timeout_s:g} s"
        return None

    def command(self, speed: float) -> Command:
        return Command(speed=speed)  # the student predicts the heading from depth

    def act(self, obs: dict) -> tuple[np.ndarray, dict]:
        ego, exo, remote_flag, fresh = self.frames.select()
        action = self.runtime.act(obs, ego, exo, remote_flag, fresh)
        return action, {"b_t": remote_flag, "fresh": fresh, "exo_zero": not exo.any(),
                        "ego_stamp": self.frames.ego.stamp_s}


class Controller:
    """`run()` drives the robot until the watchdog, Ctrl-C or a lost connection ends it; returns a summary."""

    def __init__(self, export: Export, profile: RobotProfile, bus, cfg: ControllerCfg, onboard=None,
                 keep_trace: bool = True):
        metadata = export.metadata
        self.joints = check_export(metadata, profile)
        threshold = profile.foot_contact_threshold if cfg.contact_threshold is None else cfg.contact_threshold
        if threshold is None:
            raise ExportMismatch(f"the {profile.name}'s foot_force scale is not known here: give the reading of a "
                                 "foot contact (--contact_threshold; compare the robot standing and lifted)")
        self.contact_threshold = threshold
        self.metadata, self.profile, self.cfg = metadata, profile, cfg
        self.observer, self.mapper = Observer(metadata), ActionMapper(metadata)
        self.kp, self.kd = gains(metadata)
        self.default = np.asarray(metadata["default_joint_angles"], dtype=np.float64)
        self.control_dt = float(metadata["control_dt"])
        self.joint_range = profile.joint_range[self.joints.motor]
        self.torque_limit = profile.torque_limit[self.joints.motor]
        self.clock = Clock(profile.tick_s)
        if "depth" in metadata:
            self.policy = StudentPolicy(export, bus, self.clock, onboard)
        else:
            self.policy = TeacherPolicy(export, bus, self.observer, self.clock)
        self.bus = bus  # the participant lives as long as its readers and writers
        self.states = bus.reader(LOW_STATE_TOPIC, LowState_)
        self.commands = bus.writer(LOW_CMD_TOPIC, LowCmd_)
        self.trace, self.keep_trace, self.bad_crc = [], keep_trace, 0
        self.steps = {"stand": 0, "policy": 0}

    # ---- the loop ------------------------------------------------------------------------------
    def _newest_state(self):
        """The newest LowState_ with a valid CRC among those waiting, or None."""
        valid = None
        for state in self.states.take():
            if crc_ok(state):
                valid = state
            else:
                self.bad_crc += 1
        return valid

    def _first_state(self, robot_alive) -> LowState_:
        deadline = time.monotonic() + self.cfg.connect_timeout_s
        while time.monotonic() < deadline and robot_alive():
            self.states.wait(min(0.1, deadline - time.monotonic()))
            state = self._newest_state()
            if state is not None:
                return state
        raise TimeoutError(f"no {LOW_STATE_TOPIC} from the robot in {self.cfg.connect_timeout_s:g} s"
                           if robot_alive() else f"the robot's process ended before its first {LOW_STATE_TOPIC}")

    def run(self, robot_alive=lambda: True) -> dict:
        """`robot_alive()`: False once the robot's process is known to have ended (a simulated Go2)."""
        state = self._first_state(robot_alive)
        watchdog = Watchdog(self.cfg.state_timeout_s, time.monotonic())
        self.clock.observe(state)
        robot = robot_state(state, self.joints, self.contact_threshold)
        self.stand = StandUp(robot.joint_pos, self.default, self.cfg.stand_s, self.clock())
        self.phase, next_act, self.policy_start = "stand", self.clock(), None
        print(f"[deploy] {self.profile.name} connected; standing up for {self.cfg.stand_s:g} s", flush=True)
        try:
            while True:
                if state is not None:
                    self.policy.poll()
                    now = self.clock()
                    if now >= next_act - 0.5 * self.profile.state_period_s:
                        reason = self._act(state, now)
                        if reason is not None:
                            return self._damp(reason)
                        next_act = max(next_act + self.control_dt, now)
                wall = time.monotonic()
                if watchdog.expired(wall):
                    return self._damp(f"no {LOW_STATE_TOPIC} for {1e3 * self.cfg.state_timeout_s:.0f} ms")
                self.states.wait(min(watchdog.remaining(wall), self.control_dt))
                state = self._newest_state()
                if state is not None:
                    watchdog.feed(time.monotonic())
                    self.clock.observe(state)
        except KeyboardInterrupt:
            return self._damp("interrupted")
        except Exception as err:  # a failing step must not leave the robot on its last targets
            return self._damp(f"error: {type(err).__name__}: {err}")

    def _act(self, state: LowState_, now: float) -> str | None:
        """One control step at robot time `now`: publishes a command, or returns why it cannot."""
        robot = robot_state(state, self.joints, self.contact_threshold)
        if self.phase == "stand" and self.stand.done(now):
            stale = self.policy.stale(now, self.cfg.input_timeout_s)
            if stale is None:
                self.phase, self.policy_start = "policy", now
                self.observer.reset(), self.mapper.reset(), self.policy.reset()
                print(f"[deploy] standing; the policy runs from t = {now:.2f} s", flush=True)
            elif now - self.stand.t0 - self.stand.seconds > self.cfg.input_timeout_s:
                return stale
        if self.phase == "stand":
            targets = self.stand.targets(now)
            self.record({"t": now, "phase": "stand"})
        else:
            stale = self.policy.stale(now, self.cfg.input_timeout_s)
            if stale is not None:
                return stale
            obs = self.observer.observe(robot, self.policy.command(self.cfg.speed))
            action, info = self.policy.act(obs)
            if not np.isfinite(action).all():
                return "the policy's action is not finite"
            targets = self.mapper.targets(action)
            self.observer.record_action(self.mapper.clipped(action))
            self.record({"t": now, "phase": "policy", **info})
        targets = clamp_targets(targets, robot.joint_pos, robot.joint_vel, self.kp, self.kd, self.joint_range,
                                self.torque_limit)
        self.commands.write(low_cmd(self.joints.to_motors(targets), self.joints.to_motors(self.kp),
                                    self.joints.to_motors(self.kd)))
        return None

    def record(self, entry: dict):
        """One control step in the trace (kept only when asked: a robot runs for hours)."""
        self.steps[entry["phase"]] += 1
        if self.keep_trace:
            self.trace.append(entry)

    def _damp(self, reason: str) -> dict:
        """Send the damping command every control step for hold_s (host clock), then end."""
        print(f"[deploy] {reason}: damping for {self.cfg.hold_s:g} s", flush=True)
        command = damping_cmd(self.cfg.damping_kd, len(self.joints.motor))
        end = time.monotonic() + self.cfg.hold_s
        sent = 0
        while True:
            self.commands.write(command)
            sent += 1
            if time.monotonic() + self.control_dt > end:
                break
            time.sleep(self.control_dt)
        return {"reason": reason, "policy_steps": self.steps["policy"], "stand_steps": self.steps["stand"],
                "bad_crc": self.bad_crc, "damping_commands": sent, "policy_start": self.policy_start}
