"""What every benchmark records: the card, the commit, where results go."""

import json
import os
import subprocess
import time

import torch

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "benchmarks")


def commit() -> str:
    """The checkout's short hash; `$BENCH_COMMIT` names it where the tree travels without .git."""
    if os.environ.get("BENCH_COMMIT"):
        return os.environ["BENCH_COMMIT"]
    try:
        return subprocess.check_output(["git", "rev-parse", "--short", "HEAD"], text=True,
                                       cwd=os.path.dirname(RESULTS)).strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def device_name(device: str) -> str:
    return torch.cuda.get_device_name(torch.device(device)) if device.startswith("cuda") else "cpu"


def command_line(script: str, args) -> str:
    """The command that reproduces a run: `python benchmarks/<script>` with every flag that has a value."""
    flags = " ".join(f"--{k}" if v is True else f"--{k} {v}" for k, v in vars(args).items()
                     if v is not None and v is not False and v != "")
    return f"python benchmarks/{script} {flags}"


def write_result(prefix: str, result: dict, suffix: str = "") -> str:
    """results/benchmarks/<prefix>_<card>_<num_envs><suffix>.json"""
    os.makedirs(RESULTS, exist_ok=True)
    card = result["device"].replace(" ", "_")
    path = os.path.join(RESULTS, f"{prefix}_{card}_{result['num_envs']}{suffix}.json")
    with open(path, "w") as f:
        json.dump(result, f, indent=2, default=str)
    return path


def max_gap(a: torch.Tensor, b: torch.Tensor) -> float:
    """max |a − b| over elements, equal values (infs and NaNs included) counting 0 and a NaN facing
    anything else inf, so that a non-finite mismatch is never hidden."""
    if a.numel() == 0:
        return 0.0
    a, b = a.double(), b.double()
    same = (a == b) | (a.isnan() & b.isnan())
    return float(torch.where(same, 0.0, (a - b).abs().nan_to_num(nan=float("inf"), posinf=float("inf"))).max())


def timed(fn) -> tuple:
    """(fn(), seconds) with the GPU drained before and after, so the time is the work's own."""
    torch.cuda.synchronize()
    t0 = time.time()
    out = fn()
    torch.cuda.synchronize()
    return out, time.time() - t0
