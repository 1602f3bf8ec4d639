"""Sim-to-sim: an exported policy walks in plain MuJoCo (the C engine, on the CPU), run by the deploy
runtime (legged_gym/deploy/) the way a robot would run it.

    python legged_gym/scripts/sim2sim.py --policy pretrained/go2_parkour_teacher/exported/teacher.json \
        --terrain gap --difficulty 0.5 --episodes 4 --video gap_sim2sim.mp4

The policy is its export (play.py writes `<run>/exported/<name>.json` beside `<name>.onnx`), fed by
onnxruntime. The world is go2.xml on one tile of the policy's own terrain preset (read from the run's
config.json; `--course eval`: tile k of the 5 × 5 evaluation set, as play.py's env k), built from
terrain/'s boxes; PD at the physics rate from the metadata's gains, control at
its control_dt. Per control step the runtime gets what a robot measures (IMU, joint encoders, foot
contact forces over 2 N), the commanded speed and, for the teacher, the heading errors to its next
waypoints and the terrain heights under its scandots (the height grid of the same boxes). An episode
ends at a fall, at the last waypoint or at --seconds; each prints its waypoints, outcome and time.
Teacher exports only, for now: a student's depth rendering is not built yet.
"""

import os

if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen video; read when mujoco is first imported

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from types import SimpleNamespace

import mujoco
import numpy as np

import terrain as terrain_pkg
from legged_gym.deploy import ActionMapper, Command, Observer, RobotState, euler_xyz, heading_error
from legged_gym.sim.model_builder import build_spec
from legged_gym.utils import cli
from legged_gym.utils.video import Mp4Writer, light, strip_indices, write_strip

CONTACT_FORCE_N = 2.0  # a foot is in contact above this force (the training env's filter)
FALL_ANGLE = 1.5  # rad of roll or pitch: a fall, as in training
FALL_HEIGHT = -0.25  # m: a base below this has fallen into a gap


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

    def foot_contacts(self) -> np.ndarray:
        """(4,) bool: each foot's summed contact force above CONTACT_FORCE_N."""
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
        return np.linalg.norm(force, axis=1) > CONTACT_FORCE_N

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


class OnnxPolicy:
    def __init__(self, metadata_path: str):
        import onnxruntime as ort

        onnx = os.path.splitext(metadata_path)[0] + ".onnx"
        if not os.path.isfile(onnx):
            raise ValueError(f"{onnx} not found beside {metadata_path} (play.py exports both)")
        self.session = ort.InferenceSession(onnx, providers=["CPUExecutionProvider"])
        self.inputs = [i.name for i in self.session.get_inputs()]

    def __call__(self, **inputs) -> np.ndarray:
        feed = {name: np.asarray(inputs[name], dtype=np.float32)[None] for name in self.inputs}
        return self.session.run(None, feed)[0][0]


def run_episode(course: Course, policy: OnnxPolicy, observer: Observer, mapper: ActionMapper, metadata: dict,
                run: dict, speed: float, seconds: float, rng: np.random.Generator, on_step=None,
                probe: Probe | None = None) -> EpisodeResult:
    """One episode from a reset with training's joint noise, U(−n, n) rad about the default pose."""
    probe = probe or Probe()
    env, init = run["env_cfg"]["env"], run["env_cfg"]["init_state"]
    control_dt = float(metadata["control_dt"])
    decimation = int(round(control_dt / course.model.opt.timestep))
    num_goals, threshold = int(env["num_goals"]), float(env["next_goal_threshold"])
    delay_steps = int(round(float(env["reach_goal_delay"]) / control_dt))
    noise = float(init["joint_noise"])
    course.reset(np.asarray(metadata["default_joint_angles"]) + rng.uniform(-noise, noise, 12),
                 float(init["base_height"]))
    observer.reset(), mapper.reset()
    goal, timer, d = 0, 0, course.data
    pending = [d.ctrl.copy() for _ in range(probe.action_latency)]  # targets on their way to the motors
    max_steps = int(round(seconds / control_dt))
    for step in range(max_steps):
        base = d.qpos[0:3].copy()
        _, _, yaw = euler_xyz(d.qpos[3:7])
        cur, nxt = course.goals[min(goal, num_goals - 1)], course.goals[min(goal + 1, num_goals - 1)]
        command = Command(speed=speed, delta_yaw=heading_error(cur[:2], base[:2], yaw),
                          delta_next_yaw=heading_error(nxt[:2], base[:2], yaw))
        obs = observer.observe(noisy(course.robot_state(), probe.obs_noise, rng), command)
        scan = observer.scandots(base, course.heights_at(observer.scan_world_xy(base[:2], yaw)))
        action = policy(proprio=obs["proprio"], history=obs["history"], scandots=scan)
        pending.append(mapper.targets(action))
        d.ctrl[:] = pending.pop(0)
        observer.record_action(mapper.clipped(action))
        for _ in range(decimation):
            mujoco.mj_step(course.model, d)
        if on_step is not None:
            on_step(step)
        # waypoints, as in training: within the threshold for more than the delay
        inside = np.linalg.norm(course.goals[min(goal, num_goals - 1), :2] - d.qpos[0:2]) < threshold
        timer = timer + 1 if inside and goal < num_goals else 0
        if timer > delay_steps:
            goal, timer = goal + 1, 0
        roll, pitch, _ = euler_xyz(d.qpos[3:7])
        if abs(roll) > FALL_ANGLE or abs(pitch) > FALL_ANGLE or d.qpos[2] < FALL_HEIGHT:
            return EpisodeResult(step + 1, goal, (step + 1) * control_dt, "fell")
        if goal >= num_goals:
            return EpisodeResult(step + 1, goal, (step + 1) * control_dt, "all goals")
    return EpisodeResult(max_steps, goal, max_steps * control_dt, "time-out")


