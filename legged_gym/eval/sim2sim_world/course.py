"""The sim-to-sim world: a policy's course in plain MuJoCo (the C engine), what a robot would measure on
it, the controllers that run an export there through the deploy runtime, and one episode.

`Course`: one tile of terrain/'s boxes with the Go2, the export's joint order and PD gains, the
physics options a `Probe` changes. `TeacherController` feeds the scandot teacher's ONNX network;
`StudentController` renders the student's two cameras (`CameraRig`: mujoco.Renderer's OpenGL depth,
driven by the training's own vision pipeline of legged_gym/sensors/) and runs its encoder and actor
in `StudentRuntime`. `run_episode` steps one episode as training does (decimation, waypoints, falls).
Used by legged_gym/scripts/sim2sim.py and benchmarks/sim2sim_compare.py.
"""

import copy
from dataclasses import dataclass
from types import SimpleNamespace

import mujoco
import numpy as np
import torch

import terrain as terrain_pkg
from legged_gym.deploy import (ActionMapper, Command, DepthProcessor, Export, Observer, RobotState, StudentRuntime,
                               euler_xyz, heading_error)
from legged_gym.envs.base.legged_robot import CONTACT_FORCE_N, FALL_ANGLE, FALL_HEIGHT
from legged_gym.eval.runner import take_run_configs
from legged_gym.sensors.depth import DepthPipeline
from legged_gym.sensors.dropout import RemoteDropout, RemoteDropoutCfg
from legged_gym.sensors.remote_camera import EgoCameraCfg, EgoCameraPitch, ExoCameraCfg, ExoCameraPose
from legged_gym.sim.model_builder import build_spec
from legged_gym.utils.config import class_to_dict
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.video import Renderer, compose, image_slots, light, panel_column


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
class EpisodeResult:
    steps: int
    goals: int
    seconds: float
    outcome: str  # fell | all goals | time-out


def tile_set(run_terrain: dict, preset: str, terrain: str, difficulty: float, seed: int, rows: int = 1, cols: int = 1):
    """The tiles the training env would build from the run's terrain section under `preset`, rows × cols,
    every one of `terrain` at `difficulty` (terrain.task_terrain_cfg, as the env builds it)."""
    section = SimpleNamespace(**{**run_terrain, "preset": preset, "num_rows": rows, "num_cols": cols,
                                 "only_type": terrain, "difficulty": difficulty})
    return terrain_pkg.build_terrain(terrain_pkg.task_terrain_cfg(section, seed))


