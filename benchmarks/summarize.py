"""Markdown summary of the benchmark JSON of one card: each figure beside the physics-only ceiling.

The ceiling is the fastest physics-only run (per-world terrain, actuator control law) of the same
card and env count; figures with no such run are shared against the card's fastest physics run.
Below the table, each throughput target of the performance issue is marked met or missed, and
every training run is broken into physics, the rest of the env step and learning (what bounds it),
with the env step's torch ops by phase from each task's `profile_step` run (this card's, else the
CPU's: the count does not depend on the device).

    python benchmarks/summarize.py --device "NVIDIA H200"      # writes results/summary_NVIDIA_H200.md
"""

import argparse
import glob
import json
import os

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "benchmarks")


def load(device: str) -> list[dict]:
    runs = []
    for path in sorted(glob.glob(os.path.join(RESULTS, "*.json"))):
        with open(path) as f:
            run = json.load(f)
        # a run with no env count and env-steps figure (the update alone, side-by-side trainings) is no row here
        if run.get("device") == device and "num_envs" in run and "env_steps_per_s" in run:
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
    if run["benchmark"] == "check_env_graph":
        return (f"{run['task']} env step, post-physics as a CUDA graph ({run['speedup']:.2f}× the eager step, "
                f"{'same' if run['agree'] else 'DIFFERENT'} numbers)")
    if run["benchmark"] == "train_student_dagger":
        cfg = run.get("train_cfg", {})
        groups = cfg.get("algorithm", {}).get("num_mini_batches", 1)
        cameras = {"both": "2 cameras", "ego": "onboard camera", "exo": "remote camera"}[
            cfg.get("student", {}).get("cameras", "both")]
        plural = "s" if groups > 1 else ""
        return f"student DAgger ({run.get('task', 'go2_multiview')}), {cameras}, {groups} env group{plural}"
    return {"train_teacher_ppo": "teacher PPO"}.get(run["benchmark"], run["benchmark"])


