"""The paper's "Comparison of vision configurations": its rows and columns, the paper's figures, our cells
beside them (intervals, z-scores, paired differences of rows), written as Markdown, CSV and JSON."""

import math
import os
from dataclasses import dataclass

from legged_gym.eval.metrics import DIVERGED_AS_FALL, paired_difference, z_score
from legged_gym.eval.tables.core import (MISSING, check_header, check_summary, entry_fault, finite, md_cell, md_grid,
                                         md_header, merge_results, write_csv, write_json)
from legged_gym.sensors.dropout import DropoutMode


@dataclass(frozen=True)
class ComparisonRow:
    key: str  # results key
    model: str  # the paper's "Model" label
    rd_val: str  # the paper's "RD (val.)" mark: "" (no dropout), "✓" (random dropout), "✓*" (full)
    policy: str  # which trained policy: baseline, remote_only, combined, combined_rd
    dropout: DropoutMode  # the evaluation's remote-dropout mode


_BASELINE = "Baseline (Onboard-only vision)"
_REMOTE = "Remote-only vision"
_COMBINED = "Combined vision"
_COMBINED_RD = "Combined vision (RD during learning)"

COMPARISON_ROWS = (
    ComparisonRow("baseline", _BASELINE, "", "baseline", DropoutMode.OFF),
    ComparisonRow("remote_only", _REMOTE, "", "remote_only", DropoutMode.OFF),
    ComparisonRow("remote_only_rd", _REMOTE, "✓", "remote_only", DropoutMode.RANDOM),
    ComparisonRow("combined", _COMBINED, "", "combined", DropoutMode.OFF),
    ComparisonRow("combined_rd", _COMBINED, "✓", "combined", DropoutMode.RANDOM),
    ComparisonRow("combined_full", _COMBINED, "✓*", "combined", DropoutMode.FULL),
    ComparisonRow("combined_rdtrain", _COMBINED_RD, "", "combined_rd", DropoutMode.OFF),
    ComparisonRow("combined_rdtrain_rd", _COMBINED_RD, "✓", "combined_rd", DropoutMode.RANDOM),
    ComparisonRow("combined_rdtrain_full", _COMBINED_RD, "✓*", "combined_rd", DropoutMode.FULL),
)
# (metric, the paper's column label); preceded by "Model" and "RD (val.)".
COMPARISON_COLUMNS = (("AER", "AER (↑)"), ("TSR", "TSR (% ↑)"), ("MXD", "MXD (↑)"), ("MEV", "MEV (↓)"),
                      ("ADT", "ADT (s)"))
# Written to CSV (mean, std and run-to-run SD each): the paper's columns, then the extra TSR_goal and TSR
# with diverged episodes counted as falls, the released code's quantities; and the 95% intervals, SEs and
# SEs at the paper's design of the metrics that have them.
_EXPORTED = tuple(m for m, _ in COMPARISON_COLUMNS) + ("TSR_goal", DIVERGED_AS_FALL, "ADT_reference", "MEV_reference",
                                                      "TSR_reference")
_WITH_INTERVALS = ("AER", "TSR", "TSR_goal", DIVERGED_AS_FALL, "MXD", "MEV", "ADT", "ADT_reference")

