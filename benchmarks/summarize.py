"""Markdown summary of the benchmark JSON of one card: each figure beside the physics-only ceiling.

The ceiling is the fastest physics-only run (per-world terrain, actuator control law) of the same
card and env count; figures with no such run are shared against the card's fastest physics run.

    python benchmarks/summarize.py --device "NVIDIA H200"      # writes results/summary_NVIDIA_H200.md
"""

import argparse
import glob
import json
import os

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def load(device: str) -> list[dict]:
    runs = []
    for path in sorted(glob.glob(os.path.join(RESULTS, "*.json"))):
        with open(path) as f:
            run = json.load(f)
        if run.get("device") == device:
            run["file"] = os.path.basename(path)
            runs.append(run)
    return runs


def is_ceiling(run: dict) -> bool:
    return (run["benchmark"] == "sim_physics_only" and run.get("layout") == "per_world"
            and run.get("control") == "actuator")


def label(run: dict) -> str:
    if run["benchmark"] == "sim_physics_only":
        return f"physics only ({run['layout']} terrain, {run['control']} PD)"
    if run["benchmark"] == "profile_step":
        return f"{run['task']} step under the profiler ({run['torch_ops_per_step']:.0f} torch ops)"
    if run["benchmark"] == "check_cuda_graph":
        return (f"teacher update alone, CUDA graphs ({run['speedup']:.1f}× the eager update, "
                f"{'same' if run['agree'] else 'DIFFERENT'} numbers)")
    return {"train_teacher_ppo": "teacher PPO", "train_student_dagger": "student DAgger, 2 cameras"}.get(
        run["benchmark"], run["benchmark"])


def table(runs: list[dict]) -> str:
    ceilings = {r["num_envs"]: r["env_steps_per_s"] for r in runs if is_ceiling(r)}
    best = max(ceilings.values(), default=None)
    rows = ["| run | envs | env-steps/s | collection env-steps/s | share of physics ceiling | render ms/frame "
            "| GPU MB/env | file |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted(runs, key=lambda r: (r["benchmark"], r["num_envs"], r["file"])):
        ceiling = ceilings.get(r["num_envs"], best)
        share = f"{r['env_steps_per_s'] / ceiling:.0%}" if ceiling else "–"
        rows.append("| " + " | ".join([
            label(r), str(r["num_envs"]), f"{r['env_steps_per_s']:,.0f}",
            fmt(r.get("collection_env_steps_per_s"), "{:,.0f}"), share,
            fmt(r.get("render_ms_per_frame"), "{:.1f}"), fmt(r.get("gpu_peak_memory_mb_per_env"), "{:.2f}"),
            f"`{r['file']}`"]) + " |")
    return "\n".join(rows)


def fmt(value, pattern: str) -> str:
    return "–" if value is None else pattern.format(value)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", required=True, help='the card as torch names it, e.g. "NVIDIA H200", or cpu')
    args = p.parse_args()
    runs = load(args.device)
    if not runs:
        raise SystemExit(f"no benchmark JSON for device {args.device!r} in {RESULTS}")
    commits = sorted({r.get("commit", "?") for r in runs})
    text = (f"# Benchmarks on {args.device}\n\nCommits: {', '.join(commits)}. "
            "Each JSON holds the command that produced it.\n\n" + table(runs) + "\n")
    path = os.path.join(RESULTS, f"summary_{args.device.replace(' ', '_')}.md")
    with open(path, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
