"""Play a trained policy: `python legged_gym/scripts/play.py --task go2_parkour_teacher --terrain gap --headless`.

Loads logs/<experiment>/<run>/model_N.pt (latest run and iteration unless --load_run/--checkpoint),
drives the env with the deployable policy (`policy_io.load_policy`: the teacher's `act_inference`, or the
depth student with its recurrent state; no privileged input), records world 0 to
<run>/videos/play_model_N.mp4, prints every episode's goals, distance and outcome, and exports the
deployable policy to <run>/exported/. Without --headless, MuJoCo's interactive viewer shows world 0 too.

`--viewer web [--port N]` instead serves the rollout live in the browser (legged_gym/viewer/, needs
the `web` extra) until Ctrl-C, with or without a display: the robot and terrain, the remote camera's
frustum, the goals and the depth images the policy receives; pause, step, reset, the followed world,
remote dropout and R_s. Nothing is recorded or exported then.

Student tasks (go2_multiview*) show the ego and exo depth images the policy receives beside the robot
view, labelled with the remote link's state, and take the rollout's vision settings:
    --rd random|full|off  remote dropout (RD): the dropout law (as in RD training), never connected, or off
    --drop_at S        world 0's remote camera is cut from S seconds into each of its episodes
    --sphere_radius R  exo camera position noise: uniform in a sphere of radius R_s = R m
`--strip PATH` also writes --strip_frames evenly spaced frames of the video side by side as one image
(PNG, or JPEG for a .jpg path).

`--versus TASK=RUN` makes a comparison, as the paper's qualitative figures: after the first model, the
run's model plays the same worlds with the same flags, and --video / --strip get both, first over second:
    play.py --task go2_multiview_ego --load_run A --versus go2_multiview_nord=B --terrain gap --difficulty 0.5 \
        --steps 300 --headless --video gap.mp4 --strip gap.png
"""

import os

HAS_DISPLAY = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
if not HAS_DISPLAY:  # offscreen rendering through EGL; MUJOCO_GL is read when mujoco is first imported
    os.environ.setdefault("MUJOCO_GL", "egl")  # (with a display MuJoCo's GLFW default also suits the viewer)

import argparse
import contextlib
import math
import sys
import time
from dataclasses import dataclass, field

import mujoco  # noqa: F401  (imported first here, after MUJOCO_GL is set)
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.eval.episodes import EpisodeRecorder, episode_outcomes
from legged_gym.eval.metrics import waypoints
from legged_gym.eval.playback import describe, export_policy, make_env_and_policy, play_cfgs, world_zero_step
from legged_gym.eval.policy_io import check_policy_kind
from legged_gym.eval.runner import StepProbe
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.sim.mirror import WorldMirror
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.outputs import check_file, check_folder
from legged_gym.utils.renamed_flags import add_renamed
from legged_gym.utils.training import free_memory_bytes, memory_size
from legged_gym.utils.video import (WorldRecorder, depth_slots, panel_column, stack_videos, strip_path, video_path,
                                    strip_indices, write_strip)
from terrain import TerrainType

FRAME_EVERY = 2  # control steps per video frame: 50 Hz control → 25 fps, real time


def play_parser() -> argparse.ArgumentParser:
    p = cli.base_parser("Roll out a trained policy, record world 0 and export the deployable policy.",
                        "go2_parkour_teacher")
    p.add_argument("--terrain", choices=[t.name.lower() for t in TerrainType],
                   help="every tile of this type (default: the evaluation mix of obstacles)")
    p.add_argument("--difficulty", type=cli._unit_interval,
                   help="every tile at this difficulty in [0, 1] (default: random)")
    p.add_argument("--steps", type=cli._positive_int, default=500,
                   help="control steps to run (50 Hz); --viewer web runs until Ctrl-C")
    p.add_argument("--video", type=video_path, help="MP4 path (default: <run>/videos/play_<checkpoint>.mp4)")
    p.add_argument("--no_export", action="store_true", help="skip the TorchScript/ONNX export")
    p.add_argument("--strip", type=strip_path,
                   help="also write evenly spaced video frames side by side to this image (.png or .jpg)")
    p.add_argument("--strip_frames", type=cli._positive_int, default=6, help="frames in the --strip image")
    p.add_argument("--versus", type=cli._task_and_run, metavar="TASK=RUN",
                   help="then play this run's model in the same worlds; --video and --strip show both, "
                        "this one below (default video: <run>/videos/versus_<TASK>.mp4)")
    viewer = p.add_argument_group("viewer")
    viewer.add_argument("--viewer", choices=("mujoco", "web"), default="mujoco",
                        help="mujoco: MuJoCo's window beside the recording (needs a display; --headless: none); "
                             "web: the rollout live in the browser, served on --port (no display needed)")
    viewer.add_argument("--port", type=cli._port, default=8080, help="the web viewer's port on localhost")
    viewer.add_argument("--exit_on_close", action="store_true",
                        help="stop the web viewer when its last page is closed (default: keep serving)")
    student = p.add_argument_group("student tasks")
    student.add_argument("--rd", choices=[m.value for m in DropoutMode],
                         help="remote dropout: random (the dropout law, as RD training), full (never connected) "
                              "or off; default: the task's training setting")
    student.add_argument("--drop_at", type=cli._non_negative, metavar="SECONDS",
                         help="cut world 0's remote camera from this time into each of its episodes on")
    cli.sphere_radius_flag(student, "R_s (m), the radius of the exo camera's position sphere (default: the run's)")
    add_renamed(student, "--rs", "--sphere_radius")
    return p


