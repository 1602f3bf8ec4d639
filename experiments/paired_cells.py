"""Issue 43's paired readings across committed results: a cell of one table or grid against a cell of
another, on the same tiles (seed 1) and env seeds (runs 0-2), one tile bootstrap serving both
(metrics.paired_difference), so the tiles' shared difficulty cancels out of the difference. Rows of
one table are paired by `evaluate.py` itself; this pairs what no single table holds: a second training
against the first (the training draw) and one R_s^t model against another at the same R_s^e (the
R_s^t = 0.3 m model, which the paper names the best trade-off, against each other).

    python experiments/paired_cells.py --out results/released_laws/paired_cells.json   # and .md beside it
"""

import argparse
import json
import os
import shlex
import sys

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.eval.metrics import paired_difference

RESULTS = os.path.join("results", "released_laws")
METRICS = ("TSR", "MXD")
GRID_RADII = (0.1, 0.2, 0.3, 0.4, 0.5)


def _table(protocol: str) -> str:
    return os.path.join(RESULTS, f"table_{protocol}", "comparison.json")


def _draw(model: str, protocol: str) -> str:
    return os.path.join(RESULTS, "training_draw", f"{model}_{protocol}", "comparison.json")


def _cpu(folder: str) -> str:
    return os.path.join(RESULTS, folder, "comparison.json")


# The CPU's cells of the onboard-only trainings (a CPU cell does not pair with a card's), per protocol:
# (the 100-ms first training, the 20-ms first, the 100-ms second, the 20-ms second).
CPU_DRAWS = {protocol: (f"one_camera_{protocol}_cpu", f"onboard_cpu/ego20ms_{protocol}",
                        f"onboard_cpu/ego100ms_s2_{protocol}", f"onboard_cpu/ego20ms_s2_{protocol}")
             for protocol in ("reference", "released")}


GRID = os.path.join(RESULTS, "rs_grid_reference", "rs_grid.json")


def reading_pairs() -> list:
    """(name, (file, cell), (file, cell)): a − b. A table's cell is a row key, a grid's "R_s^t/R_s^e"."""
    pairs = []
    for protocol in ("reference", "released"):
        table = (_table(protocol), "baseline")  # the shipped onboard-only model: 100 ms, first training
        ego100, ego20 = (_draw("ego100ms_s2", protocol), "baseline"), (_draw("ego20ms_s2", protocol), "baseline")
        pairs += [(f"{protocol}: onboard 100 ms, second training against the first", ego100, table),
                  (f"{protocol}: onboard 20 ms, second training, against 100 ms, first", ego20, table),
                  (f"{protocol}: onboard, second trainings, 20 ms against 100 ms", ego20, ego100)]
    for protocol, folders in CPU_DRAWS.items():
        first100, first20, second100, second20 = ((_cpu(folder), "baseline") for folder in folders)
        pairs += [(f"{protocol}, CPU: onboard 100 ms, second training against the first", second100, first100),
                  (f"{protocol}, CPU: onboard 20 ms, second training against the first", second20, first20),
                  (f"{protocol}, CPU: onboard, second trainings, 20 ms against 100 ms", second20, second100),
                  (f"{protocol}, CPU: onboard, first trainings, 20 ms against 100 ms", first20, first100)]
    for rs_eval in GRID_RADII:
        pairs.append((f"grid: R_s^t 0.3 against 0.0 at R_s^e {rs_eval}", (GRID, f"0.3/{rs_eval}"),
                      (GRID, f"0.0/{rs_eval}")))
    for rs_train in (0.1, 0.2, 0.4, 0.5):
        for rs_eval in (0.0, *GRID_RADII):
            pairs.append((f"grid: R_s^t {rs_train} against 0.3 at R_s^e {rs_eval}",
                          (GRID, f"{rs_train}/{rs_eval}"), (GRID, f"0.3/{rs_eval}")))
    return pairs


def cell_summary(path: str, cell: str) -> dict:
    """The summary of a table row (its key) or of a grid cell ("R_s^t/R_s^e") in a committed result."""
    try:
        with open(os.path.join(LEGGED_GYM_ROOT_DIR, path)) as f:
            result = json.load(f)
    except (OSError, ValueError) as e:
        raise SystemExit(f"error: cannot read the result {path}: {e}") from None
    if "cells" in result:
        rs_train, rs_eval = (float(x) for x in cell.split("/"))
        found = [c["summary"] for c in result["cells"] if (c["rs_train"], c["rs_eval"]) == (rs_train, rs_eval)]
    else:
        found = [row["summary"] for row in result["rows"] if row["key"] == cell and row["summary"]]
    if len(found) != 1:
        raise SystemExit(f"error: {path} holds no cell {cell!r}")
    return found[0]


def verdict(ci95) -> str:
    """above / below: the whole 95% interval on one side of 0; open: it straddles 0."""
    if ci95 is None:
        return "none"
    return "above" if ci95[0] > 0 else "below" if ci95[1] < 0 else "open"


def pair_reading(a: dict, b: dict) -> dict:
    paired = paired_difference(a, b, METRICS)
    if paired is None:
        raise SystemExit("error: the two cells did not run on the same tiles")
    out = {}
    for name in METRICS:
        runs_a, runs_b = a["overall"][name]["per_run"], b["overall"][name]["per_run"]
        out[name] = {**paired[name], "verdict": verdict(paired[name]["ci95"]),
                     "a": a["overall"][name]["mean"], "b": b["overall"][name]["mean"],
                     "per_run": [x - y for x, y in zip(runs_a, runs_b)] if len(runs_a) == len(runs_b) else None}
    return out


def markdown(readings: list, command: str) -> str:
    lines = ["# Paired readings across results (issue 43)", "", f"- command: {command}",
             "- a − b on the same tiles and env seeds; 95% paired tile-bootstrap interval; per run: run k of a"
             " minus run k of b", "",
             "| a − b | TSR a / b | TSR Δ [95%] | per run | verdict | MXD Δ [95%] |", "|---|---|---|---|---|---|"]
    for r in readings:
        t, m = r["TSR"], r["MXD"]
        runs = ", ".join(f"{x:+.1f}" for x in t["per_run"]) if t["per_run"] else "—"
        lines.append(f"| {r['name']} | {t['a']:.1f} / {t['b']:.1f} | {t['delta']:+.1f} [{t['ci95'][0]:+.1f}, "
                     f"{t['ci95'][1]:+.1f}] | {runs} | {t['verdict']} | {m['delta']:+.2f} [{m['ci95'][0]:+.2f}, "
                     f"{m['ci95'][1]:+.2f}] |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="JSON to write (the Markdown goes beside it)")
    args = p.parse_args(argv)
    if not args.out.endswith(".json"):
        p.error(f"--out: a .json path (the Markdown goes beside it), got {args.out!r}")
    command = "python experiments/paired_cells.py " + shlex.join(argv if argv is not None else sys.argv[1:])
    readings = []
    for name, (path_a, cell_a), (path_b, cell_b) in reading_pairs():
        reading = pair_reading(cell_summary(path_a, cell_a), cell_summary(path_b, cell_b))
        readings.append({"name": name, "a": f"{path_a}:{cell_a}", "b": f"{path_b}:{cell_b}", **reading})
    try:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            json.dump({"command": command, "pairs": readings}, f, indent=1)
        with open(os.path.splitext(args.out)[0] + ".md", "w") as f:
            f.write(markdown(readings, command))
    except OSError as e:
        raise SystemExit(f"error: cannot write {args.out}: {e}") from None
    print(markdown(readings, command))


if __name__ == "__main__":
    main()
