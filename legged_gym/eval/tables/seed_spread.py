"""How much the comparison table moves with the terrain seed: one table per seed, row by row."""

import math
import os

from legged_gym.eval.tables.comparison import COMPARISON_ROWS, PAPER_COMPARISON
from legged_gym.eval.tables.core import MISSING, check_header, finite, md_grid, md_header, write_json

SPREAD_METRICS = ("TSR", "MXD", "AER")
SPREAD_KEYS = ("card", "protocol", "num_envs", "steps", "quick", "sphere_law")  # equal across the seeds


def seed_spread(tables: dict, command: str) -> tuple[dict, dict]:
    """How much a table moves with the terrain seed (each seed draws other tiles and other episodes):
    `tables` maps a file name → the parsed comparison.json of one seed, all of one protocol and the
    same checkpoints. Returns ({row key: {metric: {"seeds", "per_seed", "mean", "std", "min", "max",
    "paper"}}}, header); std is the sample std across seeds. A row no seed evaluated is left out; a seed
    without a row's value (the row not evaluated, or a mean that is null) has None in per_seed, and the
    statistics are None then, as a spread over some of the seeds would not compare with the others'. A
    ValueError when the tables differ in a SPREAD_KEYS setting or a checkpoint, repeat a seed, or are fewer
    than two."""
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
        if header.get("seed") is None:  # a spread is keyed by the seed each table was run with
            raise ValueError(f"{name} records no seed in its header")
        if header["seed"] in by_seed:
            raise ValueError(f"seed {header['seed']} is in both {by_seed[header['seed']][0]} and {name}")
        by_seed[header["seed"]] = (name, {row["key"]: row["summary"] for row in table["rows"] if row["summary"]})
    seeds = sorted(by_seed)
    spread = {}
    for row in COMPARISON_ROWS:
        summaries = [by_seed[s][1].get(row.key) for s in seeds]
        if not any(summaries):
            continue
        spread[row.key] = {}
        for metric in SPREAD_METRICS:
            values = [_mean(summary, metric) for summary in summaries]
            paper = PAPER_COMPARISON[row.key][metric]
            spread[row.key][metric] = {"seeds": seeds, "per_seed": values, **_statistics(values),
                                       "paper": None if paper is None else paper[0]}
    header = {"card": first["card"], "command": command, **{k: first.get(k) for k in SPREAD_KEYS[1:]}, "seeds": seeds,
              "sources": [{"seed": s, "file": by_seed[s][0], "command": tables[by_seed[s][0]]["header"]["command"]}
                          for s in seeds], "checkpoints": first["checkpoints"]}
    return spread, header


def _mean(summary: dict | None, metric: str) -> float | None:
    """A seed's mean of `metric` in a row's summary; None without the row, or where the mean is null (NaN:
    no finished episode)."""
    mean = summary["overall"][metric]["mean"] if summary else None
    return mean if finite(mean) else None


def _statistics(values: list) -> dict:
    """{"mean", "std", "min", "max"} across the seeds' values, each None unless every seed has one."""
    if None in values:
        return dict.fromkeys(("mean", "std", "min", "max"))
    mean = sum(values) / len(values)
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
    return {"mean": mean, "std": std, "min": min(values), "max": max(values)}


def seed_spread_markdown(spread: dict, header: dict) -> str:
    """Per metric, each row's mean under every seed, their mean ± std and range, and the paper's figure
    (in bold where it lies outside the seeds' range); "—" where a seed has no value."""
    lines = md_header("Comparison table across terrain seeds", header)
    rows = [row for row in COMPARISON_ROWS if row.key in spread]
    for metric in SPREAD_METRICS:
        digits = 1 if metric == "TSR" else 2
        seeds = header["seeds"]
        labels = ["Model", "RD (val.)"] + [f"seed {s}" for s in seeds] + ["mean ± std", "range", "paper"]
        cells = []
        for row in rows:
            m = spread[row.key][metric]
            paper = MISSING if m["paper"] is None else f"{m['paper']:.{digits}f}"
            if m["paper"] is not None and m["mean"] is not None and not m["min"] <= m["paper"] <= m["max"]:
                paper = f"**{paper}**"
            across = [MISSING] * 2 if m["mean"] is None else [f"{m['mean']:.{digits}f} ± {m['std']:.{digits}f}",
                                                              f"{m['max'] - m['min']:.{digits}f}"]
            cells.append([row.model, row.rd_val] + [MISSING if v is None else f"{v:.{digits}f}" for v in m["per_seed"]]
                         + across + [paper])
        lines += [f"## {metric}", ""] + md_grid(labels, cells) + [""]
    lines.append("range: the largest minus the smallest of the seeds' means; the paper's figure in bold where it "
                 "lies outside them.")
    return "\n".join(lines) + "\n"


def write_seed_spread(spread: dict, out_dir: str, header: dict, stem: str = "seed_spread") -> dict:
    """Write `<stem>.md` and `<stem>.json`; returns {"md", "json"} → path."""
    check_header(header)
    os.makedirs(out_dir, exist_ok=True)
    paths = {ext: os.path.join(out_dir, f"{stem}.{ext}") for ext in ("md", "json")}
    with open(paths["md"], "w") as f:
        f.write(seed_spread_markdown(spread, header))
    write_json(paths["json"], {"header": header, "rows": spread})
    return paths
