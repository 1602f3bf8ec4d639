"""Play a trained teacher: `python legged_gym/scripts/play.py --task go2_parkour_teacher --terrain gap --headless`.

Loads logs/<experiment>/<run>/model_N.pt (latest run and iteration unless --load_run/--checkpoint),
drives the env with the deployable policy `act_deploy` (history encoder + velocity estimator, no
privileged input), records world 0 to <run>/videos/play_model_N.mp4, prints every episode's goals,
distance and outcome, and exports the deployable policy to <run>/exported/. Without --headless,
MuJoCo's interactive viewer shows world 0 as well.
"""

import os

HAS_DISPLAY = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
if not HAS_DISPLAY:  # offscreen rendering through EGL; MUJOCO_GL is read when mujoco is first imported
    os.environ.setdefault("MUJOCO_GL", "egl")  # (with a display MuJoCo's GLFW default also suits the viewer)

import argparse
import contextlib
import sys
from dataclasses import dataclass

import mujoco
import torch
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.sim.scene import JOINTS
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.config import class_to_dict
from legged_gym.utils.policy_io import load_teacher_policy
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.video import WorldMirror, WorldRecorder
from rsl_rl_ext import export_teacher
from terrain import TerrainType

FRAME_EVERY = 2  # control steps per video frame: 50 Hz control → 25 fps, real time


def _difficulty(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"difficulty must be in [0, 1], got {text}")
    return value


def play_parser() -> argparse.ArgumentParser:
    p = cli.base_parser("Roll out a trained policy, record world 0 and export the deployable policy.",
                        "go2_parkour_teacher")
    p.add_argument("--terrain", choices=[t.name.lower() for t in TerrainType],
                   help="every tile of this type (default: the evaluation mix of obstacles)")
    p.add_argument("--difficulty", type=_difficulty, help="every tile at this difficulty in [0, 1] (default: random)")
    p.add_argument("--steps", type=cli._positive_int, default=500, help="control steps to run (50 Hz)")
    p.add_argument("--video", help="MP4 path (default: <run>/videos/play_<checkpoint>.mp4)")
    p.add_argument("--no_export", action="store_true", help="skip the TorchScript/ONNX export")
    return p


def play_cfgs(args):
    """The task's configs for play: 1 env by default, a fixed 5 × 5 tile set, no randomisation or pushes."""
    env_cfg, train_cfg = task_registry.get_cfgs(args.task)
    env_cfg.env.num_envs = 1
    cli.apply_overrides(args, env_cfg, train_cfg)
    t = env_cfg.terrain
    t.preset, t.curriculum = "eval", False  # env i stays on tile i of the 5 × 5 set
    t.only_type, t.difficulty = args.terrain, args.difficulty
    dr = env_cfg.domain_rand
    dr.randomize_friction = dr.randomize_base_mass = dr.randomize_base_com = dr.randomize_motor = False
    dr.push_robots = False
    return env_cfg, train_cfg


def make_env_and_policy(args):
    """(env, env_cfg, actor, checkpoint path); the checkpoint is found before the env is built."""
    env_cfg, train_cfg = play_cfgs(args)
    r = train_cfg.runner
    path = checkpoints.resolve_checkpoint(r.experiment_name, r.load_run, r.checkpoint)
    if args.device == "cpu":
        wp.set_device("cpu")
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    return env, env_cfg, load_teacher_policy(path, env, train_cfg), path


def deploy_action(actor, env) -> torch.Tensor:
    """The policy's action from the deployable parts of the observation only."""
    obs, lay = env.obs_buf, env.layout
    return actor.act_deploy(obs[:, lay.proprio], obs[:, lay.history], obs[:, lay.scan])


@dataclass
class Episode:
    env: int
    steps: int
    goals: int
    distance: float  # m from the spawn point, in the plane
    outcome: str  # fell | all goals | time-out | diverged | running (cut by --steps)


class EpisodeTracker:
    """Per-env episode outcomes. The env resets inside step(), so the pre-step state is kept."""

    def __init__(self, env):
        self.env = env
        self.episodes = []

    def _state(self):
        env = self.env
        distance = (env.base_pos[:, :2] - env.scene.spawn[env.tile_ids, :2]).norm(dim=1)
        return env.episode_length_buf.clone(), env.goal_idx.clone(), distance

    def step(self, actions: torch.Tensor):
        env = self.env
        length, goals, distance = self._state()
        bad_before = int(env.bad_world_count)
        _, _, dones, _ = env.step(actions)
        diverged = int(env.bad_world_count) > bad_before  # a total: marks every non-fall reset of this step
        for i in dones.nonzero().flatten().tolist():
            if env.fell_buf[i]:
                outcome, reached = "fell", int(goals[i])
            elif diverged:
                outcome, reached = "diverged", int(goals[i])
            elif length[i] + 1 > env.max_episode_length:
                outcome, reached = "time-out", int(goals[i])
            else:  # the last goal was reached in this step
                outcome, reached = "all goals", env.cfg.env.num_goals
            self.episodes.append(Episode(i, int(length[i]) + 1, reached, float(distance[i]), outcome))

    def finish(self) -> list:
        """The finished episodes plus each env's episode still running."""
        length, goals, distance = self._state()
        running = [Episode(i, int(length[i]), int(goals[i]), float(distance[i]), "running")
                   for i in range(self.env.num_envs)]
        return self.episodes + running