# The paper's Table "Comparison of vision configurations" (tables/Table_comparison.tex): (mean, std);
# TSR has no std in the paper; ADT is N/A except under random dropout.
PAPER_COMPARISON = {
    "baseline": {"AER": (13.66, 6.24), "TSR": (61.02, None), "MXD": (0.73, 0.31), "MEV": (0.03, 0.16), "ADT": None},
    "remote_only": {"AER": (17.30, 5.90), "TSR": (91.84, None), "MXD": (0.90, 0.23), "MEV": (0.02, 0.15),
                    "ADT": None},
    "remote_only_rd": {"AER": (10.18, 5.29), "TSR": (41.60, None), "MXD": (0.55, 0.28), "MEV": (0.08, 0.30),
                       "ADT": (1.61, 1.12)},
    "combined": {"AER": (18.97, 5.60), "TSR": (90.24, None), "MXD": (0.93, 0.19), "MEV": (0.01, 0.08), "ADT": None},
    "combined_rd": {"AER": (8.06, 3.63), "TSR": (28.23, None), "MXD": (0.43, 0.25), "MEV": (0.05, 0.21),
                    "ADT": (1.49, 0.89)},
    "combined_full": {"AER": (3.52, 1.35), "TSR": (23.19, None), "MXD": (0.21, 0.12), "MEV": (0.09, 0.32),
                      "ADT": None},
    "combined_rdtrain": {"AER": (18.72, 6.06), "TSR": (87.64, None), "MXD": (0.93, 0.19), "MEV": (0.01, 0.11),
                         "ADT": None},
    "combined_rdtrain_rd": {"AER": (17.74, 6.24), "TSR": (78.77, None), "MXD": (0.89, 0.23),
                            "MEV": (0.03, 0.21), "ADT": (1.58, 1.17)},
    "combined_rdtrain_full": {"AER": (14.35, 6.58), "TSR": (63.86, None), "MXD": (0.74, 0.32),
                              "MEV": (0.04, 0.22), "ADT": None},
}


def _ours(row: ComparisonRow, summary: dict | None) -> dict | None:
    """metric → (mean, std) of a row from a summary's overall block, None if the row was not
    evaluated. ADT is None (N/A) except under random dropout, as in the paper: under full
    disconnect its one spell per episode is the episode (the JSON keeps the measured value)."""
    if summary is None:
        return None
    missing = {"mean": math.nan, "std": math.nan}  # a table written before the metric existed
    out = {m: (summary["overall"].get(m, missing)["mean"], summary["overall"].get(m, missing)["std"])
           for m in _EXPORTED}
    if row.dropout != DropoutMode.RANDOM:
        out["ADT"] = None
    return out


def _row_cells(row: ComparisonRow, values: dict | None) -> list[str]:
    cells = [row.model, row.rd_val]
    for metric, _ in COMPARISON_COLUMNS:
        if values is None:
            cells.append(MISSING)
        elif values[metric] is None:
            cells.append("N/A")
        else:
            cells.append(md_cell(metric, *values[metric]))
    return cells


def _md_table(rows_values) -> list[str]:
    labels = ["Model", "RD (val.)"] + [label for _, label in COMPARISON_COLUMNS]
    return md_grid(labels, [_row_cells(row, values) for row, values in rows_values])


def _versus(metric: str, ours, paper) -> str:
    """"ours / paper" of two means (TSR to one decimal, the rest to two); N/A where neither has one."""
    if ours is None and paper is None:
        return "N/A"
    digits = 1 if metric == "TSR" else 2
    return " / ".join(f"{v[0]:.{digits}f}" if v is not None and finite(v[0]) else MISSING for v in (ours, paper))


def _md_versus(results: dict) -> list[str]:
    """Each row's means beside the paper's, and its number of finished episodes."""
    labels = ["Model", "RD (val.)"] + [f"{label} ours / paper" for _, label in COMPARISON_COLUMNS] + ["episodes"]
    rows = []
    for row in COMPARISON_ROWS:
        summary, cells = results.get(row.key), [row.model, row.rd_val]
        if summary is None:
            cells += [MISSING] * (len(COMPARISON_COLUMNS) + 1)
        else:
            ours = _ours(row, summary)
            cells += [_versus(m, ours[m], PAPER_COMPARISON[row.key][m]) for m, _ in COMPARISON_COLUMNS]
            cells.append(str(summary["overall"]["num_episodes"]))
        rows.append(cells)
    return md_grid(labels, rows)