@dataclass
class PlayResult:
    checkpoint: str
    video: str
    exported: dict  # the export's paths, empty with --no_export
    episodes: list
    strip: str | None = None  # the --strip image
    trace: list = field(default_factory=list)  # WorldZeroStep per control step (student tasks)
    seconds: float = 0.0  # wall time of the rollout loop


def prepare(args) -> tuple:
    """(play_cfgs, the video's path, the checkpoint as read) of a rollout, all checked before any env is
    built: the display, the checkpoint (found, read, of the kind the task plays) and its configs, the output
    paths and the episode recorder's memory."""
    if not args.headless and not HAS_DISPLAY:
        raise SystemExit("error: no display for the interactive viewer; pass --headless to only write the video, "
                         "or --viewer web to watch in a browser")
    cfgs = play_cfgs(args)
    saved = checkpoints.read_checkpoint(cfgs[2])  # a truncated, foreign or wrong-kind file now, not after a
    check_policy_kind(cfgs[2], saved, cfgs[1])      # --versus's first rollout
    run_dir, name = os.path.dirname(cfgs[2]), os.path.splitext(os.path.basename(cfgs[2]))[0]
    video = args.video or os.path.join(run_dir, "videos", f"play_{name}.mp4")
    check_file(video, "--video")
    if args.strip:
        check_file(args.strip, "--strip")
    if not args.no_export:
        check_folder(os.path.join(run_dir, "exported"), "the export folder (--no_export: none)")
    check_recorder_fits(cfgs[0].env.num_envs, args.steps, args.device)
    return cfgs, video, saved


def check_recorder_fits(num_envs: int, steps: int, device: str):
    """ValueError, in one line naming the memory, when the rollout's EpisodeRecorder would not fit in the
    device's free memory: it preallocates num_envs × steps episodes (an episode takes at least a step), so
    a huge --steps would otherwise end in the allocator, after the env is built."""
    need, free = EpisodeRecorder.bytes_for(num_envs * steps), free_memory_bytes(device)
    if free is not None and need > free:
        raise ValueError(f"--steps {steps} × {num_envs} env(s): the episode recorder would need {memory_size(need)} "
                         f"({num_envs * steps:,} episodes) and {device} has {memory_size(free)} free: pass a "
                         "smaller --steps or --num_envs")


