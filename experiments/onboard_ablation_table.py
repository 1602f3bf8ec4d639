"""Issue 42's table: each onboard-only variant's GPU cells (three runs of seed 1's tiles per protocol,
merged by `evaluate.py --merge` into results/onboard_ablation/gpu_runs/<variant>_<protocol>/) with
its TSR (mean, run SD, 95% tile-bootstrap interval, per run), its TSR per terrain and per gap
difficulty bin, and its training cost and last-10-iteration readings from the legs' TensorBoard events
(results/curves/ablation_legs/), so the comparison is read from committed files only.

    python experiments/onboard_ablation_table.py --out results/onboard_ablation/gpu_runs/ablation_table.json
"""

import argparse
import glob
import json
import os
import shlex
import sys

import numpy as np

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.eval.plots import chain_cost, read_scalars

RUNS = os.path.join(LEGGED_GYM_ROOT_DIR, "results", "onboard_ablation", "gpu_runs")
LEGS = os.path.join(LEGGED_GYM_ROOT_DIR, "results", "curves", "ablation_legs")
PROTOCOLS = ("paper", "reference")
PAPER_TSR = 61.02  # the paper's onboard-only baseline (its Table: "Comparison of vision configurations")
# variant → (what changed against (a), the card its legs trained on, its leg folders oldest first;
# (a)'s legs predate the committed events: its cost is in pretrained/README.md)
VARIANTS = {
    "shipped": ("(a) the model shipped until 819e061 (git checkout 819e061 -- pretrained/go2_multiview_ego)",
                "NVIDIA H100 80GB HBM3", ()),
    "bptt": ("(e) full-rollout BPTT (pretrained/go2_multiview_ego_bptt at 2ef5610)", "NVIDIA H200",
             ("Dec24_08-24-48_bptt", "Dec24_08-33-40_bptt2")),
    "initlvl": ("(f) the curriculum started over every level", "NVIDIA H200",
                ("Dec24_11-22-12_initlvl", "Dec24_13-02-08_initlvl2")),
    "freezephi": ("(g) the teacher's ROA history encoder kept frozen (pretrained/go2_multiview_ego at 5297243)",
                  "NVIDIA H200",
                  ("Dec24_13-05-47_freezephi", "Dec24_13-11-32_freezephi2")),
}


def cells(variant: str, protocol: str) -> dict:
    """The merged cell's TSR readings (the row of its comparison.json), its z against the paper's figure
    (the tile bootstrap's standard error) and the card it ran on."""
    with open(os.path.join(RUNS, f"{variant}_{protocol}", "comparison.json")) as f:
        result = json.load(f)
    row = result["rows"][0]
    summary = row["summary"]
    tsr = summary["overall"]["TSR"]
    return {"card": result["header"]["card"], "tsr": {k: tsr[k] for k in ("mean", "run_sd", "ci95", "per_run")},
            "z_paper": row["versus_paper"]["TSR"]["z"],
            "episodes": summary["overall"]["num_episodes"],
            "per_terrain": {t: s["TSR"]["mean"] for t, s in summary["per_terrain"].items()},
            "gap_by_difficulty": summary["per_difficulty"]["gap"]}


def training(legs: tuple) -> dict | None:
    """The cost and last readings of a variant's legs (legged_gym.eval.plots.chain_cost); None where
    its events are not committed."""
    if not legs:
        return None
    folders = [os.path.join(LEGS, leg) for leg in legs]
    for folder in folders:
        if not glob.glob(os.path.join(folder, "events.*")):
            raise SystemExit(f"error: no TensorBoard events in {folder}")
    return chain_cost(folders, read_scalars(folders))


def markdown(table: dict) -> str:
    lines = ["| variant | " + " | ".join(f"`{p}` TSR: mean ± run SD [95%] (runs), z" for p in PROTOCOLS)
             + " | per terrain, `reference` | GPU cost |", "|---|---|---|---|---|"]
    for row in table["variants"].values():
        tsrs = []
        for p in PROTOCOLS:
            t = row[p]["tsr"]
            runs = ", ".join(f"{v:.1f}" for v in t["per_run"])
            tsrs.append(f"**{t['mean']:.1f} ± {t['run_sd']:.1f}** [{t['ci95'][0]:.1f}, {t['ci95'][1]:.1f}] ({runs}), "
                        f"z {row[p]['z_paper']:+.2f}")
        terrain = ", ".join(f"{k} {v:.1f}" for k, v in row["reference"]["per_terrain"].items())
        cost = row["training"]
        cost = (f"{cost['gpu_minutes']:.1f} min, {cost['env_steps_per_s'] / 1e3:.0f}k env-steps/s ({row['card']})"
                if cost else "pretrained/README.md")
        lines.append(f"| {row['label']} | " + " | ".join(tsrs) + f" | {terrain} | {cost} |")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="JSON file to write (a .md beside it)")
    args = p.parse_args(argv)
    table = {"command": shlex.join(["python", "experiments/onboard_ablation_table.py", *(argv or sys.argv[1:])]),
             "paper_tsr": PAPER_TSR, "variants": {}}
    for name, (label, card, legs) in VARIANTS.items():
        row = {"label": label, "card": card, "training": training(legs)}
        row.update({p: cells(name, p) for p in PROTOCOLS})
        table["variants"][name] = row
    shipped = table["variants"]["shipped"]
    for row in table["variants"].values():
        row["versus_shipped"] = {p: float(np.subtract(row[p]["tsr"]["per_run"], shipped[p]["tsr"]["per_run"]).mean())
                                 for p in PROTOCOLS}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(table, f, indent=2)
    text = markdown(table)
    with open(os.path.splitext(args.out)[0] + ".md", "w") as f:
        f.write(f"# Onboard-only variants, GPU cells\n\n`{table['command']}`\n\n{text}\n")
    print(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