class Course:
    """Tile (row, col) of a tile set in C MuJoCo: the Go2 and the tile's and border's boxes, its joints
    read in the export's joint order and its position actuators set to the export's PD gains."""

    def __init__(self, tiles, metadata: dict, row: int = 0, col: int = 0, probe: Probe | None = None):
        boxes = np.concatenate([tiles.boxes[row, col, : tiles.num_boxes[row, col]], tiles.static_boxes])
        self.model = build_spec(0, boxes).compile()
        probe = probe or Probe()
        opt = self.model.opt
        if probe.cone is not None:
            opt.cone = getattr(mujoco.mjtCone, f"mjCONE_{probe.cone.upper()}")
        if probe.solver_iterations is not None:
            opt.iterations = probe.solver_iterations
        if probe.timestep is not None:
            opt.timestep = probe.timestep
        self.data = mujoco.MjData(self.model)
        self.goals, self.spawn, self.heights = tiles.goals[row, col], tiles.spawn[row, col], tiles.heights[row, col]
        self.grid = tiles.grid
        body = lambda name: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
        self.base_body = body("base")
        self.foot_bodies = [body(f"{leg}_foot") for leg in ("FL", "FR", "RL", "RR")]
        m = self.model
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in metadata["joint_order"]]
        unknown = [n for n, j in zip(metadata["joint_order"], joints) if j < 0]
        if unknown:  # mj_name2id's -1 would index the last joint
            raise ValueError(f"the export's joint_order names {', '.join(unknown)}, which the robot model has no "
                             "joint of")
        self.joint_qpos = np.array([m.jnt_qposadr[j] for j in joints])
        self.joint_dof = np.array([m.jnt_dofadr[j] for j in joints])
        kp, kd = float(metadata["kp"]), float(metadata["kd"])  # PD: force = kp (target − q) − kd q̇
        m.actuator_gainprm[:, 0] = kp
        m.actuator_biasprm[:, 1] = -kp
        m.actuator_biasprm[:, 2] = -kd

    def reset(self, joint_pos: np.ndarray, base_height: float):
        """The base `base_height` above the spawn point, level, facing +x; the joints at `joint_pos`
        (clipped to their ranges) and their targets there."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        joints = m.dof_jntid[self.joint_dof]
        joint_pos = np.clip(joint_pos, m.jnt_range[joints, 0], m.jnt_range[joints, 1])
        d.qpos[0:3] = self.spawn + np.array([0.0, 0.0, base_height])
        d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        d.qpos[self.joint_qpos] = joint_pos
        d.ctrl[:] = joint_pos
        mujoco.mj_forward(self.model, d)

    def foot_forces(self) -> np.ndarray:
        """(4,) N: the norm of each foot's summed contact force."""
        m, d = self.model, self.data
        force = np.zeros((4, 3))
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            bodies = (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2])
            for k, foot in enumerate(self.foot_bodies):
                if foot in bodies:
                    mujoco.mj_contactForce(m, d, i, f6)
                    force[k] += c.frame.reshape(3, 3).T @ f6[:3]
        return np.linalg.norm(force, axis=1)

    def foot_contacts(self) -> np.ndarray:
        """(4,) bool: each foot's summed contact force above CONTACT_FORCE_N."""
        return self.foot_forces() > CONTACT_FORCE_N

    def robot_state(self) -> RobotState:
        d = self.data
        return RobotState(base_quat_wxyz=d.qpos[3:7].copy(), base_ang_vel=d.qvel[3:6].copy(),
                          joint_pos=d.qpos[self.joint_qpos].copy(), joint_vel=d.qvel[self.joint_dof].copy(),
                          foot_contact=self.foot_contacts())

    def heights_at(self, xy: np.ndarray) -> np.ndarray:
        """Terrain height under tile points xy (P, 2): the minimum over the cell and its +x, +y neighbours."""
        g, h = self.grid, self.heights
        ix = np.clip(np.floor((xy[:, 0] - g.x0) / g.hs).astype(int), 0, h.shape[0] - 2)
        iy = np.clip(np.floor((xy[:, 1] - g.y0) / g.hs).astype(int), 0, h.shape[1] - 2)
        return np.minimum(np.minimum(h[ix, iy], h[ix + 1, iy]), h[ix, iy + 1])


class TeacherController:
    """The scandot teacher: its heading errors and the terrain heights under its scan points as inputs."""

    heading = True  # the command carries the heading errors to the waypoints

    def __init__(self, export: Export, observer: Observer):
        self.policy, self.observer = export.networks["policy"], observer

    def reset(self, course: "Course", seed: int):
        pass

    def act(self, course: "Course", obs: dict, step: int) -> np.ndarray:
        base = course.data.qpos[0:3]
        _, _, yaw = euler_xyz(course.data.qpos[3:7])
        scan = self.observer.scandots(base, course.heights_at(self.observer.scan_world_xy(base[:2], yaw)))
        return self.policy(proprio=obs["proprio"][None], history=obs["history"][None], scandots=scan[None])[0][0]

    def panels(self, height: int) -> list:
        return []

    def close(self):
        pass


