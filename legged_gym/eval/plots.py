"""Figures: the paper's two R_s cross-evaluation plots and training curves from TensorBoard events.

Matplotlib runs on the Agg backend (files only, no display).
"""

import csv
import lzma
import os
import shutil
import struct
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402
from tensorboard.backend.event_processing import event_accumulator  # noqa: E402

from legged_gym.eval.tables import R_S_VALUES, rs_grid  # noqa: E402
from legged_gym.runs.checkpoints import episode_iterations, leg_starts  # noqa: E402
from legged_gym.sensors.remote_camera import mean_offset_norm  # noqa: E402

REWARD_TAG = "Train/mean_reward"
EXPORT_TAGS = (REWARD_TAG, "Episode/terrain_level", "Episode/goals_reached", "Loss/adaptation")


# ---- R_s cross-evaluation ----------------------------------------------------------------------
RS_LABELS = {"TSR": "traversal success rate (%)", "MXD": "mean normalised x-displacement"}


def _rs_lines(ax, grid: dict, metric: str, x: np.ndarray, linestyle: str = "-", labelled: bool = True):
    """One line per evaluated R_s^t over x (a colour per R_s^t), with its cells' 95% tile-bootstrap band."""
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, rs_t in enumerate(R_S_VALUES):
        mean = np.array(grid[metric]["mean"][i], dtype=float)
        if np.isnan(mean).all():
            continue
        color = colors[i % len(colors)]
        ax.plot(x, mean, marker="o", markersize=3, linestyle=linestyle, color=color,
                label=f"$R_s^t$ = {rs_t:.1f} m" if labelled else None)
        low, high = (np.array(grid[metric][s][i], dtype=float) for s in ("ci_low", "ci_high"))
        ax.fill_between(x, low, high, color=color, alpha=0.12, linewidth=0)


def plot_rs(results: dict, out_dir: str) -> dict:
    """The paper's two figures from the R_s grid results ((R_s^t, R_s^e) → summarize() dict):
    TSR (%) and MXD against R_s^e, one line per R_s^t with its 95% interval band. Cells not
    evaluated are gaps; rows not evaluated are left out. Returns {"TSR": path, "MXD": path}
    (`rs_tsr.png`, `rs_mxd.png`)."""
    os.makedirs(out_dir, exist_ok=True)
    grid = rs_grid(results)
    x = np.array(R_S_VALUES)
    paths = {}
    for metric, ylabel in RS_LABELS.items():
        fig, ax = plt.subplots(figsize=(5, 3.6))
        _rs_lines(ax, grid, metric, x)
        ax.set(xlabel="$R_s^e$ (m)", ylabel=ylabel, xticks=x)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        paths[metric] = os.path.join(out_dir, f"rs_{metric.lower()}.png")
        fig.savefig(paths[metric], dpi=150)
        plt.close(fig)
    return paths


