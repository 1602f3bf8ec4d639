"""Training throughput: env-steps/s of collection + learning with a task's training config.

Builds the registered task and its runner exactly as train.py does (TensorBoard logging on;
teacher: PPO 24 steps/env, 5 epochs × 4 minibatches; student: DAgger 120 steps/env with both
cameras at 10 Hz), runs `--warmup` iterations (kernel compilation, graph capture), then times
`--iterations` more. For a student it also times one depth render of all worlds.

    python benchmarks/bench_train.py --device cuda:0 --num_envs 4096 --iterations 20
    python benchmarks/bench_train.py --task go2_multiview --teacher logs/go2_parkour_teacher/RUN --num_envs 4096
"""

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from collections import Counter

import torch
import warp as wp

import legged_gym.envs  # noqa: F401
from legged_gym.scripts.train import TEACHER_EXPERIMENT
from legged_gym.utils.checkpoints import resolve_checkpoint
from legged_gym.utils.cli import default_device
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import make_runner, runner_cfg

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import command_line, commit, device_name, write_result  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--teacher", help="student tasks: teacher run folder or model_N.pt")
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
        if args.teacher:
            runner.load(resolve_checkpoint(TEACHER_EXPERIMENT, args.teacher))
        runner.learn(args.warmup, init_at_random_ep_len=True)
        learn_s = time_updates(runner.alg, sync)
        sync()
        t0 = time.time()
        runner.learn(args.iterations)
        sync()
        elapsed = time.time() - t0
        learn_total = learn_s[0]  # before the sync count's extra iteration
        syncs = host_syncs(runner) if args.device.startswith("cuda") else None
    steps = args.iterations * train_cfg.runner.num_steps_per_env * args.num_envs
    student = hasattr(env, "depth")
    render = render_ms(env, sync) if student else None
    peak_gb = torch.cuda.max_memory_allocated() / 1e9 if args.device.startswith("cuda") else None  # render included
    result = {
        "benchmark": "train_student_dagger" if student else "train_teacher_ppo",
        "task": args.task,
        "device": device_name(args.device),
        "num_envs": args.num_envs,
        "env_steps_per_s": steps / elapsed,
        "seconds_per_iteration": elapsed / args.iterations,
        "collection_env_steps_per_s": steps / (elapsed - learn_total),
        "learn_seconds_per_iteration": learn_total / args.iterations,
        "timed_iterations": args.iterations,
        "warmup_iterations": args.warmup,
        "setup_s": setup_s,
        "bad_worlds_reset": int(env.bad_world_count),
        "host_syncs_per_iteration": None if syncs is None else sum(syncs.values()),
        "host_sync_sites": syncs,
        "render_ms_per_frame": render,
        "gpu_peak_memory_gb": peak_gb,
        "gpu_peak_memory_mb_per_env": None if peak_gb is None else 1e3 * peak_gb / args.num_envs,
        "train_cfg": runner_cfg(train_cfg),
        "commit": commit(),
        "command": command_line("bench_train.py", args),
    }
    print(json.dumps({k: v for k, v in result.items() if k != "train_cfg"}, indent=2))
    write_result("student" if student else "train", result)


def time_updates(alg, sync) -> list:
    """Wraps the algorithm's update so that the seconds spent learning accumulate in the returned cell;
    collection time is the rest of each iteration."""
    spent = [0.0]
    update = alg.update

    def timed_update(*args, **kwargs):
        sync()
        t0 = time.time()
        out = update(*args, **kwargs)
        sync()
        spent[0] += time.time() - t0
        return out

    alg.update = timed_update
    return spent


def host_syncs(runner) -> dict:
    """{"file:line": count} of the synchronising CUDA calls of one more iteration (torch's sync
    debug mode, which sees most but not all of them); a rollout step should make none."""
    save, runner.save = runner.save, lambda *args, **kwargs: None  # a checkpoint's copies to the host are not the step's
    torch.cuda.set_sync_debug_mode("warn")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            runner.learn(1)
    finally:
        torch.cuda.set_sync_debug_mode(0)
        runner.save = save
    sites = Counter(f"{os.path.relpath(w.filename)}:{w.lineno}" for w in caught
                    if "synchronizing" in str(w.message))
    return dict(sites.most_common())


def render_ms(env, sync, repeats: int = 20) -> float:
    """Milliseconds for one render + processing of both cameras in every world."""
    sensor = env.depth.sensor
    sensor.render()
    sync()
    t0 = time.time()
    for _ in range(repeats):
        sensor.render()
    sync()
    return 1000 * (time.time() - t0) / repeats


if __name__ == "__main__":
    main()
