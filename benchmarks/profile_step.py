"""Profile the env step: the torch profiler's top operations, and (on CUDA) a check for host syncs.

    python benchmarks/profile_step.py --device cuda:0 --num_envs 4096 [--task go2_multiview]

On CUDA the timed steps run under `torch.cuda.set_sync_debug_mode("warn")`, so every operation
that makes the host wait for the GPU inside the step path prints a warning with its stack.
"""

import argparse
import time

import torch
import warp as wp
from torch.profiler import ProfilerActivity, profile

import legged_gym.envs  # noqa: F401
from legged_gym.utils.cli import default_device
from legged_gym.utils.task_registry import task_registry


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--rows", type=int, default=25, help="profiler table rows")
    args = p.parse_args()
    cuda = args.device.startswith("cuda")
    if not cuda:
        wp.set_device("cpu")
    env_cfg, _ = task_registry.get_cfgs(args.task)
    env_cfg.env.num_envs = args.num_envs
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    actions = torch.zeros(args.num_envs, env.num_actions, device=args.device)
    for _ in range(10):  # warm-up: kernel loads, graph capture
        env.step(actions)
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    sync()
    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if cuda else [])
    if cuda:
        torch.cuda.set_sync_debug_mode("warn")
    t0 = time.time()
    with profile(activities=activities) as prof:
        for _ in range(args.steps):
            env.step(actions)
        sync()
    elapsed = time.time() - t0
    if cuda:
        torch.cuda.set_sync_debug_mode("default")
    sort = "cuda_time_total" if cuda else "cpu_time_total"
    print(prof.key_averages().table(sort_by=sort, row_limit=args.rows))
    print(f"{args.steps} steps × {args.num_envs} envs in {elapsed:.2f} s under the profiler "
          f"({args.steps * args.num_envs / elapsed:,.0f} env-steps/s)")


if __name__ == "__main__":
    main()
