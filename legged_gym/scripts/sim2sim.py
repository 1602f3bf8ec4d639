"""Sim-to-sim: an exported policy walks in plain MuJoCo (the C engine, on the CPU), run by the deploy
runtime (legged_gym/deploy/) the way a robot would run it.

    python legged_gym/scripts/sim2sim.py --policy pretrained/go2_parkour_teacher \
        --terrain gap --difficulty 0.5 --episodes 4 --video gap_sim2sim.mp4

The policy is its export (`<run>/exported/<name>.json` beside `<name>.onnx`, as play.py writes it; given
a run folder or model_N.pt, sim2sim exports it there first), checked as the deploy runtime loads it
(legged_gym/deploy/export.py) and fed by onnxruntime. The world is go2.xml on one tile of the policy's
own terrain preset (read from the run's config.json; `--course eval`: tile k of the 5 × 5 evaluation
set, as play.py's env k), built from terrain/'s boxes; PD at the physics rate from the metadata's gains,
control at its control_dt. Per control step the runtime gets what a robot measures (IMU, joint encoders,
foot contact forces over 2 N), the commanded speed and, for the teacher, the heading errors to its next
waypoints and the terrain heights under its scandots (the height grid of the same boxes). A student gets
no heading: its two depth cameras are rendered by mujoco.Renderer (OpenGL depth) and driven by the
training's own vision pipeline (legged_gym/sensors/: frames every 5 control steps, 20 ms latency, the
drone's pose law with the run's R_s, remote dropout); the runtime processes each image as the sensor
does and runs the encoder on each new frame, the actor every step (legged_gym/deploy/student.py). An
episode ends at a fall, at the last waypoint or at --seconds; each prints its waypoints, outcome and
time.
"""

import os

if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen video; read when mujoco is first imported

import argparse
import json
import sys
import time
from dataclasses import asdict

import mujoco

import legged_gym.envs  # noqa: F401  (registers the tasks)
import terrain as terrain_pkg
from legged_gym.deploy import ActionMapper, Export, ExportError, Observer, load_export
from legged_gym.eval import playback
from legged_gym.eval.metrics import waypoints
from legged_gym.eval.sim2sim_world import (Course, Frames, Probe, StudentController, TeacherController, VisionProbe,
                                           complete, control_decimation, run_episode, tile_set)
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.sim.scene import JOINTS
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.outputs import check_file, check_folder
from legged_gym.utils.renamed_flags import add_renamed
from legged_gym.utils.video import Mp4Writer, strip_indices, strip_path, video_path, write_strip
from rsl_rl_ext.modules.student import CAMERAS


# The smallest --timestep: 2,000 physics steps per 20 ms control step (training's is 5 ms); a smaller one
# passes the divides-the-control-step check and makes an episode's physics steps unbounded in practice.
MIN_TIMESTEP = 1e-5


def _timestep(text: str) -> float:
    """--timestep: a finite number of seconds ≥ MIN_TIMESTEP (whether it divides the export's control step
    is checked once the export is read: control_decimation)."""
    value = cli._positive(text)
    if value < MIN_TIMESTEP:
        raise argparse.ArgumentTypeError(f"a physics step is at least {MIN_TIMESTEP:g} s (2,000 per 20 ms control "
                                         f"step), got {text}")
    return value


