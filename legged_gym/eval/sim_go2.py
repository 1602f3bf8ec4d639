"""A simulated Go2 that speaks the real one's DDS interface: sim2sim's world (one tile of terrain/'s
boxes with the Go2 in C MuJoCo, sim2sim_world/) publishes the robot's low-level state on
`rt/lowstate`, a student's two depth streams and the teacher's inputs, and applies the joint commands
it receives on `rt/lowcmd`, at the robot's rates in simulated time: 200 Hz physics, 50 Hz control
steps of the export, 10 Hz depth frames delivered with training's 20 ms latency.

The motors apply what each MotorCmd_ asks, as the Go2's motor drivers and Unitree's own MuJoCo bridge
(unitree_mujoco, `simulate_python/unitree_sdk2py_bridge.py`) do: tau + kp (q − q_meas) + kd (dq − dq_meas),
clipped to the model's torque limits; a command whose CRC fails is dropped. The world is the one
sim2sim builds for the same export, tile and seed (the same reset, the same cameras' draws and remote
dropout), so that an episode run over DDS can be compared with sim2sim's.

Modes: `lockstep` (default) publishes the state once per control step and waits for the command that
answers it, so the episode is the same however fast either process runs; `realtime` paces the physics
to the wall clock, publishes the state at every physics step and applies the newest command, as a
robot does. Probes for a controller's safety: `cut_remote_at` stops the remote depth stream, and
`stop_state_at` stops the state stream. Whenever the state stops (at that time or at the episode's
end), the commands that still arrive in the next `listen_s` are recorded.
The simulated robot's own protection: commands that stop for `command_timeout_s` end the episode.
"""

import time
from dataclasses import asdict, dataclass, field
from types import SimpleNamespace

import mujoco
import numpy as np
import torch

from legged_gym.deploy.dds import Bus
from legged_gym.deploy.frames import Frame, frame_message
from legged_gym.deploy.go2 import SIMULATED_GO2, crc_ok
from legged_gym.deploy.go2_idl import LOW_CMD_TOPIC, LOW_STATE_TOPIC, LowCmd_, LowState_
from legged_gym.deploy.crc import crc
from legged_gym.deploy.observations import Observer, euler_xyz
from legged_gym.deploy.parkour_idl import (EGO_DEPTH_TOPIC, EXO_DEPTH_TOPIC, TEACHER_INPUTS_TOPIC, DepthFrame_,
                                           TeacherInputs_)
from legged_gym.eval.sim2sim_world import (CameraRig, Course, Progress, VisionProbe, control_decimation,
                                           reset_course, tile_set)

TICK_S = SIMULATED_GO2.tick_s
TRACK_EVERY = 5  # control steps between two samples of the base's progress in the result


@dataclass
class Scenario:
    """The episode the simulated Go2 runs, and what it does to the controller."""

    terrain: str = "gap"
    difficulty: float = 0.5
    seed: int = 1  # the tile and the reset noise, as sim2sim's --seed (its first episode)
    seconds: float = 22.0  # simulated time, stand-up included
    vision: VisionProbe = field(default_factory=VisionProbe)
    realtime: bool = False
    cut_remote_at: float | None = None  # s: no remote depth frame from then on
    stop_state_at: float | None = None  # s: no state from then on; the commands still coming are recorded
    listen_s: float = 1.5  # how long (host seconds) commands are recorded after the last state
    connect_timeout_s: float = 60.0  # for the controller's first command
    command_timeout_s: float = 2.0  # host seconds without a command before the robot damps and ends


class RawDepthRig(CameraRig):
    """The student's cameras as a camera gives them, raw planar metres: the controller processes them."""

    def __init__(self, course: Course, metadata: dict, run: dict):
        super().__init__(course, metadata, run)
        self.cfg = SimpleNamespace(resize=(self.processor.height, self.processor.width))

    def render(self) -> torch.Tensor:
        return self.render_raw()