# (metric of ours, the paper's column it is read against): the paper printed the released code's MEV
# and ADT quantities (docs/protocols.md), so those columns hold ours of the same definition.
INTERVAL_COLUMNS = (("AER", "AER"), ("TSR", "TSR"), ("MXD", "MXD"), ("MEV_reference", "MEV"),
                    ("ADT_reference", "ADT"))


def _interval_cell(metric: str, block: dict, paper) -> str:
    """"ours [low, high] / paper", the paper's figure in bold where it lies outside our 95% interval."""
    mean, interval = block.get(metric, {}).get("mean"), block.get(metric, {}).get("ci95")
    if not finite(mean):
        return MISSING
    digits = 1 if metric.startswith("TSR") else 2
    ours = f"{mean:.{digits}f}" + (f" [{interval[0]:.{digits}f}, {interval[1]:.{digits}f}]" if interval else "")
    if paper is None:
        return ours
    outside = interval is not None and not interval[0] <= paper[0] <= interval[1]
    figure = f"{paper[0]:.{digits}f}"
    return f"{ours} / " + (f"**{figure}**" if outside else figure)


def _md_intervals(results: dict) -> list[str]:
    """Each row's means with their 95% tile-bootstrap intervals beside the paper's figures."""
    labels = ["Model", "RD (val.)"] + [f"{paper} ours [95%] / paper" for _, paper in INTERVAL_COLUMNS]
    rows = []
    for row in COMPARISON_ROWS:
        summary, cells = results.get(row.key), [row.model, row.rd_val]
        if summary is None:
            cells += [MISSING] * len(INTERVAL_COLUMNS)
        else:
            for metric, paper_key in INTERVAL_COLUMNS:
                paper = PAPER_COMPARISON[row.key][paper_key]
                adt_not_applicable = paper_key == "ADT" and row.dropout != DropoutMode.RANDOM
                cells.append("N/A" if adt_not_applicable else _interval_cell(metric, summary["overall"], paper))
        rows.append(cells)
    return md_grid(labels, rows)


# (metric of ours, the paper's column) of the z-scores: the interval columns but MEV, whose figure in the
# paper is the released code's windowed quantity, which has no tiles to bootstrap.
Z_COLUMNS = tuple(c for c in INTERVAL_COLUMNS if c[1] != "MEV")
Z_AGREES = 2.0  # |z| below it: ours and the paper's figure agree


def versus_paper(row: ComparisonRow, summary: dict) -> dict:
    """paper column → {"ours", "paper", "delta", "z", "agrees"} of a row (None where the paper has no
    figure); z is NaN (agrees None) where ours has no SE (a result written before runs were kept)."""
    out = {}
    for metric, paper_key in Z_COLUMNS:
        paper = PAPER_COMPARISON[row.key][paper_key]
        if paper is None:
            out[paper_key] = None
            continue
        block = summary["overall"].get(metric, {})
        mean = block.get("mean", math.nan)
        z = z_score(mean, block.get("se"), paper[0], block.get("se_paper"))
        out[paper_key] = {"ours": mean, "paper": paper[0], "delta": mean - paper[0] if finite(mean) else math.nan,
                          "z": z, "agrees": abs(z) < Z_AGREES if finite(z) else None}
    return out


def _z_cell(versus) -> str:
    if versus is None:
        return "N/A"
    z = versus["z"]
    if not finite(z):
        return MISSING
    return f"{z:+.1f}" if abs(z) < Z_AGREES else f"**{z:+.1f}**"


def _md_z(results: dict) -> list[str]:
    """Each row's z against the paper per column, in bold where |z| ≥ 2 (they differ)."""
    labels = ["Model", "RD (val.)"] + [f"{paper} z" for _, paper in Z_COLUMNS]
    rows = []
    for row in COMPARISON_ROWS:
        summary = results.get(row.key)
        versus = versus_paper(row, summary) if summary is not None else None
        rows.append([row.model, row.rd_val] + [MISSING if versus is None else _z_cell(versus[paper])
                                               for _, paper in Z_COLUMNS])
    return md_grid(labels, rows)