def sim2sim_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    p.add_argument("--policy", required=True,
                   help="an export's metadata, <run>/exported/<name>.json, or a run folder or model_N.pt "
                        "(exported to <run>/exported/ first if it has no export of that checkpoint)")
    p.add_argument("--terrain", default="gap", choices=[t.name.lower() for t in terrain_pkg.TerrainType])
    p.add_argument("--difficulty", type=cli._unit_interval, default=0.5)
    p.add_argument("--episodes", type=cli._positive_int, default=1)
    p.add_argument("--course", choices=("tile", "eval"), default="tile",
                   help="tile: episode k on a tile of the run's terrain preset drawn with seed + k; eval: "
                        "episode k on tile k of the 5 × 5 evaluation set of --seed, as play.py's env k")
    p.add_argument("--seconds", type=cli._positive, default=20.0, help="episode length (training's: 20 s)")
    p.add_argument("--speed", type=cli._positive, help="commanded speed, m/s (default: the middle of training's range)")
    p.add_argument("--seed", type=cli._seed, default=1, help="the first episode's tile and reset noise")
    p.add_argument("--video", type=video_path, help="MP4 of every episode, the camera following the base")
    probe = p.add_argument_group("robustness probes (training: elliptic cone, 4 iterations, 5 ms, no noise)")
    probe.add_argument("--cone", choices=("pyramidal", "elliptic"))
    probe.add_argument("--solver_iterations", type=cli._positive_int)
    probe.add_argument("--timestep", type=_timestep,
                       help=f"physics step, s; must divide the control step (≥ {MIN_TIMESTEP:g} s)")
    probe.add_argument("--obs_noise", type=cli._non_negative, default=0.0,
                       help="sensor noise level (1: legged_gym's noise scales on gyro, tilt, joints)")
    probe.add_argument("--action_latency", type=int, choices=(0, 1, 2), default=0,
                       help="control steps between the joint targets and the motors, beyond the export's own delay")
    vision = p.add_argument_group("student exports: the remote camera (training: the run's dropout mode, R_s and pose)")
    vision.add_argument("--rd", choices=[m.value for m in DropoutMode],
                        help="remote dropout: random (the dropout law), full (never connected) or off")
    cli.sphere_radius_flag(vision, "R_s (m), the radius of the drone's position sphere (default: the run's)")
    add_renamed(vision, "--exo_radius", "--sphere_radius")
    vision.add_argument("--exo_shift", type=cli._finite, nargs=3, metavar=("DX", "DY", "DZ"),
                        help="move the drone's nominal pose by this much (m, world frame)")
    p.add_argument("--strip", type=strip_path,
                   help="the first episode as --strip_frames frames side by side (.png or .jpg)")
    p.add_argument("--strip_frames", type=cli._positive_int, default=6)
    p.add_argument("--out", help="JSON of the settings and every episode's result")
    return p


def load(path: str) -> tuple[Export, dict]:
    """(the checked export, the run's completed config.json): the export sits in <run>/exported/, and
    its task must be the run's, with that task's kind of policy and cameras."""
    export = load_export(path, joint_names=JOINTS)
    run_dir = os.path.dirname(os.path.dirname(os.path.abspath(path)))
    run = complete(run_dir)
    task = export.metadata["task"]
    if task != run["task"]:
        raise ExportError(f"{path}: task is '{task}', but its run ({os.path.join(run_dir, 'config.json')}) "
                          f"trained '{run['task']}'")
    student = run["train_cfg"].get("student")
    if (student is None) != (export.kind == "teacher"):
        raise ExportError(f"{path}: a {export.kind} export, but task '{task}' trains a "
                          f"{'teacher' if student is None else 'student'}")
    if student is not None and list(CAMERAS[student["cameras"]]) != export.metadata["depth"]["cameras"]:
        raise ExportError(f"{path}: depth.cameras is {export.metadata['depth']['cameras']}, but task '{task}' "
                          f"reads {list(CAMERAS[student['cameras']])}")
    return export, run


def make_controller(args, export: Export, run: dict, observer: Observer):
    """The teacher's or the student's controller for an export (the student with the vision probe)."""
    if export.kind == "teacher":
        if args.rd is not None or args.sphere_radius is not None or args.exo_shift is not None:
            raise ValueError("--rd, --sphere_radius and --exo_shift are for student exports; this is a teacher's")
        return TeacherController(export, observer)
    if "exo" not in export.metadata["depth"]["cameras"] and (args.rd or args.sphere_radius is not None
                                                             or args.exo_shift):
        raise ValueError("--rd, --sphere_radius and --exo_shift act on the remote camera; this student reads none")
    vision = VisionProbe(args.rd, args.sphere_radius, tuple(args.exo_shift or (0.0, 0.0, 0.0)))
    return StudentController(export, run, vision)


def export_of(spec: str) -> str:
    """The export's metadata for --policy: itself (a .json), or a run folder's or model_N.pt's export,
    made now (playback.export_checkpoint) unless <run>/exported/ holds one of that checkpoint."""
    if spec.endswith(".json"):
        return spec
    _refuse_an_export_file(spec)
    checkpoint = checkpoints.resolve_model(spec)
    made = playback.export_made_from(checkpoint)
    if made is not None:
        return made
    check_folder(os.path.join(os.path.dirname(checkpoint), "exported"), "the export folder")
    print(f"[sim2sim] {checkpoint} has no export yet: exporting it to {os.path.dirname(checkpoint)}/exported/")
    return playback.export_checkpoint(checkpoint)


