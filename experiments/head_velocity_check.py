"""How far a student's velocity estimate v̂ is from the simulator's, and how much its head's actions move
when it reads the true velocity instead (`student.head_velocity = "true"`), on the same observations.

Rolls the student (its own v̂ acting) under a protocol; per step records the true base velocity of the
policy observation, v̂ of the same proprioception, and the actions of a second copy of the policy whose
head reads the true velocity. Prints and writes to --out: per axis the correlation and RMS error
(in the observation's scale, the velocity × 2), and the mean |Δaction| per step window.

    python experiments/head_velocity_check.py pretrained/go2_multiview_ego --protocol reference \
        --num_envs 32 --steps 300 --out results/onboard_ablation/true_velocity_cpu/head_velocity_check.json
"""

import argparse
import dataclasses
import json
import os
import shlex
import sys

import torch
import warp as wp

from legged_gym.eval.policy_io import load_policy
from legged_gym.eval.protocols import get_protocol
from legged_gym.eval.runner import build
from legged_gym.runs import Evaluation, RunSpec, compose
from legged_gym.utils import cli
from legged_gym.utils.checkpoints import resolve_checkpoint

SKIP = 20  # steps left out of the estimate's statistics: the episodes' first, still standing


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoint", help="a student run folder or model_N.pt")
    p.add_argument("--protocol", default="reference")
    p.add_argument("--num_envs", type=cli._positive_int, default=32)
    p.add_argument("--steps", type=cli._positive_int, default=300)
    p.add_argument("--out", required=True, help="a .json file")
    args = p.parse_args(argv)
    wp.set_device("cpu")
    checkpoint = resolve_checkpoint("", args.checkpoint)
    evaluation = Evaluation(get_protocol(args.protocol), num_envs=args.num_envs)
    env, policy, _, _ = build(checkpoint, evaluation)
    # the same weights with the head reading the true velocity, on the same env (a training-config change only)
    true_velocity = dataclasses.replace(evaluation, assignments=(("student.head_velocity", True),))
    _, true_train_cfg, _ = compose(RunSpec(checkpoint=checkpoint, variant=true_velocity))
    true_head = load_policy(checkpoint, env, true_train_cfg)
    model, layout = policy.model, policy.model.layout
    obs, hint = env.get_observations(), None
    true, estimated, gaps = [], [], []
    with torch.no_grad():
        for step in range(args.steps):
            proprio_obs = obs["policy"]
            if step >= SKIP:
                true.append(proprio_obs[:, layout.priv_explicit])
                estimated.append(model.actor_input.estimator(proprio_obs[:, layout.proprio]))
            action = policy.act(obs, hint)
            gaps.append(float((true_head.act(obs, hint) - action).abs().mean()))
            obs, _, dones, extras = env.step(action)
            hint = extras.get("max_fresh")
            policy.reset(dones)
            true_head.reset(dones)
    t, e = torch.cat(true), torch.cat(estimated)
    result = {
        "checkpoint": args.checkpoint, "protocol": args.protocol, "num_envs": args.num_envs, "steps": args.steps,
        "velocity_axes": ["x", "y", "z"], "scale": "the observation's: base velocity (body frame) × 2.0",
        "correlation": [float(torch.corrcoef(torch.stack([t[:, i], e[:, i]]))[0, 1]) for i in range(3)],
        "rms_error": ((t - e) ** 2).mean(0).sqrt().tolist(), "true_sd": t.std(0).tolist(),
        "mean_abs_action_gap_per_10_steps": [sum(gaps[i:i + 10]) / len(gaps[i:i + 10])
                                             for i in range(0, len(gaps), 10)],
        "command": shlex.join(["python", "experiments/head_velocity_check.py", *(argv or sys.argv[1:])]),
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps({k: result[k] for k in ("correlation", "rms_error", "true_sd")}, indent=1))
    windows = result["mean_abs_action_gap_per_10_steps"]
    print(f"mean |Δaction| of the true-velocity head: {windows[0]:.3f} in the first 10 steps, "
          f"{min(windows[1:]):.3f}–{max(windows[1:]):.3f} per 10 steps after; {args.out}")


if __name__ == "__main__":
    main()
