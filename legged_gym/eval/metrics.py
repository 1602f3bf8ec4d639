"""The paper's evaluation metrics, as pure functions of an `EpisodeSet`.

Every metric returns (mean, std). Standard deviations are population ones (ddof = 0): over
finished episodes for AER, TSR, MXD and the ADT reference quantity, over env-steps for MEV, over
disconnection spells for ADT. With nothing to average (no finished episode, no spell) both are NaN,
never 0, so an empty evaluation cannot pass for a perfect or a failed one.

Only finished episodes enter (see `episodes.py`): an episode still running at the evaluation's
horizon (1500 steps) is left out of every metric.
"""

import numpy as np

from legged_gym.eval.episodes import EpisodeSet
from terrain import TerrainType

# The four evaluation terrains (the paper's hurdles, steps, gaps and parkours), in the paper's order.
EVAL_TERRAINS = (TerrainType.HURDLE, TerrainType.STEP, TerrainType.GAP, TerrainType.PARKOUR)
METRICS = ("AER", "TSR", "TSR_goal", "MXD", "MEV", "ADT", "ADT_reference", "MEV_reference", "TSR_reference")
# The released evaluate.py's deques of ended episodes and of falls (maxlen).
REFERENCE_EPISODE_WINDOW = 1000


def _mean_std(x: np.ndarray) -> tuple[float, float]:
    if x.size == 0:
        return float("nan"), float("nan")
    x = np.asarray(x, dtype=np.float64)
    return float(x.mean()), float(x.std())


def aer(ep: EpisodeSet) -> tuple[float, float]:
    """Average episode reward: mean over finished episodes of the episode's summed reward.

    The sum is of the per-step reward as recorded, i.e. the env's total reward, already scaled by
    dt and clipped (only-positive) as in training. No finished episode → NaN.
    """
    return _mean_std(ep.reward_sum)


def tsr(ep: EpisodeSet) -> tuple[float, float]:
    """Traversal success rate, in %: share of finished episodes not ended by a failure termination.

    Failure = fall / flip. An episode ended by the time-out (including a robot standing still until
    it) or by reaching the last goal is a success; std is that of the 0/100 success indicator.
    No finished episode → NaN.
    """
    return _mean_std(_success(ep))


def _success(ep: EpisodeSet) -> np.ndarray:
    return 100.0 * ~ep.failed


def tsr_goal(ep: EpisodeSet) -> tuple[float, float]:
    """Stricter success rate, in %: share of finished episodes that reached every waypoint
    (goal index = num_goals, i.e. all 8 goals of the tile, the last one included) without failing.

    A robot that times out before the last goal is a TSR success but not a TSR_goal one.
    No finished episode → NaN.
    """
    return _mean_std(_goal_success(ep))


def _goal_success(ep: EpisodeSet) -> np.ndarray:
    return 100.0 * ((ep.goal_index >= ep.num_goals) & ~ep.failed)


def mxd(ep: EpisodeSet) -> tuple[float, float]:
    """Mean x-displacement, normalised to [0, 1]: mean over finished episodes of
    min(g, num_goals − 1) / (num_goals − 1), g = goals reached (the goal index at the last step).

    With 8 goals per tile (goal 0 at the end of the start platform, 6 obstacle goals, a final
    goal) this is the reference's `cur_goal_idx / 7`, clamped so that reaching all 8 goals also
    gives 1: MXD = 1 once goals 0..6 are reached. A fall after 3 goals gives 3/7, whatever the
    termination. No finished episode → NaN.
    """
    return _mean_std(_waypoint_share(ep))


def _waypoint_share(ep: EpisodeSet) -> np.ndarray:
    return waypoint_share(ep.goal_index, ep.num_goals)


def waypoint_share(goal_index, num_goals: int):
    """An episode's MXD term (arrays too): min(g, num_goals − 1) / (num_goals − 1)."""
    top = num_goals - 1
    return np.minimum(goal_index, top) / top


def waypoints(goal_index: int, num_goals: int) -> str:
    """One episode's waypoints as play.py and sim2sim.py print them, with the MXD they count for
    (MXD's scale ends at the next-to-last waypoint: 7 of 8 is 1.0)."""
    return f"{goal_index}/{num_goals} waypoints (MXD {float(waypoint_share(goal_index, num_goals)):.2f})"


def mev(ep: EpisodeSet) -> tuple[float, float]:
    """Mean edge violation: mean over the env-steps of finished episodes of the number of feet in
    contact on an edge cell (0..4 per step; a foot on an edge counts once per step it is there).

    Computed exactly from the per-step histogram. No env-step → NaN.
    """
    counts = ep.edge_step_hist.sum(axis=0).astype(np.float64)
    n = counts.sum()
    if n == 0:
        return float("nan"), float("nan")
    k = np.arange(counts.size)
    mean = float((k * counts).sum() / n)
    return mean, float(np.sqrt((counts * (k - mean) ** 2).sum() / n))


def adt(ep: EpisodeSet) -> tuple[float, float]:
    """Average disconnection time, in s: mean length of the remote camera's disconnection spells.

    A spell is a maximal run of disconnected steps within one episode, length = steps · dt. A spell
    still open when its episode ends is cut there and counts up to that end; spells of unfinished
    episodes are left out. Under full disconnect the one spell per episode is the whole episode.
    No spell (no remote camera, or no dropout) → NaN.
    """
    return _mean_std(ep.spell_duration)


