"""The student's rollout pass, step by step: its arithmetic (the profiler's FLOP count of matrix products
and convolutions) and how many worlds receive a depth frame, at frame steps and between them.

    python benchmarks/frame_step_work.py --num_envs 64 --steps 40 [--task go2_multiview] [--env_set ...]

Builds the task and its runner as train.py does (on the CPU), trains `--warmup` iterations so that
episodes are under way, then runs `--steps` rollout steps, each policy pass (`alg.act`) under the
profiler. A frame reaches the worlds at two steps (the render step: the worlds whose episode began since
the last frame, at most `depth.max_first_frames`; the next step: the others). The student's encoder runs
on every world at the second and on a batch of `depth.max_first_frames` at the first (on all of them
where that is the number of worlds); the JSON says what share of the pass's arithmetic each kind of step
carries and how many worlds were fresh.
"""

import argparse
import sys
from collections import Counter

import torch
import warp as wp
from torch.profiler import ProfilerActivity, profile

import legged_gym.envs  # noqa: F401

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import (add_config_flags, assignment_suffix, command_line, commit, composed_configs,  # noqa: E402
                    warmed_runner, write_result)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_multiview")
    p.add_argument("--num_envs", type=int, default=64)
    p.add_argument("--steps", type=int, default=40)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--teacher", default="pretrained/go2_parkour_teacher", help="teacher run folder or model_N.pt")
    add_config_flags(p)
    args = p.parse_args()
    wp.set_device("cpu")
    env_cfg, train_cfg = composed_configs(args)
    if env_cfg.env.kind != "student":
        sys.exit(f"error: {args.task} has no depth frames; frame_step_work.py profiles a student's rollout")
    with warmed_runner(args.task, env_cfg, train_cfg, "cpu", args.teacher, args.warmup) as (env, runner):
        steps = rollout_work(runner.alg, env, args.steps)
    kinds = {}
    for step in steps:
        kind = kinds.setdefault(step["kind"], {"steps": 0, "mflop": 0.0, "fresh_worlds": []})
        kind["steps"] += 1
        kind["mflop"] += step["mflop"]
        kind["fresh_worlds"].append(step["fresh_worlds"])
    total = sum(k["mflop"] for k in kinds.values())
    for name, kind in kinds.items():
        kind["mflop_per_step"] = kind["mflop"] / kind["steps"]
        kind["share_of_mflop"] = kind["mflop"] / total
        kind["mean_fresh_share"] = sum(kind["fresh_worlds"]) / (kind["steps"] * args.num_envs)
        print(f"{name:14s} {kind['steps']:3d} steps, {kind['mflop_per_step']:9.2f} MFLOP each "
              f"({100 * kind['share_of_mflop']:.1f}% of the pass's), "
              f"fresh worlds {100 * kind['mean_fresh_share']:.1f}%")
    result = {"benchmark": "frame_step_work", "task": args.task, "device": "cpu", "num_envs": args.num_envs,
              "kinds": kinds, "steps": steps, "commit": commit(), "command": command_line("frame_step_work.py", args)}
    write_result("frame_step_work", result, assignment_suffix(args))


def rollout_work(alg, env, steps: int) -> list:
    """Per rollout step: its kind (a step with no frame, the render step, the step after it), the MFLOP of its
    policy pass and the worlds whose frame arrived."""
    obs, out, last_frame = env.get_observations(), [], None
    with torch.inference_mode():
        for k in range(steps):
            hint = alg._next_max_fresh
            with profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
                actions = alg.act(obs)
            flops = Counter()
            for event in prof.events():
                if event.flops:
                    flops[event.name] += event.flops
            fresh = int(obs["depth_fresh"].sum())
            kind = "no_frame" if not hint else ("render_step" if last_frame != k - 1 else "step_after")
            if hint:
                last_frame = k
            out.append({"step": k, "kind": kind, "fresh_worlds": fresh, "mflop": sum(flops.values()) / 1e6,
                        "mflop_by_op": {name: f / 1e6 for name, f in flops.most_common()}})
            obs, rewards, dones, extras = env.step(actions)
            alg.process_env_step(obs, rewards, dones, extras)
    return out


if __name__ == "__main__":
    main()