def play(args, prepared: tuple | None = None) -> PlayResult:
    """One rollout; `prepared`: what prepare(args) returned (made now if None)."""
    cfgs, video, saved = prepared or prepare(args)
    env, env_cfg, policy, path = make_env_and_policy(args, cfgs, saved)
    student = policy.kind == "student"
    print(describe(args, env, env_cfg, policy, path))

    mirror = WorldMirror(env.scene, world=0)
    recorder = WorldRecorder(mirror, video, fps=1.0 / (env.dt * FRAME_EVERY))
    probe = StepProbe(env)  # the episodes are counted as evaluate.py counts them
    episodes = EpisodeRecorder(env.num_envs, env.dt, device=env.device, num_goals=env_cfg.env.num_goals,
                               capacity=env.num_envs * args.steps)  # an episode takes at least a step
    strip_at = set(strip_indices(math.ceil(args.steps / FRAME_EVERY), args.strip_frames)) if args.strip else set()
    strip_frames, trace = [], []
    viewer = None
    start = time.perf_counter()
    try:
        viewer = None if args.headless else mirror.open_viewer()
        lock = contextlib.nullcontext if viewer is None else viewer.lock  # the viewer draws from its own thread
        obs = env.get_observations()
        for step in range(args.steps):
            probe.before()
            obs, rewards, dones, extras = env.step(policy.act(obs))
            episodes.step(**probe.after(rewards, dones, extras))
            policy.reset(dones.bool())
            if student:
                trace.append(world_zero_step(env, dones))
            frame = step % FRAME_EVERY == 0
            if frame or viewer is not None:
                with lock():
                    mirror.sync()
            if frame:
                panels = [panel_column(depth_slots(env, policy.cameras), recorder.height)] if student else []
                rgb = recorder.capture(panels)
                if step // FRAME_EVERY in strip_at:
                    strip_frames.append(rgb)
            if viewer is not None:
                viewer.sync()
                if not viewer.is_running():
                    break
    finally:
        recorder.close()
        if viewer is not None:
            viewer.close()
    seconds = time.perf_counter() - start
    print(f"[play] {step + 1} steps in {seconds:.1f} s ({(step + 1) / seconds:.1f} steps/s)")
    print(f"[play] video: {video} ({recorder.writer.frames} frames)")
    if args.strip:
        write_strip(strip_frames, args.strip)
        print(f"[play] strip: {args.strip} ({len(strip_frames)} frames)")
    if trace and "exo" in policy.cameras:  # a new episode has no remote frame (b_t = 0) until its first one
        missing = sum(s.remote_flag == 0 for s in trace)
        print(f"[play] world 0: remote view missing (b_t = 0) at {missing} of {len(trace)} steps")

    finished = episodes.finish()
    episodes = episode_outcomes(finished, episodes.running())
    print("[play] episodes:")
    for ep in episodes:
        print(f"  env {ep.env}: {ep.steps} steps ({ep.steps * env.dt:.1f} s), "
              f"{waypoints(ep.goals, env_cfg.env.num_goals)}, {ep.distance:.2f} m, {ep.outcome}")
    if finished.num_diverged:
        print(f"[play] {finished.num_diverged} episode(s) reset after the simulation diverged (not listed)")

    exported = {}
    if not args.no_export:
        exported = export_policy(env, env_cfg, args.task, path, policy)
        print(f"[play] exported: {', '.join(str(p) for p in exported.values())}")
    return PlayResult(path, video, exported, episodes, args.strip, trace, seconds)


def web(args) -> int:
    """--viewer web: the rollout live in the browser until Ctrl-C (legged_gym/viewer/); the port is
    checked before the env is built. Returns the control steps played since the last reset."""
    recorded = [f"--{f}" for f in ("versus", "video", "strip") if getattr(args, f)]
    if recorded:
        raise ValueError(f"{', '.join(recorded)}: for a recorded rollout; --viewer web shows a live one")
    try:
        from legged_gym.viewer import driver
    except ImportError as err:
        raise ValueError(f"--viewer web needs viser ({err}): pip install -e '.[web]'") from None
    driver.check_port(args.port)
    env, env_cfg, policy, path = make_env_and_policy(args)
    print(describe(args, env, env_cfg, policy, path))
    return driver.serve(env, policy, args.port, args.exit_on_close)


@dataclass
class VersusResult:
    first: PlayResult
    second: PlayResult
    video: str  # both rollouts, first over second
    strip: str | None = None


def _versus_label(task: str, checkpoint: str) -> str:
    """A half's label: `task, model_N` for a pretrained/<task> folder, else `task: <run folder>/model_N`."""
    folder, model = os.path.basename(os.path.dirname(checkpoint)), os.path.splitext(os.path.basename(checkpoint))[0]
    return f"{task}, {model}" if folder == task else f"{task}: {folder}/{model}"


def versus(args) -> VersusResult:
    """Play the --task model, then the --versus model with the same flags (seed, terrain, vision), and
    stack their videos. Each model's own video and export go to its run folder, as a single play's."""
    task, run = args.versus
    for flag in ("video", "strip"):
        if getattr(args, flag):
            check_file(getattr(args, flag), f"--{flag}")
    solo = dict(video=None, strip=None)
    halves = [argparse.Namespace(**{**vars(args), **solo}),
              argparse.Namespace(**{**vars(args), **solo, "task": task, "load_run": run, "checkpoint": None})]
    prepared = [prepare(half) for half in halves]  # both checkpoints found and read before the first rollout
    first, second = [play(half, ready) for half, ready in zip(halves, prepared)]
    video = args.video or os.path.join(os.path.dirname(first.checkpoint), "videos", f"versus_{task}.mp4")
    labels = [_versus_label(name, r.checkpoint) for name, r in ((args.task, first), (task, second))]
    frames = stack_videos([first.video, second.video], labels, video, args.strip, args.strip_frames)
    print(f"[play] versus video: {video} ({frames} frames, {args.task} over {task})")
    if args.strip:
        print(f"[play] versus strip: {args.strip}")
    return VersusResult(first, second, video, args.strip)


def main(argv=None):
    args = play_parser().parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING  # no Warp banner or per-module load lines
    try:
        if args.viewer == "web":
            return web(args)
        return versus(args) if args.versus else play(args)
    except (checkpoints.CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {cli.error_line(err)}")


if __name__ == "__main__":
    main()