class StudentController:
    """The depth student: its two cameras rendered on the course (CameraRig) through the training's
    vision pipeline (10 Hz, latency, drone pose law, remote dropout), its networks in StudentRuntime."""

    heading = False  # the student predicts the heading from depth: its command has none

    def __init__(self, export: Export, run: dict, vision: "VisionProbe"):
        metadata = export.metadata
        self.runtime = StudentRuntime(metadata, export.networks["encoder"], export.networks["actor"])
        self.metadata, self.run, self.vision = metadata, run, vision
        self.cameras = metadata["depth"]["cameras"]
        self.rig = self.pipeline = None

    def reset(self, course: "Course", seed: int):
        if self.rig is not None:
            self.rig.close()
        self.rig = CameraRig(course, self.metadata, self.run)
        self.pipeline = self.rig.pipeline(self.vision, torch.Generator().manual_seed(seed))
        self.runtime.reset()

    def act(self, course: "Course", obs: dict, step: int) -> np.ndarray:
        images, flags = self.pipeline.step(step)
        self.images, self.connected = images[0].numpy(), bool(flags[0, 0] > 0)
        fresh = bool(self.pipeline.images.fresh[0])
        return self.runtime.act(obs, self.images[0], self.images[1], float(flags[0, 0]), fresh)

    def panels(self, height: int) -> list:
        return [panel_column(image_slots(self.images, self.connected, self.cameras), height)]

    def close(self):
        if self.rig is not None:
            self.rig.close()


@dataclass
class VisionProbe:
    """The remote camera against training: its dropout mode, R_s, and a shift of its nominal pose."""

    rd: str | None = None  # random | off | full (default: the run's training mode)
    exo_radius: float | None = None  # R_s, m (default: the run's R_s^t)
    exo_shift: tuple = (0.0, 0.0, 0.0)  # m, added to the nominal world-frame offset from the base


class CameraRig:
    """The student's two cameras on a course in C MuJoCo, shaped as the training sensor (DepthSensor)
    so that the training's own DepthPipeline, ExoCameraPose, EgoCameraPitch and RemoteDropout drive
    them: the per-world camera fields as torch tensors of one world, written into its copy of the
    course's model before each render (the copy also holds the depth clip planes, so the course's own
    model, which a video renders, keeps its own); depth from mujoco.Renderer, processed by the runtime's
    DepthProcessor."""

    def __init__(self, course: "Course", metadata: dict, run: dict):
        self.course, self.mjm = course, copy.deepcopy(course.model)
        self.num_worlds, self.device, self.sim = 1, torch.device("cpu"), self
        m = self.mjm
        self.camera_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, n) for n in ("ego_camera", "exo_camera")]
        self.cam_pos0 = torch.tensor(m.cam_pos0, dtype=torch.float32)[None]
        self.cam_mat0 = torch.tensor(m.cam_mat0, dtype=torch.float32).view(1, -1, 3, 3)
        self.cam_quat = torch.tensor(m.cam_quat, dtype=torch.float32)[None]
        depth = metadata["depth"]
        self.processor = DepthProcessor(depth)
        self.cfg = SimpleNamespace(resize=tuple(depth["resize"]))
        self.env_cfg, self.depth = run["env_cfg"], depth
        m.vis.map.znear, m.vis.map.zfar = 0.01 / m.stat.extent, 2 * self.processor.d_max / m.stat.extent  # 1 cm, 6 m
        self.renderer = Renderer(m, self.processor.height, self.processor.width)
        self.renderer.enable_depth_rendering()
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 0
        for group in self.env_cfg["depth_camera"]["enabled_geom_groups"]:
            self.option.geomgroup[group] = 1

    def pipeline(self, probe: VisionProbe, generator: torch.Generator) -> DepthPipeline:
        """The training's vision pipeline on this rig, with the run's camera laws under `probe`."""
        c, ego_id, exo_id = self.env_cfg, *self.camera_ids
        exo = ExoCameraCfg(**c["exo_camera"])
        exo.offset = tuple(np.add(exo.offset, probe.exo_shift))
        if probe.exo_radius is not None:
            exo.sphere_radius = probe.exo_radius
        dropout = RemoteDropoutCfg(**c["remote_dropout"])
        if probe.rd is not None:
            dropout.mode = probe.rd
        return DepthPipeline(self, int(self.depth["update_interval_steps"]), int(self.depth["latency_steps"]),
                             exo_pose=ExoCameraPose(self, exo_id, exo, generator),
                             ego_pitch=EgoCameraPitch(self, ego_id, EgoCameraCfg(**c["ego_camera"]), generator),
                             dropout=RemoteDropout(1, dropout, generator))

    def render_raw(self) -> torch.Tensor:
        """Both cameras at the current state: (1, 2, H, W) planar metres, as mujoco.Renderer gives them."""
        m, d = self.mjm, self.course.data
        m.cam_pos0[:] = self.cam_pos0[0].numpy()
        m.cam_mat0[:] = self.cam_mat0[0].reshape(-1, 9).numpy()
        m.cam_quat[:] = self.cam_quat[0].numpy()
        mujoco.mj_kinematics(m, d)  # the poses of the current qpos (mj_step leaves those of its start)
        mujoco.mj_camlight(m, d)
        images = []
        for camera in self.camera_ids:
            self.renderer.update_scene(d, camera=camera, scene_option=self.option)
            images.append(self.renderer.render())
        return torch.from_numpy(np.stack(images))[None]

    def render(self) -> torch.Tensor:
        """Both cameras at the current state: (1, 2, h, w), normalised as the policy takes them."""
        return torch.from_numpy(np.stack([self.processor.process(raw) for raw in self.render_raw()[0].numpy()]))[None]

    def close(self):
        self.renderer.close()


