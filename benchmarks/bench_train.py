"""Training throughput: env-steps/s of collection + learning with a task's training config.

Builds the registered task and its runner exactly as train.py does (TensorBoard logging on;
teacher: PPO 24 steps/env, 5 epochs × 4 minibatches; student: DAgger 120 steps/env with both
cameras at 10 Hz), runs `--warmup` iterations (kernel compilation, graph capture), then times
`--iterations` more. For a student it also times one depth render of all worlds.

    python benchmarks/bench_train.py --device cuda:0 --num_envs 4096 --iterations 20
    python benchmarks/bench_train.py --task go2_multiview --teacher logs/go2_parkour_teacher/RUN --num_envs 4096
"""

import argparse
import contextlib
import gc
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
from legged_gym.utils import cli
from legged_gym.utils.cli import default_device
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import runner_cfg

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import (add_config_flags, assignment_suffix, command_line, commit, composed_configs,  # noqa: E402
                    device_name, per_call_ms, runner_of, timed_regions, update_breakdown, write_result)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--teacher", help="student tasks: teacher run folder or model_N.pt")
    p.add_argument("--num_mini_batches", type=cli._positive_int,
                   help="override algorithm.num_mini_batches (PPO minibatches; DAgger env groups)")
    add_config_flags(p)
    args = p.parse_args()
    if args.device == "cpu":
        wp.set_device("cpu")
    env_cfg, train_cfg = composed_configs(args)
    if args.num_mini_batches is not None:
        train_cfg.algorithm.num_mini_batches = args.num_mini_batches
    t0 = time.time()
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    setup_s = time.time() - t0
    student = env.cfg.env.kind == "student"
    cuda = args.device.startswith("cuda")
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    with tempfile.TemporaryDirectory() as log_dir:
        runner = runner_of(env, train_cfg, log_dir, args.device, args.teacher)
        runner.learn(args.warmup, init_at_random_ep_len=True)
        phase = ["collection"]
        learn_s = time_updates(runner.alg, sync, phase)
        sync()
        t0 = time.time()
        with gc_pauses(phase) as gc_s:
            runner.learn(args.iterations)
        sync()
        elapsed = time.time() - t0
        learn_total = learn_s[0]  # before the sync count's extra iteration
        syncs = host_syncs(runner) if cuda else None
        breakdown = collection_breakdown(runner, env, cuda)
        iteration = iteration_split(runner, cuda)
        update_split = update_breakdown(runner.alg, lambda: learn_without_saves(runner, 1), cuda) if student else None
    steps = args.iterations * train_cfg.runner.num_steps_per_env * args.num_envs
    render = render_ms(env, sync) if student else None
    peak_gb = torch.cuda.max_memory_allocated() / 1e9 if cuda else None  # render included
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
        "gc_s_per_iteration": {name: gc_s[name] / args.iterations for name in ("collection", "update")},
        "bad_worlds_reset": int(env.bad_world_count),
        "host_syncs_per_iteration": None if syncs is None else sum(syncs.values()),
        "host_sync_sites": syncs,
        "collection_ms_per_step": breakdown,
        "iteration_ms": iteration,
        "update_ms_per_iteration": update_split,
        "render_ms_per_frame": render,
        "gpu_peak_memory_gb": peak_gb,
        "gpu_peak_memory_mb_per_env": None if peak_gb is None else 1e3 * peak_gb / args.num_envs,
        "train_cfg": runner_cfg(train_cfg),
        "commit": commit(),
        "command": command_line("bench_train.py", args),
    }
    print(json.dumps({k: v for k, v in result.items() if k != "train_cfg"}, indent=2))
    # the file names the task unless it is the kind's usual one (the teacher, the combined student)
    suffix = "" if args.task in ("go2_parkour_teacher", "go2_multiview") else f"_{args.task}"
    suffix += "" if args.num_mini_batches is None else f"_mb{args.num_mini_batches}"
    suffix += assignment_suffix(args)
    write_result("student" if student else "train", result, suffix)


def time_updates(alg, sync, phase: list) -> list:
    """Wraps the algorithm's update so that the seconds spent learning accumulate in the returned cell;
    collection time is the rest of each iteration. `phase[0]` says "update" while it runs."""
    spent = [0.0]
    update = alg.update

    def timed_update(*args, **kwargs):
        sync()
        t0 = time.time()
        phase[0] = "update"
        try:
            out = update(*args, **kwargs)
        finally:
            phase[0] = "collection"
        sync()
        spent[0] += time.time() - t0
        return out

    alg.update = timed_update
    return spent