def plot_rs_displacement(grids: dict, path: str) -> str:
    """TSR and MXD against the exo camera's mean actual displacement (m) instead of the law's R, so
    grids evaluated under different sphere laws read on one scale: `grids` maps a label → (results,
    sphere law); a colour per R_s^t, a line style per grid (solid, dashed, dotted in the order given),
    95% interval bands."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    styles = ("-", "--", ":", "-.")
    for k, (results, law) in enumerate(grids.values()):
        grid = rs_grid(results)
        x = np.array([mean_offset_norm(r, law) for r in R_S_VALUES])
        for ax, metric in zip(axes, RS_LABELS, strict=True):
            _rs_lines(ax, grid, metric, x, styles[k % len(styles)], labelled=k == 0)
    for ax, ylabel in zip(axes, RS_LABELS.values(), strict=True):
        ax.set(xlabel="mean displacement of the remote camera at $R_s^e$ (m)", ylabel=ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, title="colour", title_fontsize=7)
    axes[1].legend([Line2D([], [], color="black", linestyle=styles[k % len(styles)]) for k in range(len(grids))],
                   list(grids), fontsize=7, title="line", title_fontsize=7)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


# ---- TensorBoard scalars -----------------------------------------------------------------------
def read_scalars(run_dirs, tags=None) -> dict:
    """{tag: (steps, values)} for the tags (None: every scalar) present in the event files of `run_dirs`
    (one run folder, or a resumed run's folders oldest first); tags never logged are absent. Steps are
    sorted; a step logged twice (a run resumed from an earlier checkpoint) keeps the later run's value.
    The event files are read once here: the curves, the exports and the cost all take its result. An
    event file may be xz-compressed (``events.out.tfevents.*.xz``, as the training legs under
    results/curves/ are committed: a sixth of the size)."""
    latest = {}
    with tempfile.TemporaryDirectory() as scratch:
        for i, run_dir in enumerate([run_dirs] if isinstance(run_dirs, str) else run_dirs):
            events_dir = _plain_events(run_dir, os.path.join(scratch, str(i)))
            for name in sorted(os.listdir(events_dir)):
                cut = cut_record_bytes(os.path.join(events_dir, name)) if name.startswith("events.out") else 0
                if cut:
                    print(f"warning: {os.path.join(run_dir, name)} ends in a cut record ({cut} B): its scalars are "
                          "read up to the last whole one (a run still writing, or a copy cut short)", file=sys.stderr)
            acc = event_accumulator.EventAccumulator(events_dir, size_guidance={event_accumulator.SCALARS: 0})
            acc.Reload()
            available = acc.Tags().get("scalars", ())
            for tag in available if tags is None else [t for t in tags if t in available]:
                for e in sorted(acc.Scalars(tag), key=lambda e: (e.step, e.wall_time)):
                    latest.setdefault(tag, {})[e.step] = e.value
    out = {}
    for tag, values in latest.items():
        steps = np.array(sorted(values), dtype=np.int64)
        out[tag] = (steps, np.array([values[s] for s in steps], dtype=np.float64))
    return out


def cut_record_bytes(path: str) -> int:
    """The bytes after an event file's last whole record (0 for a whole file). A record is its data's length
    (8 B), the length's checksum (4 B), the data and its checksum (4 B); TensorBoard stops at a cut one
    without a word, so a file still being written, or copied short, would read as a shorter run."""
    size, at = os.path.getsize(path), 0
    with open(path, "rb") as f:
        while size - at >= 12:
            f.seek(at)
            (length,) = struct.unpack("<Q", f.read(8))
            if at + 16 + length > size:
                break
            at += 16 + length
    return size - at


def _plain_events(run_dir: str, scratch: str) -> str:
    """`run_dir`, or, where it holds xz-compressed event files, `scratch` with every event file of it
    uncompressed (TensorBoard reads only plain ones)."""
    names = [n for n in os.listdir(run_dir) if n.startswith("events.out.tfevents")]
    if not any(n.endswith(".xz") for n in names):
        return run_dir
    os.makedirs(scratch)
    for name in names:
        source, target = os.path.join(run_dir, name), os.path.join(scratch, name.removesuffix(".xz"))
        try:
            with (lzma.open if name.endswith(".xz") else open)(source, "rb") as f, open(target, "wb") as out:
                shutil.copyfileobj(f, out)
        except (lzma.LZMAError, EOFError) as err:
            raise ValueError(f"{source}: not a whole xz-compressed event file ({err})") from err
    return scratch


COST_TAGS = ("Perf/collection_time", "Perf/learning_time", "Perf/total_fps")
LAST_TAGS = ("Episode/terrain_level", "Episode/goals_reached", "Loss/action")


# A resume restarts every env's episode at once, so the episodes that end next are the early ones: goals
# reached falls to about 1% at a resumed leg's first iteration and is back at its plateau about 1.4 episode
# lengths later (the released-law legs, results/curves/released_legs/). Two are left out of the last readings.
SETTLE_EPISODES = 2


def training_cost(scalars: dict, leg_starts=(), episode_iterations: float = 0.0) -> dict:
    """What a training cost and where it ended, from its scalars (read_scalars of one folder, or of a
    resumed run's folders oldest first): GPU minutes (train.py's collection + update time per iteration,
    summed, so a leg's start-up and the time between legs are left out), the mean collection and update
    seconds per iteration, the mean env-steps/s, and the mean over the last 10 iterations of the terrain
    level, goals reached and (a student's) action loss. Those last 10 leave out the SETTLE_EPISODES episode
    lengths (`episode_iterations` each) after each later leg's start (`leg_starts`, runs.checkpoints), and
    `last_10_iterations` says which they are. A run that logged no timing raises KeyError."""
    missing = [tag for tag in COST_TAGS if tag not in scalars]
    if missing:
        raise KeyError(f"no scalar {missing[0]!r}")
    steps, collection = scalars["Perf/collection_time"]
    learning = scalars["Perf/learning_time"][1]
    settle, settling = int(np.ceil(SETTLE_EPISODES * episode_iterations)), np.zeros(steps.size, dtype=bool)
    for start in leg_starts:
        settling |= (steps >= start) & (steps < start + settle)
    last = steps[~settling][-10:]
    return {"iterations": int(steps.size), "gpu_minutes": float((collection + learning).sum() / 60),
            "collection_s": float(collection.mean()), "update_s": float(learning.mean()),
            "env_steps_per_s": float(scalars["Perf/total_fps"][1].mean()),
            "last_10_iterations": [int(last[0]), int(last[-1])] if last.size else None,
            "last_10": {tag: float(scalars[tag][1][np.isin(scalars[tag][0], last)].mean())
                        for tag in LAST_TAGS if tag in scalars}}


def chain_cost(chain: list, scalars: dict) -> dict:
    """training_cost of a run's legs (resume_chain's folders, oldest first, and their read_scalars), where
    its later legs started and its episode length read from their config.json files (a run of one leg needs
    none)."""
    starts = leg_starts(chain)
    return training_cost(scalars, starts, episode_iterations(chain[-1]) if starts else 0.0)


def moving_average(values: np.ndarray, window: int = 100) -> np.ndarray:
    """Trailing mean over the last `window` values; the first window-1 points average what exists."""
    values = np.asarray(values, dtype=np.float64)
    c = np.concatenate([[0.0], np.cumsum(values)])
    i = np.arange(1, values.size + 1)
    lo = np.maximum(i - window, 0)
    return (c[i] - c[lo]) / (i - lo)


def _write_curve_csv(path: str, curves: dict, window: int):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "step", "value", f"moving_average_{window}"])
        for run, (steps, values) in curves.items():
            for s, v, m in zip(steps, values, moving_average(values, window)):
                w.writerow([run, int(s), v, m])


def _plot_curves(path: str, curves: dict, tag: str, window: int):
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for run, (steps, values) in curves.items():
        (line,) = ax.plot(steps, moving_average(values, window), label=run)
        ax.plot(steps, values, color=line.get_color(), alpha=0.15, linewidth=0.8)
    ax.set(xlabel="iteration", ylabel=f"{tag} (moving average {window})")
    ax.grid(alpha=0.3)
    if len(curves) > 1:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def plot_training_curves(scalars_of: dict, out_png: str, out_csv: str, tag: str = REWARD_TAG, window: int = 100):
    """The paper's training figure: `tag` of several runs ({label: their read_scalars}) against the
    iteration, as a moving average (window 100) over the faint raw curve; the same curves go to
    `out_csv` (run, step, value, moving average). A run without the tag raises KeyError."""
    curves = {}
    for label, scalars in scalars_of.items():
        if tag not in scalars:
            raise KeyError(f"{label} has no scalar {tag!r}")
        curves[label] = scalars[tag]
    for p in (out_png, out_csv):
        os.makedirs(os.path.dirname(os.path.abspath(p)), exist_ok=True)
    _plot_curves(out_png, curves, tag, window)
    _write_curve_csv(out_csv, curves, window)


def export_scalars(scalars: dict, name: str, out_dir: str, tags=EXPORT_TAGS, window: int = 100) -> dict:
    """Each of `tags` present in a run's scalars (read_scalars) → `<tag, '/' → '_'>.csv` and `.png` in
    out_dir, the curve named `name`. Returns {tag: (csv path, png path)}; tags the run did not log are
    skipped (absent)."""
    os.makedirs(out_dir, exist_ok=True)
    written = {}
    for tag in (t for t in tags if t in scalars):
        curve = scalars[tag]
        stem = os.path.join(out_dir, tag.replace("/", "_"))
        _write_curve_csv(stem + ".csv", {name: curve}, window)
        _plot_curves(stem + ".png", {name: curve}, tag, window)
        written[tag] = (stem + ".csv", stem + ".png")
    return written
