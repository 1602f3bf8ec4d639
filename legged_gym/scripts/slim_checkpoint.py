"""Keep a model small for pretrained/: `python legged_gym/scripts/slim_checkpoint.py RUN_OR_PT OUT_DIR`.

A training checkpoint carries optimiser states (the teacher's three Adams; the student's Adam and a
copy of its teacher) beside float32 weights. A finished model needs only what play, evaluation and
distillation load: the teacher's actor or the student's network. These are stored in float16 when
the float16 policy's actions stay within --atol of the float32 policy's on a short rollout of the
model's own task (driven by the float32 policy, 4 envs on the CPU); otherwise in float32.
OUT_DIR receives model_N.pt, marked `weights_only` (train.py refuses to resume from it), and the
run's config.json.

`--resumable` is for a model still training: everything is kept, weights in float32, and only the
optimisers' moment estimates are stored in bfloat16 (a third smaller); `train.py --resume` continues
from it, PyTorch's optimiser load casting the moments back to the parameters' float32.
"""

import argparse
import os
import shutil
import sys
import tempfile

import torch
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.eval.protocols import get_protocol
from legged_gym.runs import Evaluation, RunSpec, compose
from legged_gym.runs.checkpoints import saved_run
from legged_gym.utils import cli
from legged_gym.utils.checkpoints import CheckpointError, read_checkpoint, resolve_model
from legged_gym.utils.outputs import check_folder
from legged_gym.eval.policy_io import KINDS, load_policy, policy_kind
from legged_gym.utils.task_registry import task_registry
from rsl_rl_ext.runners.atomic_save import save_atomically


def slim(saved: dict, key: str, half: bool) -> dict:
    """The weights-only checkpoint of `saved`'s model under `key`, floats in float16 if `half`."""
    weights = {k: v.half() if half and v.is_floating_point() else v for k, v in saved[key].items()}
    return {key: weights, "iter": saved.get("iter", 0), "infos": None, "weights_only": True}


def resumable(saved: dict) -> dict:
    """`saved` with every optimiser's floating-point state (Adam's moments; not its step count) in bfloat16."""
    def compact(state: dict) -> dict:
        return {**state, "state": {i: {k: v.bfloat16() if torch.is_tensor(v) and v.is_floating_point() and k != "step"
                                       else v for k, v in per_param.items()}
                                   for i, per_param in state["state"].items()}}
    return {k: compact(v) if k.startswith("optimizer") and isinstance(v, dict) and "state" in v else v
            for k, v in saved.items()}


def checkpoint_env(checkpoint: str):
    """(env, train config) of the checkpoint's task: 4 envs, CPU, the paper protocol's terrain and
    randomisation."""
    env_cfg, train_cfg, provenance = compose(RunSpec(checkpoint=checkpoint,
                                                     variant=Evaluation(get_protocol("paper"), num_envs=4)))
    env, _ = task_registry.make_env(provenance["task"], env_cfg, device="cpu")
    return env, train_cfg


def action_gap(checkpoint: str, candidate: str, steps: int) -> float:
    """max |a(candidate) − a(checkpoint)| over `steps` control steps of the checkpoint's task, the env
    driven by the checkpoint's policy (checkpoint_env)."""
    env, train_cfg = checkpoint_env(checkpoint)
    reference, other = load_policy(checkpoint, env, train_cfg), load_policy(candidate, env, train_cfg)
    gap, obs = 0.0, env.get_observations()
    for _ in range(steps):
        actions = reference.act(obs)
        gap = max(gap, float((other.act(obs) - actions).abs().max()))
        obs, _, dones, _ = env.step(actions)
        reference.reset(dones)
        other.reset(dones)
    return gap


def main(argv=None) -> str:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                allow_abbrev=False)
    p.add_argument("checkpoint", help="run folder (its last model_N.pt) or a model_N.pt")
    p.add_argument("out_dir", help="folder for model_N.pt and config.json, e.g. pretrained/go2_multiview")
    p.add_argument("--atol", type=cli._non_negative, default=0.01,
                   help="largest float16 action error accepted (action units)")
    p.add_argument("--steps", type=cli._positive_int, default=100, help="control steps of the float16 check")
    p.add_argument("--fp32", action="store_true", help="keep float32 without checking float16")
    p.add_argument("--resumable", action="store_true",
                   help="a model still training: keep everything, optimiser moments in bfloat16")
    args = p.parse_args(argv)
    wp.set_device("cpu")
    try:
        check_folder(args.out_dir, "out_dir")
        source = resolve_model(args.checkpoint)
        if os.path.realpath(args.out_dir) == os.path.realpath(os.path.dirname(source)):
            raise ValueError(f"out_dir {args.out_dir} is the checkpoint's own folder: the slim file would "
                             "replace the full one; give another folder")
        config = saved_run(source)  # checked here, not first in the float16 check's env
        _, train_cfg = task_registry.get_cfgs(config["task"])
        key = KINDS[policy_kind(train_cfg)][1]
        saved = read_checkpoint(source)
        if key not in saved:
            raise CheckpointError(f"{source} holds no {key} (task {config['task']})")
    except (CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {cli.error_line(err)}")
    if args.resumable:
        if saved.get("weights_only"):
            sys.exit(f"error: {source} is already weights only: nothing to resume")
        return _write(resumable(saved), source, args.out_dir, "resumable, optimiser moments in bfloat16")
    half = not args.fp32
    try:  # the weights must fit the task's network: a model that loads nowhere is no finished model
        if half:
            with tempfile.TemporaryDirectory() as tmp:
                candidate = os.path.join(tmp, os.path.basename(source))
                save_atomically(slim(saved, key, True), candidate)
                shutil.copy(os.path.join(os.path.dirname(source), "config.json"), tmp)
                gap = action_gap(source, candidate, args.steps)
            half = gap <= args.atol
            print(f"[slim] float16 actions within {gap:.2e} of float32 over {args.steps} steps: "
                  f"{'float16' if half else f'float32 (above --atol {args.atol})'}")
        else:
            env, train_cfg = checkpoint_env(source)
            load_policy(source, env, train_cfg, saved=saved)
    except CheckpointError as err:
        sys.exit(f"error: {cli.error_line(err)}")
    return _write(slim(saved, key, half), source, args.out_dir, "weights only")


def _write(checkpoint: dict, source: str, out_dir: str, what: str) -> str:
    """checkpoint as OUT_DIR/<the source's name>, with the run's config.json beside it."""
    os.makedirs(out_dir, exist_ok=True)
    out = os.path.join(out_dir, os.path.basename(source))
    save_atomically(checkpoint, out)
    shutil.copy(os.path.join(os.path.dirname(source), "config.json"), out_dir)
    print(f"[slim] {source} ({os.path.getsize(source) / 2**20:.1f} MiB) → {out} "
          f"({os.path.getsize(out) / 2**20:.1f} MiB, {what})")
    return out


if __name__ == "__main__":
    main()