def _refuse_an_export_file(spec: str):
    """ValueError for --policy naming one of an export's model files (<run>/exported/<name>.onnx or its
    TorchScript .pt): it is no checkpoint to export, and exporting it fails on the missing config.json."""
    folder = os.path.dirname(os.path.abspath(spec))
    exported = os.path.basename(folder) == "exported"
    if not (os.path.isfile(spec) and (exported or spec.endswith(".onnx"))):
        return
    shown, name = os.path.dirname(spec) or os.curdir, os.path.basename(spec)  # student_actor.onnx: student.json
    metadata = sorted(f for f in os.listdir(folder) if f.endswith(".json") and name.startswith(f[:-len(".json")]))
    json_path = os.path.join(shown, metadata[0]) if metadata else "its <name>.json"
    run = f" or the run folder ({os.path.normpath(os.path.join(shown, os.pardir))})" if exported else ""
    raise ValueError(f"--policy {spec} is a model file of an export, not a checkpoint: pass the export's metadata "
                     f"({json_path}){run}")


def courses(args, run: dict, metadata: dict, probe: Probe):
    """Episode k's course: a tile of the run's terrain preset drawn with --seed + k, or tile k of the
    evaluation set (--course eval)."""
    t = run["env_cfg"]["terrain"]
    if args.course == "tile":
        return lambda k: Course(tile_set(t, t["preset"], args.terrain, args.difficulty, args.seed + k), metadata,
                                probe=probe)
    evaluation = tile_set(t, "eval", args.terrain, args.difficulty, args.seed, 5, 5)
    return lambda k: Course(evaluation, metadata, (k // 5) % 5, k % 5, probe=probe)


def main(argv=None) -> list:
    args = sim2sim_parser().parse_args(argv)
    try:
        for flag in ("video", "strip", "out"):
            if getattr(args, flag):
                check_file(getattr(args, flag), f"--{flag}")
        args.policy = export_of(args.policy)
        export, run = load(args.policy)
        metadata = export.metadata
        observer, mapper = Observer(metadata), ActionMapper(metadata)
        controller = make_controller(args, export, run, observer)
        probe = Probe(args.cone, args.solver_iterations, args.timestep, args.obs_noise, args.action_latency)
        course_of = courses(args, run, metadata, probe)
        first = course_of(0)
        control_dt = float(metadata["control_dt"])
        try:
            control_decimation(control_dt, first.model.opt.timestep)
        except ValueError as err:
            raise ExportError(f"{args.policy}: {err}{' (--timestep)' if args.timestep is not None else ''}") from None
    except (ValueError, KeyError, checkpoints.CheckpointError) as err:
        sys.exit(f"error: {cli.error_line(err)}")
    lo, hi = run["env_cfg"]["commands"]["lin_vel_x"]
    speed = 0.5 * (lo + hi) if args.speed is None else args.speed
    writer = None
    if args.video:
        writer = Mp4Writer(args.video, fps=0.5 / control_dt)
    print(f"[sim2sim] {metadata['task']} {metadata['checkpoint']} on {args.terrain} {args.difficulty:g}, "
          f"{speed:g} m/s, MuJoCo {mujoco.__version__} on the CPU")
    results, start = [], time.perf_counter()
    try:
        for k in range(args.episodes):
            course = first if k == 0 else course_of(k)
            strip = [] if args.strip and k == 0 else None
            frames = None if writer is None and strip is None else Frames(course, writer, strip, controller.panels)
            try:
                r = run_episode(course, controller, observer, mapper, metadata, run, speed, args.seconds,
                                args.seed + k, None if frames is None else frames.step, probe)
            finally:
                if frames is not None:
                    frames.close()
            results.append(r)
            if strip:
                write_strip([strip[i] for i in strip_indices(len(strip), args.strip_frames)], args.strip)
                print(f"[sim2sim] strip: {args.strip}")
            where = f"seed {args.seed + k}" if args.course == "tile" else f"tile {k % 25}"
            print(f"  episode {k} ({where}): {r.outcome}, {waypoints(r.goals, run['env_cfg']['env']['num_goals'])}, "
                  f"{r.seconds:.1f} s")
    finally:
        controller.close()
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
                       "vision": asdict(controller.vision) if hasattr(controller, "vision") else None,
                       "difficulty": args.difficulty, "speed": speed, "mujoco": mujoco.__version__,
                       "wall_s": round(time.perf_counter() - start, 1),
                       "episodes": [asdict(r) for r in results]}, f, indent=1)
        print(f"[sim2sim] results: {args.out}")
    return results


if __name__ == "__main__":
    main()
