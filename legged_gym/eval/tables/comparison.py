"""Result tables: the paper's "Comparison of vision configurations", the R_s cross-evaluation grid,
and the teacher check (the reproduction issue's teacher target).

Inputs are `metrics.summarize_runs(...)` dicts; the "overall" block is what the tables show (the JSON
keeps the whole summary, per terrain and per run included). Every file carries a header dict with at
least the card, the checkpoints (with their training budgets) and the command that produced it.
Against the paper every comparison gives z = (ours − paper) / √(SE_ours² + SE_paper²) (metrics.z_score;
"agrees": |z| < 2); within a table, two cells on the same tiles are compared by a paired bootstrap of
their difference over the tiles (metrics.paired_difference). A summary written before the runs' tile
sums were kept (the results of commit a36ef32 and before) has neither: its cells read "—".
NaN (undefined metric) is written as null in JSON, empty in CSV and "—" in Markdown; a row or cell
that was not evaluated is written the same way.
"""

import csv
import json
import math
import os
import re
from dataclasses import dataclass

from legged_gym.eval.metrics import DIVERGED_AS_FALL, paired_difference, summarize_runs, z_score
from legged_gym.sensors.dropout import DropoutMode

REQUIRED_HEADER_KEYS = ("card", "checkpoints", "command")
MISSING = "—"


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

R_S_VALUES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)  # m; rows R_s^t (training), columns R_s^e (evaluation)
GRID_METRICS = ("TSR", "MXD")


# ---- formatting ------------------------------------------------------------------------------
def _finite(x) -> bool:
    return x is not None and not (isinstance(x, float) and math.isnan(x))


def _cell(metric: str, mean, std) -> str:
    """Markdown cell in the paper's style: "m ± s", TSR as "m %" (the paper gives TSR no std)."""
    if not _finite(mean):
        return MISSING
    if metric == "TSR":
        return f"{mean:.2f} %"
    return f"{mean:.2f} ± {std:.2f}" if _finite(std) else f"{mean:.2f}"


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


def _md_grid(labels: list[str], rows) -> list[str]:
    """A markdown table: the header line of `labels`, its rule, then a line per row of cells."""
    def line(cells):
        return "| " + " | ".join(cells) + " |"
    return [line(labels), "|" + "---|" * len(labels)] + [line(cells) for cells in rows]


def _row_cells(row: ComparisonRow, values: dict | None) -> list[str]:
    cells = [row.model, row.rd_val]
    for metric, _ in COMPARISON_COLUMNS:
        if values is None:
            cells.append(MISSING)
        elif values[metric] is None:
            cells.append("N/A")
        else:
            cells.append(_cell(metric, *values[metric]))
    return cells


def _md_table(rows_values) -> list[str]:
    labels = ["Model", "RD (val.)"] + [label for _, label in COMPARISON_COLUMNS]
    return _md_grid(labels, [_row_cells(row, values) for row, values in rows_values])


def _md_header(title: str, header: dict) -> list[str]:
    lines = [f"# {title}", ""]
    for k, v in header.items():
        lines.append(f"- {k}: {v if isinstance(v, str) else json.dumps(v)}")
    return lines + [""]


def _check_header(header: dict):
    missing = [k for k in REQUIRED_HEADER_KEYS if k not in header]
    if missing:
        raise ValueError(f"result header lacks {missing} (needs {REQUIRED_HEADER_KEYS})")


def _json_safe(x):
    """NaN → None, tuples → lists, recursively (strict JSON)."""
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, float) and math.isnan(x):
        return None
    if hasattr(x, "tolist"):  # numpy scalars and arrays
        return _json_safe(x.tolist())
    return x


# A list of numbers (or nulls) as json.dumps(indent=2) spreads it, one element per line.
_NUMBER_LIST = re.compile(r"\[\s*(?:(?:-?\d[\d.eE+-]*|null),\s*)*(?:-?\d[\d.eE+-]*|null)\s*\]")


