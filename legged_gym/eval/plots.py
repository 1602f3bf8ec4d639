"""Figures: the paper's two R_s cross-evaluation plots and training curves from TensorBoard events.

Matplotlib runs on the Agg backend (files only, no display).
"""

import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tensorboard.backend.event_processing import event_accumulator  # noqa: E402

from legged_gym.eval.tables import R_S_VALUES, rs_grid  # noqa: E402

REWARD_TAG = "Train/mean_reward"
EXPORT_TAGS = (REWARD_TAG, "Episode/terrain_level", "Episode/goals_reached", "Loss/adaptation")


# ---- R_s cross-evaluation ----------------------------------------------------------------------
def plot_rs(results: dict, out_dir: str) -> dict:
    """The paper's two figures from the R_s grid results ((R_s^t, R_s^e) → summarize() dict):
    TSR (%) and MXD against R_s^e, one line per R_s^t, MXD with a ±std band. Cells not evaluated
    are gaps. Returns {"TSR": path, "MXD": path} (`rs_tsr.png`, `rs_mxd.png`)."""
    os.makedirs(out_dir, exist_ok=True)
    grid = rs_grid(results)
    x = np.array(R_S_VALUES)
    labels = {"TSR": "traversal success rate (%)", "MXD": "mean normalised x-displacement"}
    paths = {}
    for metric, ylabel in labels.items():
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for i, rs_t in enumerate(R_S_VALUES):
            mean = np.array(grid[metric]["mean"][i])
            (line,) = ax.plot(x, mean, marker="o", label=f"$R_s^t$ = {rs_t:.1f} m")
            if metric == "MXD":
                std = np.array(grid[metric]["std"][i])
                ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.15)
        ax.set(xlabel="$R_s^e$ (m)", ylabel=ylabel, xticks=x)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        paths[metric] = os.path.join(out_dir, f"rs_{metric.lower()}.png")
        fig.savefig(paths[metric], dpi=150)
        plt.close(fig)
    return paths


# ---- TensorBoard scalars -----------------------------------------------------------------------
def read_scalars(run_dirs, tags=EXPORT_TAGS) -> dict:
    """{tag: (steps, values)} for the tags present in the event files of `run_dirs` (one run folder,
    or a resumed run's folders oldest first); tags never logged are absent. Steps are sorted; a step
    logged twice (a run resumed from an earlier checkpoint) keeps the later run's value."""
    latest = {}
    for run_dir in [run_dirs] if isinstance(run_dirs, str) else run_dirs:
        acc = event_accumulator.EventAccumulator(run_dir, size_guidance={event_accumulator.SCALARS: 0})
        acc.Reload()
        available = set(acc.Tags().get("scalars", ()))
        for tag in tags:
            if tag in available:
                for e in sorted(acc.Scalars(tag), key=lambda e: (e.step, e.wall_time)):
                    latest.setdefault(tag, {})[e.step] = e.value
    out = {}
    for tag in tags:
        if tag in latest:
            steps = np.array(sorted(latest[tag]), dtype=np.int64)
            out[tag] = (steps, np.array([latest[tag][s] for s in steps], dtype=np.float64))
    return out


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


def plot_training_curves(runs: dict, out_png: str, out_csv: str, tag: str = REWARD_TAG, window: int = 100):
    """The paper's training figure: `tag` of several runs ({label: run folder(s)}) against the
    iteration, as a moving average (window 100) over the faint raw curve; the same curves go to
    `out_csv` (run, step, value, moving average). A run without the tag raises KeyError."""
    curves = {}
    for label, run_dirs in runs.items():
        scalars = read_scalars(run_dirs, (tag,))
        if tag not in scalars:
            raise KeyError(f"{label} ({run_dirs}) has no scalar {tag!r}")
        curves[label] = scalars[tag]
    for p in (out_png, out_csv):
        os.makedirs(os.path.dirname(os.path.abspath(p)), exist_ok=True)
    _plot_curves(out_png, curves, tag, window)
    _write_curve_csv(out_csv, curves, window)


def export_scalars(run_dirs, out_dir: str, tags=EXPORT_TAGS, window: int = 100) -> dict:
    """Each tag present in the run's events (one folder, or a resumed run's folders oldest first)
    → `<tag, '/' → '_'>.csv` and `.png` in out_dir. Returns {tag: (csv path, png path)}; tags the
    run did not log are skipped (absent)."""
    os.makedirs(out_dir, exist_ok=True)
    written = {}
    last = run_dirs if isinstance(run_dirs, str) else run_dirs[-1]
    name = os.path.basename(os.path.normpath(last))
    for tag, curve in read_scalars(run_dirs, tags).items():
        stem = os.path.join(out_dir, tag.replace("/", "_"))
        _write_curve_csv(stem + ".csv", {name: curve}, window)
        _plot_curves(stem + ".png", {name: curve}, tag, window)
        written[tag] = (stem + ".csv", stem + ".png")
    return written