def control_decimation(control_dt: float, timestep: float) -> int:
    """Physics steps per control step; ValueError unless control_dt is a whole number (≥ 1) of them."""
    if not timestep > 0:
        raise ValueError(f"the physics step must be > 0 s, got {timestep:g}")
    steps = round(control_dt / timestep)
    if steps < 1 or abs(steps * timestep - control_dt) > 1e-9:
        raise ValueError(f"control_dt {control_dt:g} s is not a whole number of {timestep:g} s physics steps")
    return steps


class Progress:
    """Waypoints and falls, as training counts them: a waypoint is reached once the base has stayed
    within next_goal_threshold of it for more than reach_goal_delay; a fall is a roll or pitch past
    FALL_ANGLE or the base below FALL_HEIGHT."""

    def __init__(self, course: Course, run: dict, control_dt: float):
        env = run["env_cfg"]["env"]
        self.course, self.num_goals, self.threshold = course, int(env["num_goals"]), float(env["next_goal_threshold"])
        self.delay_steps = int(round(float(env["reach_goal_delay"]) / control_dt))
        self.goal, self.timer = 0, 0

    def command(self, speed: float, heading: bool) -> Command:
        """The command of this step: the speed, and with `heading` the errors to the next two waypoints."""
        if not heading:
            return Command(speed)  # the student predicts the heading from depth
        d, last = self.course.data, self.num_goals - 1
        base, (_, _, yaw) = d.qpos[0:2], euler_xyz(d.qpos[3:7])
        cur, nxt = self.course.goals[min(self.goal, last)], self.course.goals[min(self.goal + 1, last)]
        return Command(speed=speed, delta_yaw=heading_error(cur[:2], base, yaw),
                       delta_next_yaw=heading_error(nxt[:2], base, yaw))

    def update(self) -> str | None:
        """After a control step: "fell", "all goals" or None (the episode goes on)."""
        d, goal = self.course.data, self.course.goals[min(self.goal, self.num_goals - 1)]
        inside = np.linalg.norm(goal[:2] - d.qpos[0:2]) < self.threshold
        self.timer = self.timer + 1 if inside and self.goal < self.num_goals else 0
        if self.timer > self.delay_steps:
            self.goal, self.timer = self.goal + 1, 0
        roll, pitch, _ = euler_xyz(d.qpos[3:7])
        if abs(roll) > FALL_ANGLE or abs(pitch) > FALL_ANGLE or d.qpos[2] < FALL_HEIGHT:
            return "fell"
        return "all goals" if self.goal >= self.num_goals else None