def _write_json(path: str, obj):
    """Strict, indented JSON with every list of numbers on one line (the runs' per-tile sums stay compact)."""
    text = json.dumps(_json_safe(obj), indent=2, allow_nan=False, ensure_ascii=False)
    with open(path, "w") as f:
        f.write(_NUMBER_LIST.sub(lambda m: "[" + ", ".join(x.rstrip(",") for x in m.group(0)[1:-1].split()) + "]",
                                 text))
        f.write("\n")


def _write_csv(path: str, header: dict, columns: list[str], rows: list[list]):
    with open(path, "w", newline="") as f:
        for k, v in header.items():
            f.write(f"# {k}: {v if isinstance(v, str) else json.dumps(v)}\n")
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if not _finite(v) else v for v in r])


# ---- comparison table ------------------------------------------------------------------------
def _versus(metric: str, ours, paper) -> str:
    """"ours / paper" of two means (TSR to one decimal, the rest to two); N/A where neither has one."""
    if ours is None and paper is None:
        return "N/A"
    digits = 1 if metric == "TSR" else 2
    return " / ".join(f"{v[0]:.{digits}f}" if v is not None and _finite(v[0]) else MISSING for v in (ours, paper))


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
    return _md_grid(labels, rows)


# (metric of ours, the paper's column it is read against): the paper printed the released code's MEV
# and ADT quantities (docs/protocols.md), so those columns hold ours of the same definition.
INTERVAL_COLUMNS = (("AER", "AER"), ("TSR", "TSR"), ("MXD", "MXD"), ("MEV_reference", "MEV"),
                    ("ADT_reference", "ADT"))


def _interval_cell(metric: str, block: dict, paper) -> str:
    """"ours [low, high] / paper", the paper's figure in bold where it lies outside our 95% interval."""
    mean, interval = block.get(metric, {}).get("mean"), block.get(metric, {}).get("ci95")
    if not _finite(mean):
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
    return _md_grid(labels, rows)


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
        out[paper_key] = {"ours": mean, "paper": paper[0], "delta": mean - paper[0] if _finite(mean) else math.nan,
                          "z": z, "agrees": abs(z) < Z_AGREES if _finite(z) else None}
    return out


def _z_cell(versus) -> str:
    if versus is None:
        return "N/A"
    z = versus["z"]
    if not _finite(z):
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
    return _md_grid(labels, rows)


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
    if paired is None or not _finite(paired["delta"]) or paired["ci95"] is None:
        return MISSING
    digits = 1 if metric == "TSR" else 2
    low, high = paired["ci95"]
    cell = f"{paired['delta']:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}]"
    return cell if paper is None else f"{cell} / {paper:+.{digits}f}"


def _md_paired(pairs: list[dict]) -> list[str]:
    labels = ["a − b", "a", "b"] + [f"{m} Δ [95%] / paper" for m in PAIRED_METRICS]
    return _md_grid(labels, [[p["what"], p["a"], p["b"]]
                             + [_delta_cell(m, p[m], None if p[m] is None else p[m]["paper_delta"])
                                for m in PAIRED_METRICS] for p in pairs])


def _run_sd(block: dict, metric: str, digits: int) -> str:
    sd = block.get(metric, {}).get("run_sd")
    return f"{sd:.{digits}f}" if _finite(sd) else MISSING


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
                    + [f"{v:.1f}" if _finite(v) else MISSING for v in tsr]
                    + [_run_sd(o, "TSR", 1), _run_sd(o, "MXD", 2)])
    return _md_grid(labels, rows)


def comparison_markdown(results: dict, header: dict) -> str:
    """Our table (rows and columns of the paper's), the paper's own numbers, then the two side by side."""
    ours = [(row, _ours(row, results.get(row.key))) for row in COMPARISON_ROWS]
    paper = [(row, PAPER_COMPARISON[row.key]) for row in COMPARISON_ROWS]
    lines = _md_header("Comparison of vision configurations", header) + _md_table(ours)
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
    lines += ["", "RD (val.): remote-camera dropout during evaluation; ✓* full disconnect. "
              "Mean ± std over episodes (AER, MXD), env-steps (MEV), disconnection spells (ADT)."]
    return "\n".join(lines) + "\n"


