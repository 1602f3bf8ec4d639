"""What every result table shares: the header every file carries, how cells and Markdown tables are written,
strict JSON and commented CSV, and the merge of tables written by separate runs into one."""

import csv
import json
import math
import re

from legged_gym.eval.metrics import summarize_runs
from legged_gym.eval.protocols import PROTOCOLS

REQUIRED_HEADER_KEYS = ("card", "checkpoints", "command")
# What every table reads of a cell's summary (metrics.summarize_runs), in results old and new.
SUMMARY_KEYS = ("overall", "num_unfinished")
MISSING = "—"


def finite(x) -> bool:
    return x is not None and not (isinstance(x, float) and math.isnan(x))


def md_cell(metric: str, mean, std) -> str:
    """Markdown cell in the paper's style: "m ± s", TSR as "m %" (the paper gives TSR no std)."""
    if not finite(mean):
        return MISSING
    if metric == "TSR":
        return f"{mean:.2f} %"
    return f"{mean:.2f} ± {std:.2f}" if finite(std) else f"{mean:.2f}"


def md_grid(labels: list[str], rows) -> list[str]:
    """A markdown table: the header line of `labels`, its rule, then a line per row of cells."""
    def line(cells):
        return "| " + " | ".join(cells) + " |"
    return [line(labels), "|" + "---|" * len(labels)] + [line(cells) for cells in rows]


def md_header(title: str, header: dict) -> list[str]:
    lines = [f"# {title}", ""]
    for k, v in header.items():
        lines.append(f"- {k}: {v if isinstance(v, str) else json.dumps(v)}")
    return lines + [""]


def check_header(header: dict):
    missing = [k for k in REQUIRED_HEADER_KEYS if k not in header]
    if missing:
        raise ValueError(f"result header lacks {missing} (needs {REQUIRED_HEADER_KEYS})")


def check_source_header(header) -> None:
    """ValueError, naming the key, where the header of a result file read back (--merge, --rs_displacement,
    --seed_spread) lacks what they read or compare: REQUIRED_HEADER_KEYS (check_header), a path per
    checkpoint, a protocol of eval.protocols (an unknown one would merge or plot as if it were one), a whole
    seed and a list of merged sources where it has them."""
    check_header(header)
    if not isinstance(header["checkpoints"], dict):
        raise ValueError(f"header.checkpoints is a {type(header['checkpoints']).__name__}, not a JSON object of models")
    for model, info in header["checkpoints"].items():
        if not isinstance(info, dict) or "path" not in info:
            raise ValueError(f"header.checkpoints.{model} names no checkpoint (no 'path')")
    if header.get("protocol") not in PROTOCOLS:
        what = f"header.protocol is {header['protocol']!r}, not" if "protocol" in header else "header has no protocol,"
        raise ValueError(f"{what} one of evaluate.py's protocols ({', '.join(sorted(PROTOCOLS))})")
    if not isinstance(header.get("seed", 0), int) or isinstance(header.get("seed"), bool):
        raise ValueError(f"header.seed is {header['seed']!r}, not a whole number")
    if not isinstance(header.get("merged_from", []), list):
        raise ValueError(f"header.merged_from is a {type(header['merged_from']).__name__}, not a list of sources")


def entry_fault(entry, keys) -> str | None:
    """Why `entry` (a row or a cell read back) is no JSON object holding `keys`, or None."""
    if not isinstance(entry, dict):
        return "not a JSON object"
    return next((f"no {key!r}" for key in keys if key not in entry), None)


def check_summary(where: str, summary) -> None:
    """ValueError unless `summary` (a row's or a cell's, at `where`) is a summary of evaluate.py: a JSON object
    with SUMMARY_KEYS, its "overall" block an object."""
    if not isinstance(summary, dict):
        raise ValueError(f"{where} is a {type(summary).__name__}, not a summary of evaluate.py")
    missing = [key for key in SUMMARY_KEYS if key not in summary]
    if missing or not isinstance(summary["overall"], dict):
        what = f"no {missing[0]!r}" if missing else "its 'overall' is no JSON object"
        raise ValueError(f"{where} is not a summary of evaluate.py ({what})")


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


def write_json(path: str, obj):
    """Strict, indented JSON with every list of numbers on one line (the runs' per-tile sums stay compact)."""
    text = json.dumps(_json_safe(obj), indent=2, allow_nan=False, ensure_ascii=False)
    with open(path, "w") as f:
        f.write(_NUMBER_LIST.sub(lambda m: "[" + ", ".join(x.rstrip(",") for x in m.group(0)[1:-1].split()) + "]",
                                 text))
        f.write("\n")


def write_csv(path: str, header: dict, columns: list[str], rows: list[list]):
    with open(path, "w", newline="") as f:
        for k, v in header.items():
            f.write(f"# {k}: {v if isinstance(v, str) else json.dumps(v)}\n")
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if not finite(v) else v for v in r])


# Settings that make tables written by separate runs one comparison; "assignments" (evaluate.py --set)
# is in a header only where some were given.
MERGE_KEYS = ("card", "protocol", "num_envs", "steps", "seed", "quick", "sphere_law", "assignments")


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
    merged = {"card": first["card"], "command": command,
              **{k: first.get(k) for k in MERGE_KEYS[1:] if k != "assignments" or k in first},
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
        first, *others = map(_evaluated_under, metas)
        differ = sorted({k for other in others for k in first.keys() & other.keys() if first[k] != other[k]})
        if differ:
            raise ValueError(f"{where}, evaluated under different settings ({', '.join(differ)}): the runs of "
                             "one cell share all but their env seed")
        pooled["meta"] = {**{k: v for k, v in metas[0].items() if k != "env_steps_per_s"},
                          "env_seeds": [run["env_seed"] for run in pooled["runs"]],
                          "wall_s": sum(meta["wall_s"] for meta in metas)}
    return pooled


# Env-wide settings that depend on how cells were packed into one env (a block of worlds per condition),
# not on the cell: the cell's own values are its meta's rd_mode, rs_eval and num_envs (per block).
PACKING_SETTINGS = ("num_envs", "depth.dropout_mode", "depth.sphere_radius")


def _evaluated_under(meta: dict) -> dict:
    """What a part of a cell was evaluated under, flat ("domain_rand.friction_law"): its settings but the
    env seed and the packing, with the cell's own condition; a key a part lacks (written before the key
    existed) is not compared, except the friction law, which was "contact" before it was a setting."""
    settings = {k: v for k, v in (meta.get("settings") or {}).items() if k != "seed"}
    flat = {f"{section}.{k}": v for section in ("domain_rand", "depth") for k, v in settings.pop(section, {}).items()}
    cell = {f"cell.{k}": meta[k] for k in ("rd_mode", "rs_eval", "num_envs") if k in meta}
    out = {"domain_rand.friction_law": "contact", **settings, **flat, **cell}
    return {k: v for k, v in out.items() if k not in PACKING_SETTINGS}


def _key_label(key) -> str:
    return f"cell R_s^t = {key[0]}, R_s^e = {key[1]}" if isinstance(key, tuple) else f"row {key}"