class SimulatedGo2:
    """One episode on one tile, served over DDS; `run()` returns its result."""

    def __init__(self, metadata: dict, run: dict, bus: Bus, scenario: Scenario):
        t = run["env_cfg"]["terrain"]
        self.course = Course(tile_set(t, t["preset"], scenario.terrain, scenario.difficulty, scenario.seed), metadata)
        self.metadata, self.run_cfg, self.scenario = metadata, run, scenario
        m = self.course.model
        self.control_dt = float(metadata["control_dt"])
        self.decimation = control_decimation(self.control_dt, m.opt.timestep)
        names = SIMULATED_GO2.motor_joints
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
        self.qpos = np.array([m.jnt_qposadr[j] for j in joints])
        self.dof = np.array([m.jnt_dofadr[j] for j in joints])
        self.actuator = np.array([int(np.flatnonzero(m.actuator_trnid[:, 0] == j)[0]) for j in joints])
        feet = [n.split("_")[0] for n in names[::3]]
        self.foot = np.array([("FL", "FR", "RL", "RR").index(leg) for leg in feet])  # message slot → Course foot
        self.bus = bus  # the participant lives as long as its readers and writers
        self.states = bus.writer(LOW_STATE_TOPIC, LowState_)
        self.commands = bus.reader(LOW_CMD_TOPIC, LowCmd_)
        self.student = "depth" in metadata
        if self.student:
            self.ego_writer = bus.writer(EGO_DEPTH_TOPIC, DepthFrame_)
            self.exo_writer = bus.writer(EXO_DEPTH_TOPIC, DepthFrame_)
        else:
            self.inputs_writer = bus.writer(TEACHER_INPUTS_TOPIC, TeacherInputs_)
            self.observer = Observer(metadata)  # for the export's scan points
        self.sensor_writers = [self.ego_writer, self.exo_writer] if self.student else [self.inputs_writer]
        self.bad_crc = self.received = 0
        self.last_state_wall = time.monotonic()
        self.motors_off()

    # ---- the motors ------------------------------------------------------------------------------
    def motors_off(self):
        m = self.course.model
        m.actuator_gainprm[self.actuator, 0] = 0.0
        m.actuator_biasprm[self.actuator, :3] = 0.0

    def apply(self, command: LowCmd_):
        """Each motor: tau + kp (q − q_meas) + kd (dq − dq_meas), as MuJoCo position-actuator parameters."""
        m, d = self.course.model, self.course.data
        for slot, a in enumerate(self.actuator):
            c = command.motor_cmd[slot]
            m.actuator_gainprm[a, 0] = c.kp
            m.actuator_biasprm[a, 0] = c.kd * c.dq + c.tau
            m.actuator_biasprm[a, 1] = -c.kp
            m.actuator_biasprm[a, 2] = -c.kd
            d.ctrl[a] = c.q

    def newest_command(self) -> LowCmd_ | None:
        newest = None
        for command in self.commands.take():
            self.received += 1
            if crc_ok(command):
                newest = command
            else:
                self.bad_crc += 1
        return newest

    # ---- what the robot publishes ------------------------------------------------------------------
    def state(self, t: float) -> LowState_:
        d = self.course.data
        message = LowState_(tick=int(round(t / TICK_S)) & 0xFFFFFFFF)
        imu = message.imu_state
        imu.quaternion = [float(v) for v in d.qpos[3:7]]
        imu.gyroscope = [float(v) for v in d.qvel[3:6]]  # a free joint's angular velocity is in the body frame
        imu.rpy = list(euler_xyz(d.qpos[3:7]))
        for slot in range(len(self.qpos)):
            motor = message.motor_state[slot]
            motor.q, motor.dq = float(d.qpos[self.qpos[slot]]), float(d.qvel[self.dof[slot]])
            motor.tau_est = float(d.actuator_force[self.actuator[slot]])
        message.foot_force = [int(min(f, 32767)) for f in self.course.foot_forces()[self.foot]]  # whole newtons
        message.crc = crc(message)
        return message

    def teacher_inputs(self, t: float, progress: Progress) -> TeacherInputs_:
        d = self.course.data
        command = progress.command(0.0, heading=True)
        _, _, yaw = euler_xyz(d.qpos[3:7])
        heights = self.course.heights_at(self.observer.scan_world_xy(d.qpos[0:2], yaw))
        return TeacherInputs_(stamp_ns=int(round(t * 1e9)), delta_yaw=command.delta_yaw,
                              delta_next_yaw=command.delta_next_yaw, base_height_m=float(d.qpos[2]),
                              terrain_height_m=[float(h) for h in heights])

    def depth_frames(self, pipeline, step: int, t: float):
        """The frames the training's vision pipeline delivers at this control step, as DDS messages."""
        images, flags = pipeline.step(step)
        if not bool(pipeline.images.fresh[0]):
            return
        frame_id = int(pipeline.images.delivered_id[0])
        captured = frame_id * pipeline.images.update_interval * self.control_dt
        raw = images[0].numpy()
        self.ego_writer.write(frame_message(Frame(captured, frame_id, raw[0])))
        cut = self.scenario.cut_remote_at is not None and t >= self.scenario.cut_remote_at
        if bool(flags[0, 0] > 0) and not cut:
            self.exo_writer.write(frame_message(Frame(captured, frame_id, raw[1])))

    # ---- the episode -------------------------------------------------------------------------------
    def publish_state(self, t: float):
        message = self.state(t)
        self.last_state_wall = time.monotonic()  # before the write, which may return after the delivery
        self.states.write(message)

    def await_controller(self) -> bool:
        """Until the controller reads every stream and writes commands (at most connect_timeout_s)."""
        deadline = time.monotonic() + self.scenario.connect_timeout_s
        while time.monotonic() < deadline:
            if self.commands.matched() and all(w.matched() for w in (self.states, *self.sensor_writers)):
                return True
            time.sleep(0.01)
        return False

    def run(self) -> dict:
        """The episode: from sim2sim's reset of the same tile and seed to a fall, the last waypoint, the
        time limit, or the controller's silence."""
        s, m, d = self.scenario, self.course.model, self.course.data
        reset_course(self.course, self.metadata, self.run_cfg, np.random.default_rng(s.seed))
        self.motors_off()
        progress = Progress(self.course, self.run_cfg, self.control_dt)
        pipeline = rig = None
        if self.student:
            rig = RawDepthRig(self.course, self.metadata, self.run_cfg)
            pipeline = rig.pipeline(s.vision, torch.Generator().manual_seed(s.seed))
        max_steps, physics_dt = int(round(s.seconds / self.control_dt)), m.opt.timestep
        outcome, steps = ("time-out", max_steps) if self.await_controller() else ("no controller", 0)
        wall0 = last_command = time.monotonic()
        track = []  # the base's forward distance from the spawn point, every TRACK_EVERY control steps
        try:
            for step in range(max_steps if outcome == "time-out" else 0):
                t = step * self.control_dt
                if s.stop_state_at is not None and t >= s.stop_state_at:
                    outcome, steps = "state stopped", step
                    break
                if self.student:
                    self.depth_frames(pipeline, step, t)
                else:
                    self.inputs_writer.write(self.teacher_inputs(t, progress))
                if not s.realtime:  # written after the sensors, from the same participant: received after them
                    self.publish_state(t)
                    command = self.newest_command() if self.commands.wait(s.command_timeout_s) else None
                    if command is not None:
                        self.apply(command)
                        last_command = time.monotonic()
                for sub in range(self.decimation):
                    if s.realtime:
                        now = t + sub * physics_dt
                        time.sleep(max(0.0, wall0 + now - time.monotonic()))
                        self.publish_state(now)
                        command = self.newest_command()
                        if command is not None:
                            self.apply(command)
                            last_command = time.monotonic()
                    mujoco.mj_step(m, d)
                if time.monotonic() - last_command > s.command_timeout_s:
                    outcome, steps = "commands stopped", step + 1
                    break
                if step % TRACK_EVERY == 0:
                    track.append(round(float(d.qpos[0] - self.course.spawn[0]), 4))
                result = progress.update()
                if result is not None:
                    outcome, steps = result, step + 1
                    break
        finally:
            if rig is not None:
                rig.close()
        after_stop = self.listen() if outcome != "no controller" else []  # the controller's answer to silence
        seconds = round(steps * self.control_dt, 3)
        return {"outcome": outcome, "goals": progress.goal, "steps": steps, "seconds": seconds,
                "commands_received": self.received, "bad_crc": self.bad_crc, "after_state_stop": after_stop,
                "forward_m": track, "track_dt": TRACK_EVERY * self.control_dt, "scenario": asdict(s)}

    def listen(self) -> list:
        """The commands that arrive within listen_s of the last state: host seconds since it, and kind."""
        arrivals = []
        while (left := self.last_state_wall + self.scenario.listen_s - time.monotonic()) > 0:
            if self.commands.wait(left):
                for command in self.commands.take():
                    motors = command.motor_cmd[: len(self.actuator)]
                    arrivals.append({"after_s": round(time.monotonic() - self.last_state_wall, 4),
                                     "crc_ok": crc_ok(command),
                                     "damping": all(c.kp == 0.0 and c.kd > 0.0 for c in motors)})
        return arrivals