def table(runs: list[dict], ceilings: dict) -> str:
    best = max(ceilings.values(), default=None)
    rows = ["| run | envs | env-steps/s | collection env-steps/s | share of physics ceiling | render ms/frame "
            "| GPU MB/env | commit | file |", "|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(runs, key=lambda r: (r["benchmark"], r["num_envs"], r["file"])):
        ceiling = ceilings.get(r["num_envs"], best)
        # (the update check's rate is the learning phase's alone: no share of an env-step ceiling)
        share = f"{r['env_steps_per_s'] / ceiling:.0%}" if ceiling and r["benchmark"] != "check_cuda_graph" else "–"
        rows.append("| " + " | ".join([
            label(r), str(r["num_envs"]), f"{r['env_steps_per_s']:,.0f}",
            fmt(r.get("collection_env_steps_per_s"), "{:,.0f}"), share,
            fmt(r.get("render_ms_per_frame"), "{:.1f}"), fmt(r.get("gpu_peak_memory_mb_per_env"), "{:.2f}"),
            r.get("commit", "–"), f"`{r['file']}`"]) + " |")
    return "\n".join(rows)


# (benchmark, num_envs at least, env-steps/s at least, share of the ceiling at least)
TARGETS = {
    "sim_physics_only": (4096, 750_000, None),
    "train_teacher_ppo": (4096, 300_000, 0.5),
    "train_student_dagger": (4096, 100_000, None),
}


def targets(runs: list[dict], ceilings: dict) -> str:
    """One line per target: the best qualifying run of this card (training configs only: no run
    whose command overrides them), met or missed."""
    lines = []
    for benchmark, (min_envs, min_rate, min_share) in TARGETS.items():
        candidates = [r for r in runs if r["benchmark"] == benchmark and r["num_envs"] >= min_envs
                      and (benchmark != "sim_physics_only" or is_ceiling(r))
                      and "--num_mini_batches" not in r.get("command", "")]
        if not candidates:
            lines.append(f"- {benchmark}: no run at ≥ {min_envs} envs on this card")
            continue
        best = max(candidates, key=lambda r: r["env_steps_per_s"])
        rate = best["env_steps_per_s"]
        text = f"- {label(best)}, {best['num_envs']} envs: {rate:,.0f} env-steps/s, target ≥ {min_rate:,}: " + (
            "met" if rate >= min_rate else "**missed**")
        ceiling = ceilings.get(best["num_envs"])
        if min_share is not None and ceiling:
            text += f"; {rate / ceiling:.0%} of the physics ceiling, target ≥ {min_share:.0%}: " + (
                "met" if rate >= min_share * ceiling else "**missed**")
            if rate < min_share * ceiling and best.get("collection_env_steps_per_s"):
                text += f" ({iteration_split(best, ceiling)})"
        lines.append(text)
    return "\n".join(lines)


def iteration_split(run: dict, ceiling: float) -> str:
    """Where a training iteration's time goes, per control step: physics at the ceiling's rate, the rest of
    collection, the learning phase."""
    step = 1e3 * run["seconds_per_iteration"] / run["train_cfg"]["num_steps_per_env"]
    physics = 1e3 * run["num_envs"] / ceiling
    collection = 1e3 * run["num_envs"] / run["collection_env_steps_per_s"]
    parts = {"physics": physics, "the rest of collection": collection - physics, "learning": step - collection}
    shares = ", ".join(f"{name} {ms:.2f} ms ({ms / step:.0%})" for name, ms in parts.items())
    return f"per control step of the {run['num_envs']} envs: " + shares


def bounds(runs: list[dict], ceilings: dict) -> str:
    """Per training run: ms per control step of physics (the ceiling's rate at that env count) and of
    everything else in collection, and the learning phase's share of the iteration."""
    rows = ["| run | envs | physics ms/step | rest of collection ms/step | learning s/iteration | learning share |",
            "|---|---|---|---|---|---|"]
    for r in sorted(runs, key=lambda r: (r["benchmark"], r["num_envs"])):
        if not r["benchmark"].startswith("train_") or not r.get("collection_env_steps_per_s"):
            continue
        ceiling = ceilings.get(r["num_envs"])
        physics = 1e3 * r["num_envs"] / ceiling if ceiling else None
        collection = 1e3 * r["num_envs"] / r["collection_env_steps_per_s"]
        rest = None if physics is None else collection - physics
        learn = r.get("learn_seconds_per_iteration")
        share = None if learn is None else learn / r["seconds_per_iteration"]
        rows.append(f"| {label(r)} | {r['num_envs']} | {fmt(physics, '{:.2f}')} | {fmt(rest, '{:.2f}')} | "
                    f"{fmt(learn, '{:.3f}')} | {fmt(share, '{:.0%}')} |")
    return "\n".join(rows) if len(rows) > 2 else ""


def collection_split(runs: list[dict]) -> str:
    """Per training run with a `collection_ms_per_step` breakdown: GPU (host) ms per rollout step by region."""
    runs = [r for r in runs if r.get("collection_ms_per_step")]
    if not runs:
        return ""
    regions = list(runs[0]["collection_ms_per_step"])
    rows = ["| run | envs | " + " | ".join(regions) + " |", "|---|---|" + "---|" * len(regions)]
    for r in sorted(runs, key=lambda r: (r["benchmark"], r["num_envs"])):
        cells = []
        for name in regions:
            v = r["collection_ms_per_step"].get(name, {})
            v = v if isinstance(v, dict) else {"gpu": v, "host": None}
            cells.append(fmt(v.get("gpu"), "{:.2f}") + (f" ({v['host']:.2f})" if v.get("host") is not None else ""))
        rows.append(f"| {label(r)} | {r['num_envs']} | " + " | ".join(cells) + " |")
    return ("GPU ms per rollout step by region (host ms of the call in brackets); `gpu_outside_regions` is the "
            "rest of the step's GPU span: the runner's own ops and the GPU waiting for the host. Where the GPU "
            "bounds the step, the host runs ahead until CUDA's launch queue is full and then waits inside "
            "whichever call launches next (mostly the policy's many small kernels): a host time above the GPU "
            "time is then that wait, not host work.\n\n" + "\n".join(rows))


def env_step_split(runs: list[dict], ceilings: dict) -> str:
    """Per check_env_graph run: ms per control step of physics and of the post-physics step, replayed and eager."""
    lines = []
    for r in runs:
        ceiling = ceilings.get(r["num_envs"])
        if r["benchmark"] != "check_env_graph" or not ceiling:
            continue
        physics = 1e3 * r["num_envs"] / ceiling
        graphed, eager = (1e3 * r["num_envs"] / r[k] - physics for k in ("env_steps_per_s", "env_steps_per_s_eager"))
        lines.append(f"- {r['task']}, {r['num_envs']} envs: physics {physics:.2f} ms per env step, the post-physics "
                     f"step {graphed:.2f} ms as a graph ({eager:.2f} ms eager; `{r['file']}`, commit {r['commit']})")
    return "\n".join(lines)


def op_profile(device: str) -> str:
    """The env step's torch ops by phase, per task: this card's profile_step runs, else the CPU's."""
    for card in (device, "cpu"):
        latest = {(r["task"], r.get("graph_env_step", False)): r
                  for r in load(card) if r["benchmark"] == "profile_step"}
        if latest:
            return "\n".join(
                f"- {task}{', post-physics step as a CUDA graph' if graphed else ''}: "
                f"{p['torch_ops_per_step']:.0f} torch ops per env step ("
                + ", ".join(f"{k} {v:.0f}" for k, v in p["torch_ops_per_step_by_phase"].items())
                + ") issued by the host, a CUDA graph replay counting as none "
                + f"(`{p['file']}`, commit {p.get('commit', '?')})"
                for (task, graphed), p in sorted(latest.items()))
    return ""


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
    ceilings = {r["num_envs"]: r["env_steps_per_s"] for r in runs if is_ceiling(r)}  # num_envs → ceiling
    text = (f"# Benchmarks on {args.device}\n\nCommits: {', '.join(commits)}. "
            "Each JSON holds the command that produced it.\n\n" + table(runs, ceilings) + "\n")
    if args.device != "cpu":
        text += "\n## Targets\n\n" + targets(runs, ceilings) + "\n"
        breakdown = bounds(runs, ceilings)
        if breakdown:
            text += ("\n## What bounds training\n\nPhysics at the ceiling's rate for the same env count; the "
                     "rest of collection is the env's torch step, the policy and the rollout storage.\n\n"
                     + breakdown + "\n\n"
                     + "\n\n".join(filter(None, [collection_split(runs), env_step_split(runs, ceilings),
                                                   op_profile(args.device)])) + "\n")
    path = os.path.join(RESULTS, f"summary_{args.device.replace(' ', '_')}.md")
    with open(path, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