@contextlib.contextmanager
def gc_pauses(phase: list):
    """Seconds the host spends in Python's garbage collector (gc.callbacks), summed by the phase (`phase[0]`)
    each collection starts in: a pause there delays every kernel the host has still to issue."""
    totals, started = Counter(), {}

    def callback(stage, info):
        if stage == "start":
            started["t"], started["phase"] = time.perf_counter(), phase[0]
        else:
            totals[started["phase"]] += time.perf_counter() - started["t"]

    gc.callbacks.append(callback)
    try:
        yield totals
    finally:
        gc.callbacks.remove(callback)


def learn_without_saves(runner, iterations: int) -> None:
    """runner.learn(iterations) with checkpoint saves stubbed: a save's copies to the host are not the step's."""
    save, runner.save = runner.save, lambda *args, **kwargs: None
    try:
        runner.learn(iterations)
    finally:
        runner.save = save


def host_syncs(runner) -> dict:
    """{"file:line": count} of the synchronising CUDA calls of one more iteration (torch's sync
    debug mode, which sees most but not all of them); a rollout step should make none."""
    torch.cuda.set_sync_debug_mode("warn")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            learn_without_saves(runner, 1)
    finally:
        torch.cuda.set_sync_debug_mode(0)
    sites = Counter(f"{os.path.relpath(w.filename)}:{w.lineno}" for w in caught
                    if "synchronizing" in str(w.message))
    return dict(sites.most_common())


COLLECTION_REGIONS = {  # region → (object, method) of one rollout step, in the order they run
    "policy": ("alg", "act"),
    "actions": ("env", "_apply_actions"),
    "physics": ("sim", "step"),
    "post_physics": ("env", "_post_physics"),
    "sensors": ("env", "_update_sensors"),
    "storage": ("alg", "process_env_step"),
}


def collection_breakdown(runner, env, cuda: bool) -> dict:
    """Milliseconds per rollout step of each region of COLLECTION_REGIONS, over the second of two more
    iterations (the first warms the wrappers up): `host`, the call's host time; on CUDA `gpu`, the
    time between events recorded on the stream around the call. `gpu_outside_regions` is the rest of
    the rollout's GPU span per step: the runner's own ops, and the GPU waiting for the host."""
    owners = {"alg": runner.alg, "env": env, "sim": env.sim}
    calls = timed_regions(COLLECTION_REGIONS, owners, lambda: learn_without_saves(runner, 2), cuda)
    n = runner.cfg["num_steps_per_env"]
    timed_calls = {name: c[n:] for name, c in calls.items()}  # each region runs once per rollout step
    out = {name: per_call_ms(c, n, cuda) for name, c in timed_calls.items()}
    if cuda:
        span = timed_calls["policy"][0][1].elapsed_time(timed_calls["storage"][-1][2])
        out["gpu_outside_regions"] = span / n - sum(v["gpu"] for v in out.values())
    return out


ITERATION_REGIONS = {  # region → (object, method) of an iteration after its rollout, in the order they run
    "returns": ("alg", "compute_returns"),
    "update": ("alg", "update"),
    "log": ("logger", "log"),
}


def iteration_split(runner, cuda: bool) -> dict:
    """Milliseconds of one more iteration (the runner's loop, saves aside, drained before and after): `wall`,
    and host and GPU time of each region of ITERATION_REGIONS; `rollout` is the wall time before them
    (the steps, as the iteration's first region starts once the last step is issued)."""
    owners = {"alg": runner.alg, "logger": runner.logger}
    wall = []

    def one_iteration():
        if cuda:
            torch.cuda.synchronize()
        t0 = time.perf_counter()
        learn_without_saves(runner, 1)
        if cuda:
            torch.cuda.synchronize()
        wall.append(time.perf_counter() - t0)

    calls = timed_regions(ITERATION_REGIONS, owners, one_iteration, cuda)
    out = {name: per_call_ms(c, 1, cuda) for name, c in calls.items()}
    out["wall"] = 1e3 * wall[0]
    clock = "gpu" if cuda else "host"
    out["rollout"] = out["wall"] - sum(out[name][clock] for name in ITERATION_REGIONS)
    return out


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