def adt_reference(ep: EpisodeSet) -> tuple[float, float]:
    """The reference code's "ADT" quantity, in s (labelled as such; not the paper's definition):
    mean over finished episodes of the time since the remote stream's last connection change,
    read at the episode's end. The last spell may be connected or disconnected; without any change
    it is the episode's length (so without dropout this is the mean episode length).
    No finished episode → NaN.
    """
    return _mean_std(ep.time_since_change)


def mev_reference(ep: EpisodeSet) -> tuple[float, float]:
    """The released code's "MEV" quantity (labelled as such): the mean of its deque(maxlen=1000) of
    per-env counts of feet in contact on its x-edge cells, appended for every env at every step, i.e.
    the last 1000 env-steps of the run (about 4 steps of 256 envs, 10 of 96), finished episode or not.
    No window (a per-terrain subset) → NaN."""
    window = ep.reference_edge_window
    return _mean_std(np.array([]) if window is None else window)


def tsr_reference(ep: EpisodeSet) -> tuple[float, float]:
    """TSR as the released evaluate.py counts it: 100 − 100·len(falls)/len(ended), both deques of
    maxlen 1000 (the falls deque keeps the last 1000 falls, the other the last 1000 ended episodes).
    Equal to `tsr` while at most 1000 episodes end; biased beyond. The std is of the 0/100 indicator
    over the ended window, as ours. No finished episode → NaN."""
    ended = min(ep.num_episodes, REFERENCE_EPISODE_WINDOW)
    if ended == 0:
        return float("nan"), float("nan")
    falls = min(int(ep.failed.sum()), REFERENCE_EPISODE_WINDOW)
    p = min(falls / ended, 1.0)
    return 100.0 - 100.0 * p, 100.0 * float(np.sqrt(p * (1.0 - p)))


_FUNCTIONS = {"AER": aer, "TSR": tsr, "TSR_goal": tsr_goal, "MXD": mxd, "MEV": mev, "ADT": adt,
              "ADT_reference": adt_reference, "MEV_reference": mev_reference, "TSR_reference": tsr_reference}


# ---- intervals -----------------------------------------------------------------------------------
def episode_ratios(ep: EpisodeSet) -> dict:
    """metric → (numerator, denominator) per finished episode, so that the metric over any multiset of
    episodes is Σ numerator / Σ denominator: what the bootstrap resamples."""
    one = np.ones(ep.num_episodes)
    return {
        "AER": (ep.reward_sum.astype(np.float64), one),
        "TSR": (_success(ep), one),
        "TSR_goal": (_goal_success(ep), one),
        "MXD": (_waypoint_share(ep), one),
        "MEV": (ep.edge_contacts.astype(np.float64), ep.length_steps.astype(np.float64)),
        "ADT": (ep.spell_sum.astype(np.float64), ep.spell_count.astype(np.float64)),
        "ADT_reference": (ep.time_since_change.astype(np.float64), one),
    }


def bootstrap_intervals(ep: EpisodeSet, resamples: int = 1000, level: float = 0.95, seed: int = 0) -> dict:
    """metric → [low, high]: the percentile interval of a cluster bootstrap that draws the tiles with
    replacement, each drawn tile bringing all of its episodes. The tiles (which obstacles a terrain
    seed draws) are the largest source of variance between evaluations, which a bootstrap over
    episodes alone leaves out; the episodes' own spread is carried by the tiles' means. Resampling the
    episodes within the drawn tiles as well would count that spread twice: on a binomial with no tile
    effect such a two-stage interval covers 99% for a nominal 95%, this one 94%
    (benchmarks/bootstrap_coverage.py; tests/test_eval_metrics.py checks this one's coverage).
    Metrics with no value, or not a per-episode ratio (the released code's windowed MEV and deque
    TSR), are absent."""
    if ep.num_episodes == 0:
        return {}
    _, tile_of = np.unique(ep.tile, return_inverse=True)
    num_tiles = int(tile_of.max()) + 1
    rng = np.random.default_rng(seed)
    drawn = rng.multinomial(num_tiles, np.full(num_tiles, 1.0 / num_tiles), size=resamples)  # (B, tiles)
    weights = drawn[:, tile_of].astype(np.float64)  # (B, episodes): times each episode is drawn
    tail = 100.0 * (1.0 - level) / 2.0
    out = {}
    for name, (num, den) in episode_ratios(ep).items():
        total = weights @ den
        values = (weights @ num)[total > 0] / total[total > 0]
        if values.size:
            out[name] = [float(np.percentile(values, tail)), float(np.percentile(values, 100.0 - tail))]
    return out


def _block(ep: EpisodeSet) -> dict:
    block = {name: dict(zip(("mean", "std"), fn(ep))) for name, fn in _FUNCTIONS.items()}
    for name, interval in bootstrap_intervals(ep).items():
        block[name]["ci95"] = interval
    block.update(num_episodes=ep.num_episodes, num_tiles=int(np.unique(ep.tile).size),
                 num_spells=int(ep.spell_duration.size), num_env_steps=int(ep.edge_step_hist.sum()))
    return block


def summarize(ep: EpisodeSet) -> dict:
    """All metrics, overall and per evaluation terrain.

    Returns {"overall": block, "per_terrain": {"hurdle": block, "step": ..., "gap": ..., "parkour": ...},
    "num_unfinished": int, "num_diverged": int, "dt": float}, block = {metric: {"mean", "std"} for metric in METRICS}
    plus "num_episodes", "num_spells", "num_env_steps". Values are floats, NaN where undefined.
    """
    return {
        "overall": _block(ep),
        "per_terrain": {t.name.lower(): _block(ep.subset(t)) for t in EVAL_TERRAINS},
        "num_unfinished": ep.num_unfinished,
        "num_diverged": ep.num_diverged,
        "dt": ep.dt,
    }