# Pairs of rows of the table (a, b, what a − b measures), each on the same tiles: the paper's contrasts.
PAIRED_ROWS = (
    ("remote_only", "baseline", "remote-only against onboard-only vision"),
    ("combined", "baseline", "combined against onboard-only vision"),
    ("remote_only_rd", "remote_only", "remote-only: RD against no RD"),
    ("combined_rd", "combined", "combined: RD against no RD"),
    ("combined_full", "combined", "combined: disconnected against connected"),
    ("combined_rdtrain_rd", "combined_rdtrain", "RD-trained: RD against no RD"),
    ("combined_rdtrain_full", "combined_rdtrain", "RD-trained: disconnected against connected"),
    ("combined_rdtrain", "combined", "trained with RD against without, no RD"),
    ("combined_rdtrain_rd", "combined_rd", "trained with RD against without, under RD"),
    ("combined_rdtrain_full", "combined_full", "trained with RD against without, disconnected"),
)
PAIRED_METRICS = ("TSR", "MXD", "AER")


def paired_rows(results: dict) -> list[dict]:
    """One dict per pair of PAIRED_ROWS whose two rows were evaluated: {"a", "b", "what", metric:
    {"delta", "ci95", "se", "paper_delta"} or None (no runs kept, or different tiles)}."""
    out = []
    for a, b, what in PAIRED_ROWS:
        if results.get(a) is None or results.get(b) is None:
            continue
        paired = paired_difference(results[a], results[b], PAIRED_METRICS) or {}
        entry = {"a": a, "b": b, "what": what}
        for metric in PAIRED_METRICS:
            paper = PAPER_COMPARISON[a][metric][0] - PAPER_COMPARISON[b][metric][0]
            entry[metric] = {**paired[metric], "paper_delta": paper} if metric in paired else None
        out.append(entry)
    return out


def _delta_cell(metric: str, paired, paper=None) -> str:
    """"Δ [low, high]", with " / paper's Δ" where given; "—" without a paired interval."""
    if paired is None or not finite(paired["delta"]) or paired["ci95"] is None:
        return MISSING
    digits = 1 if metric == "TSR" else 2
    low, high = paired["ci95"]
    cell = f"{paired['delta']:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}]"
    return cell if paper is None else f"{cell} / {paper:+.{digits}f}"


def _md_paired(pairs: list[dict]) -> list[str]:
    labels = ["a − b", "a", "b"] + [f"{m} Δ [95%] / paper" for m in PAIRED_METRICS]
    return md_grid(labels, [[p["what"], p["a"], p["b"]]
                             + [_delta_cell(m, p[m], None if p[m] is None else p[m]["paper_delta"])
                                for m in PAIRED_METRICS] for p in pairs])


def _run_sd(block: dict, metric: str, digits: int) -> str:
    sd = block.get(metric, {}).get("run_sd")
    return f"{sd:.{digits}f}" if finite(sd) else MISSING


def _md_runs(results: dict) -> list[str]:
    """Each row's runs and episode counts, TSR beside TSR with the diverged episodes counted as falls, and
    the run-to-run SDs."""
    labels = ["Model", "RD (val.)", "runs", "episodes", "diverged", "unfinished", "TSR (%)",
              "TSR, diverged = fall (%)", "TSR run SD", "MXD run SD"]
    rows = []
    for row in COMPARISON_ROWS:
        summary, cells = results.get(row.key), [row.model, row.rd_val]
        if summary is None:
            rows.append(cells + [MISSING] * (len(labels) - 2))
            continue
        o = summary["overall"]
        tsr = [o.get(m, {}).get("mean") for m in ("TSR", DIVERGED_AS_FALL)]
        rows.append(cells + [str(summary.get("num_runs", 1)), str(o["num_episodes"]),
                             str(summary.get("num_diverged", MISSING)), str(summary["num_unfinished"])]
                    + [f"{v:.1f}" if finite(v) else MISSING for v in tsr]
                    + [_run_sd(o, "TSR", 1), _run_sd(o, "MXD", 2)])
    return md_grid(labels, rows)


