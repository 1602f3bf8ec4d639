"""Ratios of this tree's throughput to a baseline tree's, from benchmarks/compare_throughput.sh's runs.

    python benchmarks/compare_throughput.py results/benchmarks/compare/<commit> [--tolerance 0.03]

Each benchmark's figure is the mean over the rounds of each tree; the ratio is this tree's over the
baseline's, the spread the largest relative gap between two rounds of one tree (the noise the
ratio must be read against). The result goes to compare_throughput_<card>.json in the folder. Rounds
of one tree must name one commit and one card (a folder per compared commit keeps them apart), both
trees the same card, and a round's file must be a benchmark's JSON; else one line and exit 2. Exit 1
when a ratio is below 1 - tolerance.
"""

import argparse
import glob
import json
import os
import sys

FIGURES = {"sim_physics_only": ("env_steps_per_s",),
           "train_teacher_ppo": ("env_steps_per_s", "collection_env_steps_per_s"),
           "train_student_dagger": ("env_steps_per_s", "collection_env_steps_per_s")}


def read_rounds(folder: str, tree: str) -> dict:
    """{(benchmark, figure): [value per round]} of one tree's runs, and the commit and card they name."""
    values, named = {}, set()
    for path in sorted(glob.glob(os.path.join(folder, f"{tree}_*", "*.json"))):
        try:
            with open(path) as f:
                result = json.load(f)
            for figure in FIGURES.get(result["benchmark"], ()):
                values.setdefault((result["benchmark"], figure), []).append(float(result[figure]))
            named.add((result["commit"], result["device"]))
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise SystemExit(f"error: {path} is not a benchmark's result ({type(err).__name__}: {err})") from None
    if len(named) > 1:
        raise SystemExit(f"error: the {tree} rounds under {folder} name several commits or cards: "
                         f"{', '.join(sorted(' on '.join(n) for n in named))}")
    commit, device = next(iter(named), (None, None))
    return {"values": values, "commit": commit, "device": device}


def mean(xs):
    return sum(xs) / len(xs)


def compare(folder: str, tolerance: float) -> dict:
    base, head = read_rounds(folder, "base"), read_rounds(folder, "head")
    if not base["values"] or not head["values"]:
        raise SystemExit(f"error: no benchmark results for both trees under {folder}")
    if base["device"] != head["device"]:
        raise SystemExit(f"error: the baseline ran on {base['device']} and this tree on {head['device']}: "
                         "compare rounds of one card")
    rows = []
    for key in sorted(base["values"].keys() & head["values"].keys()):
        b, h = base["values"][key], head["values"][key]
        if min(b + h) <= 0:
            raise SystemExit(f"error: {key[0]}'s {key[1]} is not a positive rate in every round: {b} and {h}")
        spread = max((max(v) - min(v)) / mean(v) for v in (b, h))
        rows.append({"benchmark": key[0], "figure": key[1], "baseline": mean(b), "this": mean(h),
                     "ratio": mean(h) / mean(b), "round_spread": spread, "rounds": [len(b), len(h)],
                     "within_tolerance": mean(h) / mean(b) >= 1 - tolerance})
    return {"device": head["device"], "baseline_commit": base["commit"], "commit": head["commit"],
            "tolerance": tolerance, "rows": rows, "all_within": all(r["within_tolerance"] for r in rows)}


def tolerance_arg(text: str) -> float:
    value = float(text)
    if not 0.0 <= value < 1.0:  # NaN too
        raise argparse.ArgumentTypeError(f"a shortfall in [0, 1), got {text}")
    return value


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder")
    p.add_argument("--tolerance", type=tolerance_arg, default=0.03, help="the ratio's allowed shortfall, in [0, 1)")
    args = p.parse_args()
    result = compare(args.folder, args.tolerance)
    print(f"{result['device']}: {result['commit']} against {result['baseline_commit']}")
    for r in result["rows"]:
        print(f"  {r['benchmark']:22s} {r['figure']:28s} {r['baseline']:12,.0f} -> {r['this']:12,.0f}  "
              f"x{r['ratio']:.3f}  (rounds differ by up to {100 * r['round_spread']:.1f}%)")
    path = os.path.join(args.folder, f"compare_throughput_{result['device'].replace(' ', '_')}.json")
    with open(path, "w") as f:
        json.dump(result, f, indent=2)
    print(path)
    sys.exit(0 if result["all_within"] else 1)


if __name__ == "__main__":
    main()