def reset_course(course: Course, metadata: dict, run: dict, rng: np.random.Generator):
    """The episode's start: training's joint noise, U(−n, n) rad about the default pose, at its base height."""
    init = run["env_cfg"]["init_state"]
    noise = float(init["joint_noise"])
    course.reset(np.asarray(metadata["default_joint_angles"]) + rng.uniform(-noise, noise, 12),
                 float(init["base_height"]))


def run_episode(course: Course, controller, observer: Observer, mapper: ActionMapper, metadata: dict,
                run: dict, speed: float, seconds: float, seed: int, on_step=None,
                probe: Probe | None = None) -> EpisodeResult:
    """One episode from reset_course; `controller` (TeacherController or StudentController) turns each
    observation into an action. `seed` draws the reset noise and sensor noise (NumPy) and the cameras'
    perturbations and dropout (torch)."""
    rng = np.random.default_rng(seed)
    probe = probe or Probe()
    control_dt = float(metadata["control_dt"])
    decimation = control_decimation(control_dt, course.model.opt.timestep)
    reset_course(course, metadata, run, rng)
    observer.reset(), mapper.reset()
    controller.reset(course, seed)
    progress, d = Progress(course, run, control_dt), course.data
    pending = [d.ctrl.copy() for _ in range(probe.action_latency)]  # targets on their way to the motors
    max_steps = int(round(seconds / control_dt))
    for step in range(max_steps):
        command = progress.command(speed, controller.heading)
        obs = observer.observe(noisy(course.robot_state(), probe.obs_noise, rng), command)
        action = controller.act(course, obs, step)
        pending.append(mapper.targets(action))
        d.ctrl[:] = pending.pop(0)
        observer.record_action(mapper.clipped(action))
        for _ in range(decimation):
            mujoco.mj_step(course.model, d)
        if on_step is not None:
            on_step(step)
        outcome = progress.update()
        if outcome is not None:
            return EpisodeResult(step + 1, progress.goal, (step + 1) * control_dt, outcome)
    return EpisodeResult(max_steps, progress.goal, max_steps * control_dt, "time-out")


def complete(run: dict) -> dict:
    """The run's config with every section: the task's registered configs under the run's saved values
    (a run saved before a section existed gets its defaults), as the training env would build it."""
    env_cfg, train_cfg = task_registry.get_cfgs(run["task"])
    take_run_configs(env_cfg, train_cfg, run)
    return {**run, "env_cfg": class_to_dict(env_cfg), "train_cfg": class_to_dict(train_cfg)}


class Frames:
    """Every other control step of a course, the camera tracking the base, into `writer` (or None), and
    one frame a second into the list `strip` (or None); `panels(height)` (the student's depth images)
    beside each frame."""

    def __init__(self, course: Course, writer, strip=None, panels=lambda height: [], width: int = 480,
                 height: int = 320):
        self.course, self.writer, self.strip, self.panels, self.height = course, writer, strip, panels, height
        self.renderer = Renderer(light(course.model), height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.type, self.camera.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, course.base_body
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 2.5, -20.0, 120.0

    def step(self, step: int):
        to_video, to_strip = self.writer is not None and step % 2 == 0, self.strip is not None and step % 50 == 0
        if to_video or to_strip:
            self.renderer.update_scene(self.course.data, self.camera)
            rgb = compose(self.renderer.render(), self.panels(self.height))
            if to_video:
                self.writer.write(rgb)
            if to_strip:
                self.strip.append(rgb.copy())

    def close(self):
        self.renderer.close()
