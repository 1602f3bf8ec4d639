"""A trained policy set up for watching: its run's configs under play's variant, its env and policy.

play.py (video, MuJoCo's viewer, the side-by-side comparison) and any other front end that steps a
policy for a person to see build the env here, so they all play a checkpoint as it was trained: the
run's saved configs, then the `Play` variant (one env, the evaluation's tiles, no randomisation), then
the command line (legged_gym/runs/).
"""

import argparse
import json
import os
from dataclasses import dataclass

import torch
import warp as wp

from legged_gym.envs.export_metadata import policy_metadata
from legged_gym.eval.policy_io import load_policy
from legged_gym.runs import Play, RunSpec, compose
from legged_gym.runs.command_line import checkpoint_of
from legged_gym.utils import checkpoints
from legged_gym.utils.task_registry import task_registry

def play_cfgs(args):
    """(env_cfg, train_cfg, checkpoint path) for play.py's arguments: the checkpoint the flags name, its
    run's configs (legged_gym.runs: the task, the run's config.json, `Play`, the command line). A
    checkpoint without a readable config.json, or of another task, plays with the task's registered
    configs (`load_policy` then refuses another task's weights and names the task they were trained for)."""
    path = checkpoint_of(args)
    env_cfg, train_cfg, provenance = compose(RunSpec(args.task, path, Play(args.terrain, args.difficulty), args,
                                                     strict=False))
    if provenance["note"]:
        print(f"[play] {provenance['note']}: playing with the registered configs of {args.task}")
    return env_cfg, train_cfg, path


def make_env_and_policy(args, cfgs=None, saved=None):
    """(env, env_cfg, InferencePolicy, checkpoint path); the checkpoint is found before the env is built
    (or given: `cfgs`, play_cfgs(args) made already; `saved`, the checkpoint already read).

    With --drop_at the remote link of world 0 is forced off (RemoteDropout.force_disconnect) and the env
    reset once more, so the hold applies from the rollout's very first depth frame.
    """
    env_cfg, train_cfg, path = cfgs or play_cfgs(args)
    if args.device == "cpu":
        wp.set_device("cpu")
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    policy = load_policy(path, env, train_cfg, saved)
    if getattr(args, "drop_at", None) is not None:
        world_zero = torch.arange(env.num_envs, device=env.device) == 0
        env.dropout.force_disconnect(world_zero, args.drop_at, lambda: env.episode_length_buf * env.dt)
        env.reset()
    return env, env_cfg, policy, path


def export_policy(env, env_cfg, task: str, path: str, policy) -> dict:
    """The deployable policy of checkpoint `path` and its metadata into <run>/exported/; the written paths."""
    return policy.export(os.path.join(os.path.dirname(path), "exported"), policy_metadata(env, env_cfg, task, path,
                                                                                           policy))


def export_made_from(checkpoint: str) -> str | None:
    """<run>/exported/<teacher|student>.json if it was exported from `checkpoint` (and after it was
    written), else None."""
    for kind in ("teacher", "student"):
        path = os.path.join(os.path.dirname(checkpoint), "exported", f"{kind}.json")
        try:
            with open(path) as f:
                made_from = json.load(f).get("checkpoint")
        except (OSError, ValueError, AttributeError):
            continue
        if made_from == os.path.basename(checkpoint) and os.path.getmtime(path) >= os.path.getmtime(checkpoint):
            return path
    return None


def export_checkpoint(checkpoint: str, device: str = "cpu") -> str:
    """Export `checkpoint` as play.py does, from a one-env play env of its run's task; the metadata's path."""
    task = checkpoints.run_config(checkpoint)["task"]
    args = argparse.Namespace(task=task, load_run=checkpoint, checkpoint=None, num_envs=1, seed=None, terrain=None,
                              difficulty=None, experiment_name=None, run_name=None, device=device, rd=None,
                              sphere_radius=None, drop_at=None)
    env, env_cfg, policy, path = make_env_and_policy(args)
    return str(export_policy(env, env_cfg, task, path, policy)["metadata"])


def describe(args, env, env_cfg, policy, path: str) -> str:
    """What is played: the policy, its checkpoint, the envs and tiles, and a student's vision settings."""
    lines = [f"[play] {policy.kind} {path} on {env.num_envs} env(s), terrain {args.terrain or 'mix'}, "
             f"difficulty {'random' if args.difficulty is None else args.difficulty}"]
    if policy.kind == "student":
        cut = "" if args.drop_at is None else f", world 0's remote camera cut at {args.drop_at:g} s"
        lines.append(f"[play] cameras {'+'.join(policy.cameras)}, remote dropout {env_cfg.remote_dropout.mode}, "
                     f"R_s {env_cfg.exo_camera.sphere_radius:g} m{cut}, trained under the "
                     f"{env_cfg.env.training_laws} laws")
    return "\n".join(lines)


@dataclass
class WorldZeroStep:
    """What world 0's policy received after one control step (student tasks)."""

    t: float  # s into world 0's episode (0 right after a reset)
    remote_flag: float  # b_t delivered with the latest depth frame
    exo_zero: bool  # the delivered exo image is all zeros (dropped, or not rendered for an onboard-only policy)
    done: bool  # the episode ended at this step (t, b_t and the images are the new episode's)


def world_zero_step(env, dones) -> WorldZeroStep:
    return WorldZeroStep(float(env.episode_length_buf[0]) * env.dt, float(env.remote_flag[0, 0]),
                         not bool(env.images[0, 1].any()), bool(dones[0]))
