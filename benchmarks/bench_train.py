"""Teacher training throughput: env-steps/s of PPO collection + learning with the training config.

Builds the registered teacher task and its TeacherRunner exactly as train.py does (TensorBoard
logging on, 24 steps/env, 5 epochs × 4 minibatches), runs `--warmup` iterations (kernel
compilation, graph capture), then times `--iterations` more.

    python benchmarks/bench_train.py --device cuda:0 --num_envs 4096 --iterations 20
"""

import argparse
import json
import sys
import tempfile
import time

import torch
import warp as wp

import legged_gym.envs  # noqa: F401
from legged_gym.utils.cli import default_device
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import make_runner, runner_cfg

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import commit, device_name, write_result  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--warmup", type=int, default=3)
    args = p.parse_args()
    if args.device == "cpu":
        wp.set_device("cpu")
    env_cfg, train_cfg = task_registry.get_cfgs(args.task)
    env_cfg.env.num_envs = args.num_envs
    t0 = time.time()
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    setup_s = time.time() - t0
    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    with tempfile.TemporaryDirectory() as log_dir:
        runner = make_runner(env, train_cfg, log_dir, args.device)
        runner.learn(args.warmup, init_at_random_ep_len=True)
        sync()
        t0 = time.time()
        runner.learn(args.iterations)
        sync()
        elapsed = time.time() - t0
    steps = args.iterations * train_cfg.runner.num_steps_per_env * args.num_envs
    result = {
        "benchmark": "train_teacher_ppo",
        "device": device_name(args.device),
        "num_envs": args.num_envs,
        "env_steps_per_s": steps / elapsed,
        "seconds_per_iteration": elapsed / args.iterations,
        "timed_iterations": args.iterations,
        "warmup_iterations": args.warmup,
        "setup_s": setup_s,
        "bad_worlds_reset": int(env.bad_world_count),
        "train_cfg": runner_cfg(train_cfg),
        "commit": commit(),
        "command": f"python benchmarks/bench_train.py --device {args.device} --num_envs {args.num_envs} "
                   f"--iterations {args.iterations} --warmup {args.warmup}",
    }
    print(json.dumps({k: v for k, v in result.items() if k != "train_cfg"}, indent=2))
    write_result("train", result)


if __name__ == "__main__":
    main()