def sim2sim_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", required=True, help="an export's metadata, <run>/exported/<name>.json")
    p.add_argument("--terrain", default="gap", choices=[t.name.lower() for t in terrain_pkg.TerrainType])
    p.add_argument("--difficulty", type=cli._unit_interval, default=0.5)
    p.add_argument("--episodes", type=cli._positive_int, default=1)
    p.add_argument("--course", choices=("tile", "eval"), default="tile",
                   help="tile: episode k on a tile of the run's terrain preset drawn with seed + k; eval: "
                        "episode k on tile k of the 5 × 5 evaluation set of --seed, as play.py's env k")
    p.add_argument("--seconds", type=float, default=20.0, help="episode length (training's: 20 s)")
    p.add_argument("--speed", type=float, help="commanded speed, m/s (default: the middle of training's range)")
    p.add_argument("--seed", type=int, default=1, help="the first episode's tile and reset noise")
    p.add_argument("--video", help="MP4 of every episode, the camera following the base")
    probe = p.add_argument_group("robustness probes (training: elliptic cone, 4 iterations, 5 ms, no noise)")
    probe.add_argument("--cone", choices=("pyramidal", "elliptic"))
    probe.add_argument("--solver_iterations", type=cli._positive_int)
    probe.add_argument("--timestep", type=float, help="physics step, s; must divide the control step")
    probe.add_argument("--obs_noise", type=cli._non_negative, default=0.0,
                       help="sensor noise level (1: legged_gym's noise scales on gyro, tilt, joints)")
    probe.add_argument("--action_latency", type=int, choices=(0, 1, 2), default=0,
                       help="control steps between the joint targets and the motors, beyond the export's own delay")
    p.add_argument("--strip", help="the first episode as --strip_frames frames side by side (.png or .jpg)")
    p.add_argument("--strip_frames", type=cli._positive_int, default=6)
    p.add_argument("--out", help="JSON of the settings and every episode's result")
    return p


def load(path: str) -> tuple[dict, dict]:
    """(the export's metadata, the run's config.json): the export sits in <run>/exported/."""
    try:
        with open(path) as f:
            metadata = json.load(f)
        with open(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(path))), "config.json")) as f:
            run = json.load(f)
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"cannot read the export {path} or its run's config.json: {err}") from err
    if "observation" not in metadata or "joint_order" not in metadata:
        raise ValueError(f"{path} is not an export's metadata (play.py writes <run>/exported/<name>.json)")
    if "depth" in metadata:
        raise ValueError(f"{path} is a student export: sim2sim runs teacher exports for now")
    if "scandots" not in metadata["observation"]:
        raise ValueError(f"{path} predates the scandot metadata: export it again with play.py")
    return metadata, run


