"""A fixed-seed CPU rollout's observations and rewards, to check that an optimisation changes no numbers.

    python benchmarks/rollout_fingerprint.py --out before.pt          # at the old commit
    python benchmarks/rollout_fingerprint.py --compare before.pt      # at the new one: max differences

The rollout: a task (default the teacher; `--task go2_multiview` for a student, whose depth images,
b_t and frame flags are compared too) on 8 CPU worlds, seed 1, 100 control steps of a fixed
sinusoidal action pattern (so that joints move, feet touch and some episodes end).
"""

import argparse
import math

import torch
import warp as wp

import legged_gym.envs  # noqa: F401
from legged_gym.runs import RunSpec, compose
from legged_gym.utils.task_registry import task_registry


def rollout(task: str, num_envs: int, steps: int) -> dict:
    wp.set_device("cpu")
    env_cfg, _, _ = compose(RunSpec(task=task))
    env_cfg.env.num_envs = num_envs
    env_cfg.seed = 1
    env, _ = task_registry.make_env(task, env_cfg, device="cpu")
    phase = torch.arange(env.num_actions, dtype=torch.float) / env.num_actions
    obs, rewards, dones = {}, [], []
    for k in range(steps):
        action = 0.5 * torch.sin(2 * math.pi * (k / 25 + phase)).expand(num_envs, -1)
        o, r, d, _ = env.step(action)
        for group, value in o.items():
            obs.setdefault(group, []).append(value.clone())
        rewards.append(r.clone())
        dones.append(d.clone())
    return {**{f"obs/{g}": torch.stack(v) for g, v in obs.items()}, "rewards": torch.stack(rewards),
            "dones": torch.stack(dones)}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--num_envs", type=int, default=8)
    p.add_argument("--steps", type=int, default=100)
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", help="write the rollout here")
    group.add_argument("--compare", help="compare with a rollout written by --out")
    args = p.parse_args()
    now = rollout(args.task, args.num_envs, args.steps)
    if args.out:
        torch.save(now, args.out)
        print(f"wrote {args.out}: {int(now['dones'].sum())} episode ends in {args.steps} steps")
        return
    before = torch.load(args.compare)
    if set(before) != set(now):
        print(f"different observation groups: {sorted(before)} before, {sorted(now)} now")
    for key in sorted(set(now) & set(before)):
        diff = (now[key].float() - before[key].float()).abs().max().item()
        print(f"{key}: max |difference| {diff:.3g}")


if __name__ == "__main__":
    main()