def export_metadata(env, env_cfg, task: str, checkpoint_path: str) -> dict:
    """What a deployment needs beside the network: joint order, PD, action mapping, observation layout."""
    c, lay = env_cfg.control, env.layout
    return {
        "task": task,
        "checkpoint": os.path.abspath(checkpoint_path),
        "joint_order": list(JOINTS),
        "default_joint_angles": env.default_dof_pos.tolist(),
        "kp": c.stiffness,
        "kd": c.damping,
        "action_scale": c.action_scale,
        "action_clip": c.clip_actions,
        "action_delay_steps": c.action_delay,
        "control_dt": env.dt,
        "observation": {
            "num_obs": lay.num_obs,
            "slices": {name: [s.start, s.stop] for name, s in (
                ("proprio", lay.proprio), ("scandots", lay.scan), ("priv_explicit", lay.priv_explicit),
                ("priv_latent", lay.priv_latent), ("history", lay.history))},
            "history_len": lay.history_len,
            "history_zeroed": list(lay.yaw_slice),
            "scales": class_to_dict(env_cfg.normalization),
        },
    }


def open_viewer(mirror: WorldMirror):
    """MuJoCo's passive viewer on the mirror, its camera following the base."""
    import mujoco.viewer  # only with a display

    viewer = mujoco.viewer.launch_passive(mirror.model, mirror.data)
    viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    viewer.cam.trackbodyid = mirror.base_body
    return viewer


@dataclass
class PlayResult:
    checkpoint: str
    video: str
    exported: dict  # export_teacher's paths, empty with --no_export
    episodes: list


def play(args) -> PlayResult:
    if not args.headless and not HAS_DISPLAY:
        raise SystemExit("error: no display for the interactive viewer; pass --headless to only write the video")
    env, env_cfg, actor, path = make_env_and_policy(args)
    run_dir, name = os.path.dirname(path), os.path.splitext(os.path.basename(path))[0]
    video = args.video or os.path.join(run_dir, "videos", f"play_{name}.mp4")
    print(f"[play] {path} on {env.num_envs} env(s), terrain {args.terrain or 'mix'}, "
          f"difficulty {'random' if args.difficulty is None else args.difficulty}")

    mirror = WorldMirror(env.scene, world=0)
    recorder = WorldRecorder(mirror, video, fps=1.0 / (env.dt * FRAME_EVERY))
    tracker = EpisodeTracker(env)
    viewer = None
    try:
        viewer = None if args.headless else open_viewer(mirror)
        lock = contextlib.nullcontext if viewer is None else viewer.lock  # the viewer draws from its own thread
        with torch.no_grad():
            for step in range(args.steps):
                tracker.step(deploy_action(actor, env))
                frame = step % FRAME_EVERY == 0
                if frame or viewer is not None:
                    with lock():
                        mirror.sync()
                if frame:
                    recorder.capture()
                if viewer is not None:
                    viewer.sync()
                    if not viewer.is_running():
                        break
    finally:
        recorder.close()
        if viewer is not None:
            viewer.close()
    print(f"[play] video: {video} ({recorder.writer.frames} frames)")

    episodes = tracker.finish()
    print("[play] episodes:")
    for ep in episodes:
        print(f"  env {ep.env}: {ep.steps} steps ({ep.steps * env.dt:.1f} s), "
              f"goals {ep.goals}/{env_cfg.env.num_goals}, {ep.distance:.2f} m, {ep.outcome}")

    exported = {}
    if not args.no_export:
        metadata = export_metadata(env, env_cfg, args.task, path)
        exported = export_teacher(actor, os.path.join(run_dir, "exported"), metadata)
        print(f"[play] exported: {', '.join(str(p) for p in exported.values())}")
    return PlayResult(path, video, exported, episodes)


def main(argv=None):
    args = play_parser().parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING  # no Warp banner or per-module load lines
    try:
        return play(args)
    except (checkpoints.CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {err}")


if __name__ == "__main__":
    main()