def write_comparison(results: dict, out_dir: str, header: dict, stem: str = "comparison") -> dict:
    """Write `<stem>.md`, `.csv`, `.json` and `<stem>_paired.csv` into out_dir; results maps row key →
    summary (rows not evaluated may be absent). Returns {"md", "csv", "json", "paired_csv"} → path."""
    _check_header(header)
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
    _write_csv(paths["csv"], header, columns, csv_rows)
    pairs = paired_rows(results)
    _write_csv(paths["paired_csv"], header, ["a", "b", "what"] + [f"{m}_{s}" for m in PAIRED_METRICS
                                                                   for s in ("delta", "ci95_low", "ci95_high", "se",
                                                                             "paper_delta")],
               [[p["a"], p["b"], p["what"]] + [x for m in PAIRED_METRICS for x in _paired_values(p[m])] for p in pairs])

    _write_json(paths["json"], {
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


# Settings that make tables written by separate runs one comparison.
MERGE_KEYS = ("card", "protocol", "num_envs", "steps", "seed", "quick", "sphere_law")


def merge_results(sources: dict, command: str, what: str = "comparison") -> tuple[dict, dict]:
    """One result from separate runs (e.g. one model per CPU core, as MuJoCo Warp's CPU path uses
    one, or one --first_run per process): `sources` maps a file name → (its header, {cell key: summary}).
    A cell in several sources is one cell of pooled runs (metrics.summarize_runs: its runs need distinct
    env seeds on the same tiles), so merging N single runs of a cell gives what one `--runs N` gives.
    Returns (results, header); the header keeps each source's command (a merged source's own sources,
    so a result can grow by merging new cells or runs into it). A ValueError when two sources differ in a
    MERGE_KEYS setting, hold a cell whose runs cannot pool (the same run twice, no runs kept), or name
    different checkpoints for one model."""
    if not sources:
        raise ValueError(f"no {what} to merge")
    (first_name, (first, _)), *_ = sources.items()
    parts, owners, checkpoints, merged_from = {}, {}, {}, []
    for name, (header, cells) in sources.items():
        for key in MERGE_KEYS:
            if header.get(key) != first.get(key):
                raise ValueError(f"{name} has {key} = {header.get(key)!r} but {first_name} has "
                                 f"{first.get(key)!r}: not one {what}")
        for key, summary in cells.items():
            parts.setdefault(key, []).append(summary)
            owners.setdefault(key, []).append(name)
        for model, info in header["checkpoints"].items():
            if model in checkpoints and checkpoints[model]["path"] != info["path"]:
                raise ValueError(f"{model} is {checkpoints[model]['path']} in one {what} and {info['path']} in {name}")
            checkpoints[model] = info
        merged_from.extend(header.get("merged_from") or [{"file": name, "command": header["command"]}])
    results = {key: summaries[0] if len(summaries) == 1 else _pooled(_key_label(key), summaries, owners[key])
               for key, summaries in parts.items()}
    merged = {"card": first["card"], "command": command, **{k: first.get(k) for k in MERGE_KEYS[1:]},
              "device": first.get("device"), "merged_from": merged_from, "checkpoints": checkpoints}
    return results, merged


def _pooled(label: str, summaries: list, owners: list) -> dict:
    """One cell's summary from the summaries of its runs made apart (the first's meta, every run's seeds)."""
    where = f"{label} is in both {' and '.join(owners)}"
    if any("runs" not in summary for summary in summaries):
        raise ValueError(f"{where}, and one of them keeps no runs to pool (written before runs were kept)")
    try:
        pooled = summarize_runs([run for summary in summaries for run in summary["runs"]])
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from err
    metas = [summary.get("meta") for summary in summaries]
    if all(metas):  # the first part's, with every part's seeds and time (a throughput is per part)
        pooled["meta"] = {**{k: v for k, v in metas[0].items() if k != "env_steps_per_s"},
                          "env_seeds": [run["env_seed"] for run in pooled["runs"]],
                          "wall_s": sum(meta["wall_s"] for meta in metas)}
    return pooled


def _key_label(key) -> str:
    return f"cell R_s^t = {key[0]}, R_s^e = {key[1]}" if isinstance(key, tuple) else f"row {key}"


def merge_comparisons(tables: dict, command: str) -> tuple[dict, dict]:
    """merge_results over comparison.json files of `--table` runs (`tables`: file name → parsed JSON);
    (results, header) for `write_comparison`."""
    return merge_results({name: (t["header"], {row["key"]: row["summary"] for row in t["rows"]
                                               if row["summary"] is not None})
                          for name, t in tables.items()}, command)


# ---- spread across terrain seeds --------------------------------------------------------------
SPREAD_METRICS = ("TSR", "MXD", "AER")
SPREAD_KEYS = ("card", "protocol", "num_envs", "steps", "quick", "sphere_law")  # equal across the seeds


def seed_spread(tables: dict, command: str) -> tuple[dict, dict]:
    """How much a table moves with the terrain seed (each seed draws other tiles and other episodes):
    `tables` maps a file name → the parsed comparison.json of one seed, all of one protocol and the
    same checkpoints. Returns ({row key: {metric: {"seeds", "per_seed", "mean", "std", "min", "max",
    "paper"}}}, header); std is the sample std across seeds. A ValueError when the tables differ in a
    SPREAD_KEYS setting or a checkpoint, repeat a seed, or are fewer than two."""
    if len(tables) < 2:
        raise ValueError("a spread across seeds needs the tables of at least two seeds")
    by_seed, first_name, first = {}, None, None
    for name, table in tables.items():
        header = table["header"]
        if first is None:
            first_name, first = name, header
        for key in SPREAD_KEYS:
            if header.get(key) != first.get(key):
                raise ValueError(f"{name} has {key} = {header.get(key)!r} but {first_name} has {first.get(key)!r}")
        paths = {m: c["path"] for m, c in header["checkpoints"].items()}
        if paths != {m: c["path"] for m, c in first["checkpoints"].items()}:
            raise ValueError(f"{name} and {first_name} evaluate different checkpoints")
        if header["seed"] in by_seed:
            raise ValueError(f"seed {header['seed']} is in both {by_seed[header['seed']][0]} and {name}")
        by_seed[header["seed"]] = (name, {row["key"]: row["summary"] for row in table["rows"] if row["summary"]})
    seeds = sorted(by_seed)
    spread = {}
    for row in COMPARISON_ROWS:
        if not all(row.key in by_seed[s][1] for s in seeds):
            continue
        spread[row.key] = {}
        for metric in SPREAD_METRICS:
            values = [by_seed[s][1][row.key]["overall"][metric]["mean"] for s in seeds]
            mean = sum(values) / len(values)
            std = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
            paper = PAPER_COMPARISON[row.key][metric]
            spread[row.key][metric] = {"seeds": seeds, "per_seed": values, "mean": mean, "std": std,
                                       "min": min(values), "max": max(values),
                                       "paper": None if paper is None else paper[0]}
    header = {"card": first["card"], "command": command, **{k: first.get(k) for k in SPREAD_KEYS[1:]}, "seeds": seeds,
              "sources": [{"seed": s, "file": by_seed[s][0], "command": tables[by_seed[s][0]]["header"]["command"]}
                          for s in seeds], "checkpoints": first["checkpoints"]}
    return spread, header


def seed_spread_markdown(spread: dict, header: dict) -> str:
    """Per metric, each row's mean under every seed, their mean ± std and range, and the paper's figure
    (in bold where it lies outside the seeds' range)."""
    lines = _md_header("Comparison table across terrain seeds", header)
    rows = [row for row in COMPARISON_ROWS if row.key in spread]
    for metric in SPREAD_METRICS:
        digits = 1 if metric == "TSR" else 2
        seeds = header["seeds"]
        labels = ["Model", "RD (val.)"] + [f"seed {s}" for s in seeds] + ["mean ± std", "range", "paper"]
        cells = []
        for row in rows:
            m = spread[row.key][metric]
            paper = MISSING if m["paper"] is None else f"{m['paper']:.{digits}f}"
            if m["paper"] is not None and not m["min"] <= m["paper"] <= m["max"]:
                paper = f"**{paper}**"
            cells.append([row.model, row.rd_val] + [f"{v:.{digits}f}" for v in m["per_seed"]]
                         + [f"{m['mean']:.{digits}f} ± {m['std']:.{digits}f}",
                            f"{m['max'] - m['min']:.{digits}f}", paper])
        lines += [f"## {metric}", ""] + _md_grid(labels, cells) + [""]
    lines.append("range: the largest minus the smallest of the seeds' means; the paper's figure in bold where it "
                 "lies outside them.")
    return "\n".join(lines) + "\n"


def write_seed_spread(spread: dict, out_dir: str, header: dict, stem: str = "seed_spread") -> dict:
    """Write `<stem>.md` and `<stem>.json`; returns {"md", "json"} → path."""
    _check_header(header)
    os.makedirs(out_dir, exist_ok=True)
    paths = {ext: os.path.join(out_dir, f"{stem}.{ext}") for ext in ("md", "json")}
    with open(paths["md"], "w") as f:
        f.write(seed_spread_markdown(spread, header))
    _write_json(paths["json"], {"header": header, "rows": spread})
    return paths


# ---- R_s cross-evaluation grid ---------------------------------------------------------------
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
            interval = f" [{lo:{sign}.{digits}f}, {hi:{sign}.{digits}f}]" if _finite(lo) else ""
            cells.append(f"{value:{sign}.{digits}f}{interval}" if _finite(value) else MISSING)
        rows.append(cells)
    return _md_grid(["R_s^t \\ R_s^e"] + [f"{e:.1f}" for e in R_S_VALUES], rows)


def rs_grid_markdown(results: dict, header: dict) -> str:
    grid, paired = rs_grid(results), rs_paired(results)
    lines = _md_header("Remote-camera displacement cross-evaluation (R_s)", header)
    for metric in GRID_METRICS:
        unit = " (%)" if metric == "TSR" else ""
        lines += [f"## {metric}{unit}, mean [95% interval]: rows R_s^t (training), columns R_s^e (evaluation), "
                  "radii in m", ""]
        lines += _md_rs_matrix(grid[metric], ("mean", "ci_low", "ci_high"), 1 if metric == "TSR" else 2) + [""]
    for metric in GRID_METRICS:
        if any(_finite(v) for row in paired[metric]["delta"] for v in row):
            lines += [f"## {metric}: each cell minus its model's R_s^e = 0 cell [95% paired interval over the tiles]",
                      ""] + _md_rs_matrix(paired[metric], PAIRED_STATS, 1 if metric == "TSR" else 2, True) + [""]
    claims = rs_claims(results)
    if claims:
        lines += ["## The paper's claims, cell by cell (holds / fails: the whole 95% interval on one side of the "
                  "bound; open: it straddles it)", ""]
        lines += _md_grid(["claim", "R_s^t", "R_s^e", "bound", "TSR (%) [95% interval]", "verdict"],
                          [[c["claim"], f"{c['rs_train']:.1f}", f"{c['rs_eval']:.1f}", c["bound"],
                            f"{c['TSR']:.1f} [{c['ci95'][0]:.1f}, {c['ci95'][1]:.1f}]", c["verdict"]]
                           for c in claims]) + [""]
    return "\n".join(lines)


def write_rs_grid(results: dict, out_dir: str, header: dict, stem: str = "rs_grid") -> dict:
    """Write `<stem>.md` (the 6×6 TSR and MXD tables with intervals, and each cell against its model's
    R_s^e = 0 cell), `<stem>.csv` (one line per cell) and `<stem>.json` (the matrices, and every evaluated
    cell's whole summary, which `merge_rs_grids` reads); returns {"md", "csv", "json"} → path."""
    _check_header(header)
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
    _write_csv(paths["csv"], header, columns, rows)
    cells = [{"rs_train": t, "rs_eval": e, "summary": s} for (t, e), s in sorted(results.items())]
    _write_json(paths["json"], {"header": header, "rs_train": R_S_VALUES, "rs_eval": R_S_VALUES, **grid,
                                "vs_e0": paired, "claims": rs_claims(results), "cells": cells})
    return paths


def merge_rs_grids(grids: dict, command: str) -> tuple[dict, dict]:
    """merge_results over rs_grid.json files of `--rs_grid` runs (`grids`: file name → parsed JSON),
    e.g. one R_s^t model per CPU core; (results, header) for `write_rs_grid`."""
    for name, grid in grids.items():
        if "cells" not in grid:
            raise ValueError(f"{name} keeps no per-cell summaries (written before they were kept): rerun its --rs_grid")
    return merge_results({name: (g["header"], grid_results(g)) for name, g in grids.items()}, command, "grid")


# ---- teacher check -------------------------------------------------------------------------------
# The teacher is ready to distil when, on gap and on step tiles at difficulty 0.5, MXD ≥ 0.8 and
# TSR ≥ 70% (the reproduction issue's target).
TEACHER_CHECK_TILES = (("gap", 0.5), ("step", 0.5))
TEACHER_TARGETS = {"MXD": 0.8, "TSR": 70.0}


def teacher_check_rows(results: dict) -> list[dict]:
    """results: terrain type → summarize() of the teacher on those tiles. One row per terrain with
    each target metric's mean and whether it meets its target (NaN, no finished episode, fails)."""
    rows = []
    for terrain, difficulty in TEACHER_CHECK_TILES:
        overall = results[terrain]["overall"]
        row = {"terrain": terrain, "difficulty": difficulty, "episodes": overall["num_episodes"]}
        for metric, target in TEACHER_TARGETS.items():
            mean = overall[metric]["mean"]
            row[metric] = mean
            row[f"{metric}_met"] = _finite(mean) and mean >= target
        rows.append(row)
    return rows


def write_teacher_check(results: dict, out_dir: str, header: dict, stem: str = "teacher_check") -> dict:
    """`<stem>.md` and `.json` in out_dir; returns {"md", "json"} → path and "passed"."""
    _check_header(header)
    os.makedirs(out_dir, exist_ok=True)
    rows = teacher_check_rows(results)
    passed = all(row[f"{m}_met"] for row in rows for m in TEACHER_TARGETS)
    targets = ", ".join(f"{m} ≥ {t:g}{' %' if m == 'TSR' else ''}" for m, t in TEACHER_TARGETS.items())
    lines = _md_header("Teacher check", header)
    lines += _md_grid(["terrain", "difficulty", "episodes", *TEACHER_TARGETS],
                      [[row["terrain"], str(row["difficulty"]), str(row["episodes"])]
                       + [f"{_cell(m, row[m], None)}{'' if row[f'{m}_met'] else ' ✗'}" for m in TEACHER_TARGETS]
                       for row in rows])
    lines += ["", f"Targets: {targets} on each terrain: {'met' if passed else 'not met'} (✗ marks a miss)."]
    paths = {ext: os.path.join(out_dir, f"{stem}.{ext}") for ext in ("md", "json")}
    with open(paths["md"], "w") as f:
        f.write("\n".join(lines) + "\n")
    _write_json(paths["json"], {"header": header, "targets": TEACHER_TARGETS, "rows": rows, "passed": passed,
                                "summaries": results})
    return {**paths, "passed": passed}
