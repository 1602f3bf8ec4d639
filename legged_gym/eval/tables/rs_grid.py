"""The R_s cross-evaluation grid: models trained at R_s^t (rows) evaluated at R_s^e (columns), each cell
against its model's R_s^e = 0 cell, and the paper's claims about the grid cell by cell."""

import os

from legged_gym.eval.metrics import paired_difference
from legged_gym.eval.tables.core import (MISSING, check_header, check_summary, entry_fault, finite, md_grid,
                                         md_header, merge_results, write_csv, write_json)

R_S_VALUES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)  # m; rows R_s^t (training), columns R_s^e (evaluation)
GRID_METRICS = ("TSR", "MXD")


def _rs_key(x: float) -> float:
    return round(float(x), 3)


# ci_*: the cell's 95% tile-bootstrap interval; run_sd: the run-to-run SD of its mean (two runs or more)
GRID_STATS = ("mean", "std", "ci_low", "ci_high", "run_sd")
PAIRED_STATS = ("delta", "ci_low", "ci_high")  # a cell against its model's R_s^e = 0 cell


def _by_cell(results: dict) -> dict:
    """results keyed by (R_s^t, R_s^e) rounded, so that 0.30000000000000004 finds the 0.3 cell."""
    return {(_rs_key(t), _rs_key(e)): s for (t, e), s in results.items()}


def grid_results(grid: dict) -> dict:
    """(R_s^t, R_s^e) → summary of a parsed rs_grid.json (its per-cell summaries)."""
    return {(c["rs_train"], c["rs_eval"]): c["summary"] for c in grid["cells"]}


