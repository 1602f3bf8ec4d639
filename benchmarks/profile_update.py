"""Profile one training iteration's update: where its GPU time goes, kernel by kernel, and whether the
host or the card bounds it.

    python benchmarks/profile_update.py --device cuda:0 --num_envs 4096 [--task go2_parkour_teacher]

Builds the task and its runner as train.py does, runs `--warmup` iterations (graph capture), then one
more under the torch profiler with its update timed by part: the minibatch updates (each its rows' gathers
and its step; replayed CUDA graphs, or eager with `--set algorithm.cuda_graph=false`),
the ROA adaptation regression when that iteration runs it, and the rest. Each part has its host time and
its time on the stream. The kernels the update ran are summed by name (count and milliseconds) and by
kind (matrix products, elementwise, reductions, copies and gathers, optimiser, other).
"""

import argparse
import collections
import re
import sys
import time

import torch
import warp as wp
from torch.profiler import ProfilerActivity, profile

import legged_gym.envs  # noqa: F401
from legged_gym.utils.cli import default_device

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import (add_config_flags, assignment_suffix, command_line, commit, composed_configs,  # noqa: E402
                    device_name, per_call_ms, timed_regions, warmed_runner, write_result)

KINDS = (  # kernel name pattern → kind, the first match wins (templates name std::array, so whole words only)
    ("matmul", re.compile(r"gemm|cutlass|cublas|xmma|splitKreduce|implicit_gemm", re.I)),
    ("optimizer", re.compile(r"adam|multi_tensor_apply", re.I)),
    ("copy_gather", re.compile(r"memcpy|memset|index_elementwise|gather|scatter|copy_kernel|CatArray|fill_kernel|"
                               r"nchwToNhwc|nhwcToNchw", re.I)),
    ("reduction", re.compile(r"reduce_kernel|norm_kernel|softmax", re.I)),
    ("elementwise", re.compile(r"elementwise|unrolled|pointwise", re.I)),
)


def kind_of(name: str) -> str:
    return next((kind for kind, pattern in KINDS if pattern.search(name)), "other")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--warmup", type=int, default=4)
    p.add_argument("--teacher", help="student tasks: teacher run folder or model_N.pt")
    p.add_argument("--rows", type=int, default=30, help="kernels listed, the longest first")
    add_config_flags(p)
    args = p.parse_args()
    if args.device == "cpu":
        wp.set_device("cpu")
    env_cfg, train_cfg = composed_configs(args)
    cuda = args.device.startswith("cuda")
    if env_cfg.env.kind == "student":
        sys.exit(f"error: {args.task} trains by DAgger; bench_train.py times a student's update by part")
    with warmed_runner(args.task, env_cfg, train_cfg, args.device, args.teacher, args.warmup) as (_, runner):
        parts, kernels, update_s = profiled_update(runner, cuda)
    clock = "gpu" if cuda else "host"
    split = {name: per_call_ms(calls, 1, cuda) for name, calls in parts.items()}
    split["update_ms"] = 1e3 * update_s
    split["rest_ms"] = split["update_ms"] - sum(split[name][clock] or 0.0 for name in parts)
    split["minibatch_calls"] = len(parts["minibatches"])
    by_kind = collections.defaultdict(float)
    for name, (_, ms) in kernels.items():
        by_kind[kind_of(name)] += ms
    top = sorted(kernels.items(), key=lambda item: -item[1][1])[: args.rows]
    result = {
        "benchmark": "profile_update", "task": args.task, "device": device_name(args.device),
        "num_envs": args.num_envs, "cuda_graph": bool(train_cfg.algorithm.cuda_graph),
        "update_ms_by_part": split,
        "kernel_ms_total": sum(ms for _, ms in kernels.values()),
        "kernels_launched": sum(count for count, _ in kernels.values()),
        "kernel_ms_by_kind": dict(sorted(by_kind.items(), key=lambda item: -item[1])),
        "top_kernels": [{"name": name[:160], "count": count, "ms": ms} for name, (count, ms) in top],
        "commit": commit(), "command": command_line("profile_update.py", args),
    }
    print(f"update {split['update_ms']:.1f} ms: " + ", ".join(
        f"{name} {split[name][clock]:.1f} ms on the {clock} ({split[name]['host']:.1f} host)" for name in parts)
        + f"; kernels {result['kernel_ms_total']:.1f} ms in {result['kernels_launched']} launches")
    for kind, ms in result["kernel_ms_by_kind"].items():
        print(f"  {kind:12s} {ms:8.2f} ms")
    for row in result["top_kernels"]:
        print(f"  {row['ms']:8.2f} ms {row['count']:6d}×  {row['name'][:110]}")
    suffix = "" if args.task == "go2_parkour_teacher" else f"_{args.task}"
    suffix += assignment_suffix(args)
    write_result("profile_update", result, suffix)


def profiled_update(runner, cuda: bool):
    """One more iteration with its update profiled and timed by part: ({part: [(host s, start, end)]},
    {kernel: (count, ms)}, the update's seconds)."""
    alg = runner.alg
    graphed = getattr(alg, "_graphed", None) is not None
    regions = {"minibatches": ("alg", "_graphed" if graphed else "_update_stored_minibatch"),
               "adaptation": ("alg", "update_adaptation")}
    update, spent = alg.update, []
    profiler = profile(activities=[ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if cuda else []))

    def profiled():
        if cuda:
            torch.cuda.synchronize()
        profiler.start()
        t0 = time.perf_counter()
        out = update()
        if cuda:
            torch.cuda.synchronize()
        spent.append(time.perf_counter() - t0)
        profiler.stop()
        return out

    alg.update = profiled
    try:
        calls = timed_regions(regions, {"alg": alg}, lambda: runner.learn(1), cuda)
    finally:
        del alg.update
    kernels = {}
    for event in profiler.events():
        if event.device_type == torch.autograd.DeviceType.CUDA:
            count, ms = kernels.get(event.name, (0, 0.0))
            kernels[event.name] = (count + 1, ms + event.device_time_total / 1e3)
    return calls, kernels, spent[0]


if __name__ == "__main__":
    main()