def _md_difficulty(results: dict) -> list[str]:
    """Each evaluated row's TSR per terrain and tile-difficulty bin (metrics.per_difficulty), "TSR (episodes)";
    nothing where no row recorded its tiles' difficulty."""
    rows, bins = [], None
    for row in COMPARISON_ROWS:
        table = (results.get(row.key) or {}).get("per_difficulty")
        if not table:
            continue
        for terrain, by_bin in table.items():
            bins = list(by_bin)
            rows.append([row.model, row.rd_val, terrain] + [
                f"{b['TSR']:.1f} ({b['episodes']})" if b["episodes"] else MISSING for b in by_bin.values()])
    return [] if not rows else md_grid(["Model", "RD (val.)", "terrain"] + [f"difficulty {b}" for b in bins], rows)


def comparison_markdown(results: dict, header: dict) -> str:
    """Our table (rows and columns of the paper's), the paper's own numbers, then the two side by side."""
    ours = [(row, _ours(row, results.get(row.key))) for row in COMPARISON_ROWS]
    paper = [(row, PAPER_COMPARISON[row.key]) for row in COMPARISON_ROWS]
    lines = md_header("Comparison of vision configurations", header) + _md_table(ours)
    lines += ["", "Paper (Table \"Comparison of vision configurations\"):", ""] + _md_table(paper)
    lines += ["", "Side by side (means):", ""] + _md_versus(results)
    lines += ["", "With 95% intervals (a bootstrap over tiles), the paper's figure in bold where it lies outside "
              "ours; MEV and ADT are the released code's quantities, which the paper printed "
              "(docs/protocols.md):", ""] + _md_intervals(results)
    lines += ["", f"Against the paper: z = (ours − paper) / √(SE_ours² + SE_paper²), SE_ours the tile-bootstrap SE "
              "of our pooled episodes, SE_paper our bootstrap SE of one run at the paper's design (256 runs, 25 "
              f"tiles); in bold where |z| ≥ {Z_AGREES:g} (ours and the paper's figure differ):", ""] + _md_z(results)
    lines += ["", "Within the table: a − b of two rows on the same tiles, a paired bootstrap over the tiles "
              "(95% interval), beside the paper's difference:", ""] + _md_paired(paired_rows(results))
    lines += ["", "Runs and episodes (diverged: simulations reset for a NaN state, left out of every metric but the "
              "TSR that counts them as falls):", ""] + _md_runs(results)
    by_difficulty = _md_difficulty(results)
    if by_difficulty:
        lines += ["", "TSR (%) by terrain and tile difficulty, finished episodes in brackets (a failing tile ends its "
                  "episodes sooner, so it holds more of them):", ""] + by_difficulty
    lines += ["", "RD (val.): remote-camera dropout during evaluation; ✓* full disconnect. "
              "Mean ± std over episodes (AER, MXD), env-steps (MEV), disconnection spells (ADT)."]
    return "\n".join(lines) + "\n"