def check_grid(grid: dict) -> None:
    """ValueError naming the first cell of a parsed rs_grid.json that is no cell of evaluate.py's grid: a JSON
    object with R_s^t and R_s^e among R_S_VALUES (another radius would be dropped unseen) and a summary
    (core.check_summary). A grid written before its cells were kept has none to check."""
    if "cells" not in grid:
        return
    if not isinstance(grid["cells"], list):
        raise ValueError(f"cells is a {type(grid['cells']).__name__}, not a list of cells")
    radii = [_rs_key(r) for r in R_S_VALUES]
    for i, cell in enumerate(grid["cells"]):
        missing = entry_fault(cell, ("rs_train", "rs_eval", "summary"))
        if missing:
            raise ValueError(f"cells[{i}] is not a cell of evaluate.py ({missing})")
        for key in ("rs_train", "rs_eval"):
            value = cell[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or _rs_key(value) not in radii:
                raise ValueError(f"cells[{i}].{key} is {value!r}, not one of the grid's radii {list(R_S_VALUES)}")
        check_summary(f"cells[{i}].summary", cell["summary"])


def rs_grid(results: dict) -> dict:
    """results maps (R_s^t, R_s^e) → summarize() dict; returns {metric: {stat: 6×6}} for GRID_STATS
    as nested lists (rows R_s^t, columns R_s^e, in R_S_VALUES order), NaN where not evaluated."""
    by_key = _by_cell(results)

    def stat(metric, stat_name, t, e):
        summary = by_key.get((_rs_key(t), _rs_key(e)))
        if summary is None:
            return float("nan")
        value = summary["overall"][metric]
        if stat_name.startswith("ci_"):
            interval = value.get("ci95")
            return float("nan") if interval is None else interval[stat_name == "ci_high"]
        return value.get(stat_name, float("nan"))

    return {metric: {s: [[stat(metric, s, t, e) for e in R_S_VALUES] for t in R_S_VALUES] for s in GRID_STATS}
            for metric in GRID_METRICS}


def rs_paired(results: dict) -> dict:
    """{metric: {stat: 6×6}} for PAIRED_STATS: each cell minus the R_s^e = 0 cell of the same model (its row),
    a paired bootstrap over their shared tiles (metrics.paired_difference); NaN in the R_s^e = 0 column and
    where either cell is missing or keeps no runs."""
    by_key = _by_cell(results)
    nan = float("nan")
    out = {m: {s: [[nan] * len(R_S_VALUES) for _ in R_S_VALUES] for s in PAIRED_STATS} for m in GRID_METRICS}
    for i, t in enumerate(R_S_VALUES):
        base = by_key.get((_rs_key(t), _rs_key(0.0)))
        for j, e in enumerate(R_S_VALUES):
            cell = by_key.get((_rs_key(t), _rs_key(e)))
            if j == 0 or base is None or cell is None:
                continue
            for metric, paired in (paired_difference(cell, base, GRID_METRICS) or {}).items():
                low, high = paired["ci95"] or (nan, nan)
                for stat, value in zip(PAIRED_STATS, (paired["delta"], low, high), strict=True):
                    out[metric][stat][i][j] = value
    return out


# The paper's two claims about the grid (Results, "Effect of remote camera displacement"), as
# (R_s^t, the R_s^e cells, the TSR bound, "above" or "below"): one line per tested cell.
RS_CLAIMS = (
    ("the R_s^t = 0 model is near 90% at its training pose", 0.0, (0.0,), 85.0, "above"),
    ("... and below 30% with only an offset of R_s^e = 0.1 m", 0.0, (0.1,), 30.0, "below"),
    ("around R_s^t = 0.3 m, TSR remains above 80% across all test conditions", 0.3, R_S_VALUES, 80.0, "above"),
)


def rs_claims(results: dict) -> list[dict]:
    """Each claim's cells against its TSR bound, by the cell's 95% interval: "holds" when the whole
    interval is on the claimed side, "fails" when it is wholly on the other, "open" when it straddles
    the bound; cells not evaluated are left out."""
    by_key = _by_cell(results)
    rows = []
    for claim, rs_t, cells, bound, side in RS_CLAIMS:
        for rs_e in cells:
            summary = by_key.get((_rs_key(rs_t), _rs_key(rs_e)))
            if summary is None:
                continue
            tsr = summary["overall"]["TSR"]
            low, high = tsr.get("ci95") or (tsr["mean"], tsr["mean"])
            above, below = low > bound, high < bound
            verdict = ("holds" if (above if side == "above" else below)
                       else "fails" if (below if side == "above" else above) else "open")
            rows.append({"claim": claim, "rs_train": rs_t, "rs_eval": rs_e, "bound": f"{side} {bound:g}%",
                         "TSR": tsr["mean"], "ci95": [low, high], "verdict": verdict})
    return rows


def _md_rs_matrix(matrices: dict, stats: tuple, digits: int, signed: bool = False) -> list[str]:
    """A 6 × 6 markdown table (rows R_s^t, columns R_s^e) of "value [low, high]" cells from the
    matrices of `stats` = (value, low, high); "—" where the value is NaN."""
    sign = "+" if signed else ""
    rows = []
    for i, t in enumerate(R_S_VALUES):
        cells = [f"{t:.1f}"]
        for j in range(len(R_S_VALUES)):
            value, lo, hi = (matrices[s][i][j] for s in stats)
            interval = f" [{lo:{sign}.{digits}f}, {hi:{sign}.{digits}f}]" if finite(lo) else ""
            cells.append(f"{value:{sign}.{digits}f}{interval}" if finite(value) else MISSING)
        rows.append(cells)
    return md_grid(["R_s^t \\ R_s^e"] + [f"{e:.1f}" for e in R_S_VALUES], rows)


def rs_grid_markdown(results: dict, header: dict) -> str:
    grid, paired = rs_grid(results), rs_paired(results)
    lines = md_header("Remote-camera displacement cross-evaluation (R_s)", header)
    for metric in GRID_METRICS:
        unit = " (%)" if metric == "TSR" else ""
        lines += [f"## {metric}{unit}, mean [95% interval]: rows R_s^t (training), columns R_s^e (evaluation), "
                  "radii in m", ""]
        lines += _md_rs_matrix(grid[metric], ("mean", "ci_low", "ci_high"), 1 if metric == "TSR" else 2) + [""]
    for metric in GRID_METRICS:
        if any(finite(v) for row in paired[metric]["delta"] for v in row):
            lines += [f"## {metric}: each cell minus its model's R_s^e = 0 cell [95% paired interval over the tiles]",
                      ""] + _md_rs_matrix(paired[metric], PAIRED_STATS, 1 if metric == "TSR" else 2, True) + [""]
    claims = rs_claims(results)
    if claims:
        lines += ["## The paper's claims, cell by cell (holds / fails: the whole 95% interval on one side of the "
                  "bound; open: it straddles it)", ""]
        lines += md_grid(["claim", "R_s^t", "R_s^e", "bound", "TSR (%) [95% interval]", "verdict"],
                          [[c["claim"], f"{c['rs_train']:.1f}", f"{c['rs_eval']:.1f}", c["bound"],
                            f"{c['TSR']:.1f} [{c['ci95'][0]:.1f}, {c['ci95'][1]:.1f}]", c["verdict"]]
                           for c in claims]) + [""]
    return "\n".join(lines)


def write_rs_grid(results: dict, out_dir: str, header: dict, stem: str = "rs_grid") -> dict:
    """Write `<stem>.md` (the 6×6 TSR and MXD tables with intervals, and each cell against its model's
    R_s^e = 0 cell), `<stem>.csv` (one line per cell) and `<stem>.json` (the matrices, and every evaluated
    cell's whole summary, which `merge_rs_grids` reads); returns {"md", "csv", "json"} → path."""
    check_header(header)
    os.makedirs(out_dir, exist_ok=True)
    paths = {ext: os.path.join(out_dir, f"{stem}.{ext}") for ext in ("md", "csv", "json")}
    grid, paired = rs_grid(results), rs_paired(results)
    with open(paths["md"], "w") as f:
        f.write(rs_grid_markdown(results, header))
    columns = ["rs_train", "rs_eval"] + [f"{m}_{s}" for m in GRID_METRICS for s in GRID_STATS]
    columns += [f"{m}_{s}_vs_e0" for m in GRID_METRICS for s in PAIRED_STATS]
    rows = [[t, e] + [grid[m][s][i][j] for m in GRID_METRICS for s in GRID_STATS]
            + [paired[m][s][i][j] for m in GRID_METRICS for s in PAIRED_STATS]
            for i, t in enumerate(R_S_VALUES) for j, e in enumerate(R_S_VALUES)]
    write_csv(paths["csv"], header, columns, rows)
    cells = [{"rs_train": t, "rs_eval": e, "summary": s} for (t, e), s in sorted(results.items())]
    write_json(paths["json"], {"header": header, "rs_train": R_S_VALUES, "rs_eval": R_S_VALUES, **grid,
                                "vs_e0": paired, "claims": rs_claims(results), "cells": cells})
    return paths


def merge_rs_grids(grids: dict, command: str) -> tuple[dict, dict]:
    """merge_results over rs_grid.json files of `--rs_grid` runs (`grids`: file name → parsed JSON),
    e.g. one R_s^t model per CPU core; (results, header) for `write_rs_grid`."""
    for name, grid in grids.items():
        if "cells" not in grid:
            raise ValueError(f"{name} keeps no per-cell summaries (written before they were kept): rerun its --rs_grid")
    return merge_results({name: (g["header"], grid_results(g)) for name, g in grids.items()}, command, "grid")