def main(argv=None) -> list:
    args = sim2sim_parser().parse_args(argv)
    try:
        metadata, run = load(args.policy)
        policy = OnnxPolicy(args.policy)
        control_dt = float(metadata["control_dt"])
        if args.timestep is not None and not (args.timestep > 0 and abs(round(control_dt / args.timestep)
                                                                          * args.timestep - control_dt) < 1e-9):
            raise ValueError(f"--timestep {args.timestep:g} s does not divide the control step {control_dt:g} s")
    except ValueError as err:
        sys.exit(f"error: {err}")
    t = run["env_cfg"]["terrain"]
    evaluation = tile_set(t, "eval", args.terrain, args.difficulty, args.seed, 5, 5) if args.course == "eval" else None
    lo, hi = run["env_cfg"]["commands"]["lin_vel_x"]
    speed = 0.5 * (lo + hi) if args.speed is None else args.speed
    observer, mapper = Observer(metadata), ActionMapper(metadata)
    probe = Probe(args.cone, args.solver_iterations, args.timestep, args.obs_noise, args.action_latency)
    writer = None
    if args.video:
        writer = Mp4Writer(args.video, fps=0.5 / control_dt)
    print(f"[sim2sim] {metadata['task']} {metadata['checkpoint']} on {args.terrain} {args.difficulty:g}, "
          f"{speed:g} m/s, MuJoCo {mujoco.__version__} on the CPU")
    results, start = [], time.perf_counter()
    try:
        for k in range(args.episodes):
            if evaluation is None:
                course = Course(tile_set(t, t["preset"], args.terrain, args.difficulty, args.seed + k), metadata,
                                probe=probe)
            else:
                course = Course(evaluation, metadata, (k // 5) % 5, k % 5, probe=probe)
            strip = [] if args.strip and k == 0 else None
            frames = None if writer is None and strip is None else Frames(course, writer, strip)
            try:
                r = run_episode(course, policy, observer, mapper, metadata, run, speed, args.seconds,
                                np.random.default_rng(args.seed + k), None if frames is None else frames.step, probe)
            finally:
                if frames is not None:
                    frames.close()
            results.append(r)
            if strip:
                write_strip([strip[i] for i in strip_indices(len(strip), args.strip_frames)], args.strip)
                print(f"[sim2sim] strip: {args.strip}")
            where = f"seed {args.seed + k}" if evaluation is None else f"tile {k % 25}"
            print(f"  episode {k} ({where}): {r.outcome}, "
                  f"{r.goals}/{run['env_cfg']['env']['num_goals']} waypoints, {r.seconds:.1f} s")
    finally:
        if writer is not None:
            writer.close()
            print(f"[sim2sim] video: {args.video} ({writer.frames} frames)")
    print(f"[sim2sim] {sum(r.outcome != 'fell' for r in results)}/{len(results)} episodes without a fall, "
          f"{sum(r.outcome == 'all goals' for r in results)} with every waypoint")
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            command = "python legged_gym/scripts/sim2sim.py " + " ".join(sys.argv[1:] if argv is None else argv)
            json.dump({"command": command, "task": metadata["task"], "checkpoint": metadata["checkpoint"],
                       "terrain": args.terrain, "course": args.course, "seed": args.seed, "probe": asdict(probe),
                       "difficulty": args.difficulty, "speed": speed, "mujoco": mujoco.__version__,
                       "wall_s": round(time.perf_counter() - start, 1),
                       "episodes": [asdict(r) for r in results]}, f, indent=1)
        print(f"[sim2sim] results: {args.out}")
    return results


class Frames:
    """Every other control step of a course, the camera tracking the base, into `writer` (or None), and
    one frame a second into the list `strip` (or None)."""

    def __init__(self, course: Course, writer, strip=None, width: int = 480, height: int = 320):
        self.course, self.writer, self.strip = course, writer, strip
        self.renderer = mujoco.Renderer(light(course.model), height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.type, self.camera.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, course.base_body
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 2.5, -20.0, 120.0

    def step(self, step: int):
        to_video, to_strip = self.writer is not None and step % 2 == 0, self.strip is not None and step % 50 == 0
        if to_video or to_strip:
            self.renderer.update_scene(self.course.data, self.camera)
            rgb = self.renderer.render()
            if to_video:
                self.writer.write(rgb)
            if to_strip:
                self.strip.append(rgb.copy())

    def close(self):
        self.renderer.close()


if __name__ == "__main__":
    main()