def write_comparison(results: dict, out_dir: str, header: dict, stem: str = "comparison") -> dict:
    """Write `<stem>.md`, `.csv`, `.json` and `<stem>_paired.csv` into out_dir; results maps row key →
    summary (rows not evaluated may be absent). Returns {"md", "csv", "json", "paired_csv"} → path."""
    check_header(header)
    os.makedirs(out_dir, exist_ok=True)
    paths = {ext: os.path.join(out_dir, f"{stem}.{ext}") for ext in ("md", "csv", "json")}
    paths["paired_csv"] = os.path.join(out_dir, f"{stem}_paired.csv")
    with open(paths["md"], "w") as f:
        f.write(comparison_markdown(results, header))

    columns = ["key", "model", "rd_val"] + [f"{m}_{s}" for m in _EXPORTED for s in ("mean", "std")]
    columns += [f"{m}_{s}" for m in _WITH_INTERVALS for s in ("ci95_low", "ci95_high")]
    columns += [f"{m}_{s}" for m in _WITH_INTERVALS for s in ("se", "se_paper")]
    columns += [f"{m}_run_sd" for m in _EXPORTED] + [f"z_{paper}" for _, paper in Z_COLUMNS]
    columns += ["runs", "num_episodes", "num_diverged", "num_unfinished"]
    csv_rows = []
    for row in COMPARISON_ROWS:
        summary = results.get(row.key)
        values, overall = _ours(row, summary) or {}, (summary or {}).get("overall", {})
        versus = versus_paper(row, summary) if summary is not None else {}
        csv_rows.append([row.key, row.model, row.rd_val]
                        + [x for m in _EXPORTED for x in (values.get(m) or (None, None))]
                        + [x for m in _WITH_INTERVALS for x in (overall.get(m, {}).get("ci95") or (None, None))]
                        + [overall.get(m, {}).get(s) for m in _WITH_INTERVALS for s in ("se", "se_paper")]
                        + [overall.get(m, {}).get("run_sd") for m in _EXPORTED]
                        + [(versus.get(paper) or {}).get("z") for _, paper in Z_COLUMNS]
                        + ([summary.get("num_runs", 1), overall["num_episodes"], summary.get("num_diverged"),
                            summary["num_unfinished"]] if summary is not None else [None] * 4))
    write_csv(paths["csv"], header, columns, csv_rows)
    pairs = paired_rows(results)
    write_csv(paths["paired_csv"], header, ["a", "b", "what"] + [f"{m}_{s}" for m in PAIRED_METRICS
                                                                   for s in ("delta", "ci95_low", "ci95_high", "se",
                                                                             "paper_delta")],
               [[p["a"], p["b"], p["what"]] + [x for m in PAIRED_METRICS for x in _paired_values(p[m])] for p in pairs])

    write_json(paths["json"], {
        "header": header,
        "columns": ["Model", "RD (val.)"] + [label for _, label in COMPARISON_COLUMNS],
        "rows": [{"key": r.key, "model": r.model, "rd_val": r.rd_val, "policy": r.policy, "dropout": r.dropout,
                  "summary": results.get(r.key), "paper": PAPER_COMPARISON[r.key],
                  "versus_paper": versus_paper(r, results[r.key]) if results.get(r.key) is not None else None}
                 for r in COMPARISON_ROWS],
        "paired": pairs,
    })
    return paths


def _paired_values(paired) -> list:
    if paired is None:
        return [None] * 5
    return [paired["delta"], *(paired["ci95"] or (None, None)), paired["se"], paired.get("paper_delta")]


def check_table(table: dict) -> None:
    """ValueError naming the first row of a parsed comparison.json (its "rows" a list) that is no row of
    evaluate.py's table: a JSON object with a key of COMPARISON_ROWS (another key would be dropped unseen)
    and a summary, null where the row was not evaluated (core.check_summary)."""
    keys = [row.key for row in COMPARISON_ROWS]
    for i, row in enumerate(table["rows"]):
        missing = entry_fault(row, ("key", "summary"))
        if missing:
            raise ValueError(f"rows[{i}] is not a row of evaluate.py ({missing})")
        if row["key"] not in keys:
            raise ValueError(f"rows[{i}] has key {row['key']!r}, not a row of the comparison table ({', '.join(keys)})")
        if row["summary"] is not None:
            check_summary(f"rows[{i}].summary", row["summary"])


def merge_comparisons(tables: dict, command: str) -> tuple[dict, dict]:
    """merge_results over comparison.json files of `--table` runs (`tables`: file name → parsed JSON);
    (results, header) for `write_comparison`."""
    return merge_results({name: (t["header"], {row["key"]: row["summary"] for row in t["rows"]
                                               if row["summary"] is not None})
                          for name, t in tables.items()}, command)
