"""Aggregate training throughput of trainings side by side on one card, from the stamped logs of
`tools/offline_gpu/gpu_side_by_side.sh`: does a second or third train.py process on the same GPU add env-steps/s?

Each log line starts with the wall time; each rsl-rl iteration block prints its process's "Total
steps". A process counts from its second iteration on (the first holds the CUDA-graph capture). The
run is cut into stretches at every start and end; a stretch in which every running process is past
its first iteration gives the summed env-steps/s of its processes (each process's step count is
interpolated between its iteration ends), beside the mean GPU utilisation nvidia-smi sampled in it.

    python benchmarks/side_by_side.py DIR [DIR ...] --card "NVIDIA H100 80GB HBM3"
    # DIR: where NAME.tar and gpu.tar of one call were unpacked; writes
    # results/benchmarks/side_by_side_<card>.json and prints the table
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import sys

import numpy as np

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "benchmarks")
TOTAL_STEPS = re.compile(r"Total steps:\s+(\d+)")
NUM_ENVS = re.compile(r"\[train\] rank 0/\d+: task \S+, (\d+) envs")


def read_log(path: str) -> dict:
    """The stamped log of one process: its first line's time, and (time, total steps) per iteration."""
    launched, num_envs, ends = None, None, []
    with open(path, errors="replace") as f:
        for line in f:
            stamp, _, text = line.partition(" ")
            try:
                t = float(stamp)
            except ValueError:
                continue
            launched = t if launched is None else launched
            if (m := NUM_ENVS.search(text)) is not None:
                num_envs = int(m.group(1))
            if (m := TOTAL_STEPS.search(text)) is not None:
                ends.append((t, int(m.group(1))))
    if len(ends) < 3:
        raise ValueError(f"{path}: {len(ends)} iterations logged, too few to time")
    times, steps = map(np.array, zip(*ends))
    return {"name": os.path.basename(path)[: -len(".log")], "launched": launched, "num_envs": num_envs,
            "times": times, "steps": steps}


def read_gpu(path: str) -> np.ndarray:
    """(time, utilisation %) rows from the stamped nvidia-smi samples."""
    rows = []
    with open(path) as f:
        for line in f:
            stamp, _, text = line.partition(" ")
            fields = [x.strip() for x in text.split(",")]
            if len(fields) >= 2 and fields[1].endswith("%"):
                rows.append((float(stamp), float(fields[1].rstrip(" %"))))
    return np.array(rows).reshape(-1, 2)


def stretches(procs: list[dict], gpu: np.ndarray) -> list[dict]:
    """Summed env-steps/s between consecutive starts and ends, where every running process is timed."""
    cuts = sorted({p["launched"] for p in procs} | {p["times"][-1] for p in procs})
    out = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        running = [p for p in procs if p["launched"] <= a and p["times"][-1] >= b]
        if not running:
            continue
        a = max([a] + [p["times"][1] for p in running])  # past each one's first iteration
        if b - a < 20.0:
            continue
        rates = {p["name"]: float(np.diff(np.interp([a, b], p["times"], p["steps"]))[0] / (b - a)) for p in running}
        in_stretch = (gpu[:, 0] >= a) & (gpu[:, 0] <= b)
        out.append({
            "processes": len(running),
            "models": sorted(rates),
            "seconds": round(b - a, 1),
            "env_steps_per_s": round(sum(rates.values())),
            "env_steps_per_s_each": {k: round(v) for k, v in sorted(rates.items())},
            "gpu_utilisation_pct": round(float(gpu[in_stretch, 1].mean()), 1) if in_stretch.any() else None,
        })
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dirs", nargs="+", help="folders each holding one call's NAME.log files and gpu.csv")
    p.add_argument("--card", required=True, help="the GPU's name, as nvidia-smi prints it")
    p.add_argument("--out", help="JSON path (default: results/benchmarks/side_by_side_<card>.json)")
    args = p.parse_args(argv)
    calls, num_envs = [], set()
    for d in args.dirs:
        logs = sorted(glob.glob(os.path.join(d, "*.log")))
        if not logs or not os.path.exists(os.path.join(d, "gpu.csv")):
            sys.exit(f"error: {d} holds no NAME.log with gpu.csv (unpack the call's tars there)")
        try:
            procs = [read_log(path) for path in logs]
        except ValueError as err:
            sys.exit(f"error: {err}")
        num_envs |= {p["num_envs"] for p in procs}
        calls.append({"dir": os.path.basename(os.path.normpath(d)),
                      "stretches": stretches(procs, read_gpu(os.path.join(d, "gpu.csv")))})
    by_n = {}
    for call in calls:
        for s in call["stretches"]:
            by_n.setdefault(s["processes"], []).append(s)
    summary = {}
    for n, group in sorted(by_n.items()):
        seconds = sum(s["seconds"] for s in group)
        summary[str(n)] = {"seconds": round(seconds, 1),
                           "env_steps_per_s": round(sum(s["env_steps_per_s"] * s["seconds"] for s in group) / seconds)}
    single = summary.get("1", {}).get("env_steps_per_s")
    for row in summary.values():
        row["vs_one"] = round(row["env_steps_per_s"] / single, 2) if single else None
    result = {"benchmark": "side_by_side_training", "device": args.card, "task": "go2_multiview",
              "num_envs_each": sorted(num_envs), "calls": calls, "by_processes": summary,
              "command": "python benchmarks/side_by_side.py " + " ".join(os.path.basename(os.path.normpath(d))
                                                                       for d in args.dirs) + f' --card "{args.card}"'}
    out = args.out or os.path.join(RESULTS, "side_by_side_" + args.card.replace(" ", "_") + ".json")
    with open(out, "w") as f:
        json.dump(result, f, indent=1)
    print(f"{'processes':>9} {'seconds':>8} {'env-steps/s':>12} {'vs one':>7}")
    for n, row in summary.items():
        print(f"{n:>9} {row['seconds']:>8.0f} {row['env_steps_per_s']:>12,} {row['vs_one'] or float('nan'):>7.2f}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
