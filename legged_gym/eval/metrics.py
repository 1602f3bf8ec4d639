"""The paper's evaluation metrics, from the per-tile sums of one or more evaluation runs.

Every metric but the released code's two windowed quantities is a ratio over units, Σ numerator /
Σ denominator (`episode_ratios`), the units being finished episodes (AER, TSR, TSR_goal,
TSR_diverged_as_fall, MXD, ADT_reference), their env-steps (MEV) or their disconnection spells (ADT).
A run reduces to its run statistics (`run_stats`): per tile, the sums of each metric's numerator,
denominator and squared per-unit value, and the counts behind the windowed quantities. A summary is
computed from a list of runs (`summarize_runs`), so one run, the N runs of `evaluate.py --runs N` and
N runs made apart and merged give the same numbers. Per metric:
- mean, std: over the pooled units (std a population one, ddof = 0);
- per_run, run_sd (two runs or more): each run's mean and their sample SD (ddof = 1);
- ci95, se: the 95% percentile interval and the SD of a cluster bootstrap that draws the pooled tiles
  with replacement, each drawn tile bringing all its units (`bootstrap_intervals`); runs step the
  same tiles (one tile seed), so a tile pools the episodes of every run;
- se_paper (overall): the bootstrap SE of one run at the paper's design, 25 tiles (`PAPER_TILES`).
With nothing to average mean and std are NaN, never 0, so an empty evaluation cannot pass for a
perfect or a failed one.

Only finished episodes enter (see `episodes.py`): an episode still running at the evaluation's
horizon (1500 steps) is left out of every metric, and a diverged one of every metric but
TSR_diverged_as_fall, which counts it as a fall.
"""

import math

import numpy as np

from legged_gym.eval.episodes import NUM_FEET, EpisodeSet
from terrain import TerrainType

# The four evaluation terrains (the paper's hurdles, steps, gaps and parkours), in the paper's order.
EVAL_TERRAINS = (TerrainType.HURDLE, TerrainType.STEP, TerrainType.GAP, TerrainType.PARKOUR)
DIVERGED_AS_FALL = "TSR_diverged_as_fall"
RATIO_METRICS = ("AER", "TSR", "TSR_goal", DIVERGED_AS_FALL, "MXD", "MEV", "ADT", "ADT_reference")
WINDOWED_METRICS = ("MEV_reference", "TSR_reference")  # whole-run quantities: no tiles, no interval
METRICS = RATIO_METRICS + WINDOWED_METRICS
# The released evaluate.py's deques of ended episodes and of falls (maxlen).
REFERENCE_EPISODE_WINDOW = 1000
RESAMPLES = 1000  # bootstrap resamples of every interval and SE
# Bins of the contacts' sliding friction for the TSR by friction: the released evaluation's contacts
# span 0.8–1.5 ((μ + 1)/2), the drawn μ itself 0.6–2.0, so the end bins hold what only the latter has.
FRICTION_EDGES = (0.6, 0.8, 1.0, 1.2, 1.5, 2.0)
# Bins of the tiles' difficulty (0..1) for the TSR by terrain and difficulty: where a terrain's failures sit.
DIFFICULTY_EDGES = (0.0, 0.25, 0.5, 0.75, 1.0)
PAPER_TILES = 25  # the paper's design: 256 runs across 25 terrains
_SUMS = ("num", "den", "sq")


def _success(ep: EpisodeSet) -> np.ndarray:
    """TSR's unit value, in %: 100 unless the episode ended by a failure termination (fall / flip). A
    time-out (a robot standing still until it included) or the last goal reached is a success."""
    return 100.0 * ~ep.failed


def _goal_success(ep: EpisodeSet) -> np.ndarray:
    """TSR_goal's, stricter: 100 where the episode reached every waypoint (goal index = num_goals, the
    8th included) without failing; a robot that times out before the last goal is a TSR success only."""
    return 100.0 * ((ep.goal_index >= ep.num_goals) & ~ep.failed)


def _waypoint_share(ep: EpisodeSet) -> np.ndarray:
    """MXD's, in [0, 1]: min(g, num_goals − 1) / (num_goals − 1), g = goals reached at the last step.
    With 8 goals per tile this is the reference's `cur_goal_idx / 7`, clamped so that all 8 goals also
    give 1; a fall after 3 goals gives 3/7, whatever the termination."""
    return waypoint_share(ep.goal_index, ep.num_goals)


def waypoint_share(goal_index, num_goals: int):
    """An episode's MXD term (arrays too): min(g, num_goals − 1) / (num_goals − 1)."""
    top = num_goals - 1
    return np.minimum(goal_index, top) / top


def waypoints(goal_index: int, num_goals: int) -> str:
    """One episode's waypoints as play.py and sim2sim.py print them, with the MXD they count for
    (MXD's scale ends at the next-to-last waypoint: 7 of 8 is 1.0)."""
    return f"{goal_index}/{num_goals} waypoints (MXD {float(waypoint_share(goal_index, num_goals)):.2f})"


def episode_ratios(ep: EpisodeSet) -> dict:
    """metric → (numerator, denominator, squares), one value per finished episode: the metric over any
    multiset of episodes is Σ numerator / Σ denominator and its spread over units Σ squares / Σ
    denominator − mean². AER: the summed per-step reward as recorded (the env's dt-scaled, clipped
    reward). MEV: feet in contact on an edge cell per env-step (0..4, a foot counted once per step it is
    there). ADT: the length of a disconnection spell, a spell still open at the episode's end cut there.
    ADT_reference: the reference code's "ADT" quantity (the time since the remote stream's last change,
    read at the episode's end, connected or not: without a change the episode's length).
    TSR_diverged_as_fall: TSR's, the diverged episodes adding to its denominator (`run_stats`)."""
    one = np.ones(ep.num_episodes)

    def per_episode(x):
        x = np.asarray(x, dtype=np.float64)
        return x, one, x * x

    success = _success(ep)
    return {
        "AER": per_episode(ep.reward_sum), "TSR": per_episode(success), "TSR_goal": per_episode(_goal_success(ep)),
        DIVERGED_AS_FALL: per_episode(success), "MXD": per_episode(_waypoint_share(ep)),
        "MEV": tuple(np.asarray(x, dtype=np.float64) for x in (ep.edge_contacts, ep.length_steps,
                                                               ep.edge_contacts_sq)),
        "ADT": tuple(np.asarray(x, dtype=np.float64) for x in (ep.spell_sum, ep.spell_count, ep.spell_sq)),
        "ADT_reference": per_episode(ep.time_since_change),
    }


def run_stats(ep: EpisodeSet, env_seed: int | None = None, terrain_seed: int | None = None,
              tile_difficulty=None) -> dict:
    """One run's statistics (plain lists, for JSON): its seeds, counts, tiles (every tile with a finished
    or diverged episode, ascending, with its TerrainType value and, given `tile_difficulty` (one value
    per flat tile index), its difficulty), each ratio metric's per-tile sums, and the histogram of the
    released code's MEV window (feet on its x-edges, 0..4, over the last 1000 env-steps of the run)."""
    tile_of_unit = np.concatenate([ep.tile, ep.diverged_tile]).astype(np.int64)
    type_of_unit = np.concatenate([ep.terrain_type, ep.diverged_terrain]).astype(np.int64)
    tiles, first = np.unique(tile_of_unit, return_index=True)
    types = type_of_unit[first]
    if np.unique(np.stack([tile_of_unit, type_of_unit]), axis=1).shape[1] != tiles.size:
        raise ValueError("a tile of two terrain types: tiles must keep their type for the whole evaluation")
    slot = np.searchsorted(tiles, ep.tile)
    sums = {m: {k: np.bincount(slot, weights=a, minlength=tiles.size) for k, a in zip(_SUMS, arrays, strict=True)}
            for m, arrays in episode_ratios(ep).items()}
    sums[DIVERGED_AS_FALL]["den"] += np.bincount(np.searchsorted(tiles, ep.diverged_tile), minlength=tiles.size)
    window = ep.reference_edge_window
    return {"env_seed": env_seed, "terrain_seed": terrain_seed, "dt": ep.dt, "num_unfinished": ep.num_unfinished,
            "num_diverged": ep.num_diverged, "tiles": tiles.tolist(), "tile_types": types.tolist(),
            "tile_difficulties": None if tile_difficulty is None else
            np.asarray(tile_difficulty, dtype=np.float64)[tiles].tolist(),  # unrounded: the bins' edges stay exact
            "sums": {m: {k: v.tolist() for k, v in s.items()} for m, s in sums.items()},
            "friction_bins": _friction_bins(ep),
            "reference_edge_hist": None if window is None else
            np.bincount(np.asarray(window, dtype=np.int64), minlength=NUM_FEET + 1).tolist()}


def _friction_bins(ep: EpisodeSet) -> dict | None:
    """Finished episodes and their TSR successes per FRICTION_EDGES bin of the contacts' friction (values
    beyond the edges in the end bins); None where the friction was not recorded."""
    if ep.friction is None or np.isnan(ep.friction).any():
        return None
    bins = np.digitize(ep.friction, FRICTION_EDGES[1:-1])
    size = len(FRICTION_EDGES) - 1
    return {"episodes": np.bincount(bins, minlength=size).tolist(),
            "successes": np.bincount(bins, weights=~ep.failed, minlength=size).astype(int).tolist()}


def per_friction(runs: list) -> dict | None:
    """TSR (%) and finished episodes per friction bin ("0.6-0.8", …), the runs pooled; None unless
    every run recorded its friction. No interval: a reading of where episodes fail, not a metric."""
    if any(run.get("friction_bins") is None for run in runs):
        return None
    episodes = np.sum([run["friction_bins"]["episodes"] for run in runs], axis=0)
    successes = np.sum([run["friction_bins"]["successes"] for run in runs], axis=0)
    return {f"{low:g}-{high:g}": {"episodes": int(n), "TSR": 100.0 * k / n if n else math.nan}
            for low, high, n, k in zip(FRICTION_EDGES[:-1], FRICTION_EDGES[1:], episodes, successes, strict=True)}


def per_difficulty(runs: list) -> dict | None:
    """TSR (%) and finished episodes per evaluation terrain and DIFFICULTY_EDGES bin of its tiles'
    difficulty ("0-0.25", …; 1.0 in the last bin), the runs pooled from their per-tile TSR sums; None
    unless every run recorded its tiles' difficulty. Like per_friction, a reading, not a metric."""
    if any(run.get("tile_difficulties") is None for run in runs):
        return None
    size = len(DIFFICULTY_EDGES) - 1
    table = {}
    for terrain in EVAL_TERRAINS:
        episodes, successes = np.zeros(size), np.zeros(size)
        for run in runs:
            mask = np.asarray(run["tile_types"]) == int(terrain)
            bins = np.digitize(np.asarray(run["tile_difficulties"])[mask], DIFFICULTY_EDGES[1:-1])
            episodes += np.bincount(bins, weights=np.asarray(run["sums"]["TSR"]["den"])[mask], minlength=size)
            successes += np.bincount(bins, weights=np.asarray(run["sums"]["TSR"]["num"])[mask], minlength=size)
        table[terrain.name.lower()] = {
            f"{low:g}-{high:g}": {"episodes": int(round(n)), "TSR": k / n if n else math.nan}
            for low, high, n, k in zip(DIFFICULTY_EDGES[:-1], DIFFICULTY_EDGES[1:], episodes, successes, strict=True)}
    return table


# ---- pooling -------------------------------------------------------------------------------------
def _pool(runs: list, terrain: int | None = None) -> tuple[np.ndarray, dict]:
    """(tile ids, metric → {num, den, sq} over them): the runs' sums on their tiles of `terrain` (None:
    every tile), added up tile by tile."""
    kept = []
    for run in runs:
        tiles, types = np.asarray(run["tiles"], dtype=np.int64), np.asarray(run["tile_types"], dtype=np.int64)
        kept.append((run, tiles, np.ones(tiles.size, bool) if terrain is None else types == int(terrain)))
    ids = np.unique(np.concatenate([tiles[mask] for _, tiles, mask in kept] + [np.zeros(0, np.int64)]))
    sums = {m: {k: np.zeros(ids.size) for k in _SUMS} for m in RATIO_METRICS}
    for run, tiles, mask in kept:
        slot = np.searchsorted(ids, tiles[mask])
        for m in RATIO_METRICS:
            for k in _SUMS:
                sums[m][k][slot] += np.asarray(run["sums"][m][k], dtype=np.float64)[mask]
    return ids, sums


def _mean_std(num: float, den: float, sq: float) -> tuple[float, float]:
    if den <= 0:
        return float("nan"), float("nan")
    mean = num / den
    return float(mean), float(math.sqrt(max(sq / den - mean * mean, 0.0)))


def _draws(num_tiles: int, draws: int, resamples: int, seed: int) -> np.ndarray:
    """(resamples, num_tiles): how often each tile is drawn when `draws` are drawn with replacement."""
    rng = np.random.default_rng(seed)
    return rng.multinomial(draws, np.full(num_tiles, 1.0 / num_tiles), size=resamples).astype(np.float64)


def _replicates(sums: dict, draws: int, resamples: int, seed: int) -> dict:
    """metric → the bootstrap values of the metric when `draws` tiles are drawn with replacement from
    the tiles of `sums` (replicates with no unit of the metric left out)."""
    num_tiles = next(iter(sums.values()))["den"].size
    if num_tiles == 0:
        return {}
    drawn = _draws(num_tiles, draws, resamples, seed)
    out = {}
    for m, s in sums.items():
        total = drawn @ s["den"]
        values = (drawn @ s["num"])[total > 0] / total[total > 0]
        if values.size:
            out[m] = values
    return out


def _interval(values: np.ndarray, level: float = 0.95) -> list:
    tail = 100.0 * (1.0 - level) / 2.0
    return [float(np.percentile(values, tail)), float(np.percentile(values, 100.0 - tail))]


def _se(values: np.ndarray) -> float:
    """The bootstrap SE: 0 where every replicate is the same (one tile), not its rounding noise."""
    if values.size < 2:
        return float("nan")
    return float(values.std(ddof=1)) if np.ptp(values) > 0 else 0.0


def bootstrap_intervals(ep: EpisodeSet, resamples: int = RESAMPLES, level: float = 0.95, seed: int = 0) -> dict:
    """metric → [low, high]: the percentile interval of a cluster bootstrap that draws the tiles with
    replacement, each drawn tile bringing all of its episodes. The tiles (which obstacles a terrain
    seed draws) are the largest source of variance between evaluations, which a bootstrap over
    episodes alone leaves out; the episodes' own spread is carried by the tiles' means. Resampling the
    episodes within the drawn tiles as well would count that spread twice: on a binomial with no tile
    effect such a two-stage interval covers 99% for a nominal 95%, this one 94%
    (experiments/bootstrap_coverage.py; tests/test_eval_metrics.py checks this one's coverage).
    Metrics with no value are absent."""
    ids, sums = _pool([run_stats(ep)])
    return {m: _interval(v, level) for m, v in _replicates(sums, ids.size, resamples, seed).items()}


def _tsr_reference(runs: list, terrain) -> tuple[float, float]:
    """TSR as the released evaluate.py counts it: 100 − 100·len(falls)/len(ended), both deques of maxlen
    1000 (the falls deque keeps the last 1000 falls, the other the last 1000 ended episodes). Equal to
    TSR while at most 1000 episodes end in a run; biased beyond. Runs add their deques' counts; the std
    is of the 0/100 indicator over the ended windows, as TSR's."""
    ended = falls = 0
    for run in runs:
        _, sums = _pool([run], terrain)
        episodes = sums["TSR"]["den"].sum()
        ended += min(episodes, REFERENCE_EPISODE_WINDOW)
        falls += min(round(episodes - sums["TSR"]["num"].sum() / 100.0), REFERENCE_EPISODE_WINDOW)
    if ended == 0:
        return float("nan"), float("nan")
    p = min(falls / ended, 1.0)
    return 100.0 - 100.0 * p, 100.0 * float(np.sqrt(p * (1.0 - p)))


def _mev_reference(runs: list, terrain) -> tuple[float, float]:
    """The released code's "MEV" quantity: the mean of its deque(maxlen=1000) of per-env counts of feet
    in contact on its x-edge cells, appended for every env at every step, i.e. the last 1000 env-steps
    of the run (about 4 steps of 256 envs, 10 of 96), finished episode or not; runs pool their windows.
    A whole-run quantity: NaN per terrain (and for a run that kept no window)."""
    hists = [run.get("reference_edge_hist") for run in runs]
    if terrain is not None or any(h is None for h in hists):
        return float("nan"), float("nan")
    counts = np.sum(np.asarray(hists, dtype=np.float64), axis=0)
    feet = np.arange(counts.size)
    return _mean_std(float((counts * feet).sum()), float(counts.sum()), float((counts * feet ** 2).sum()))


_WINDOWED = {"MEV_reference": _mev_reference, "TSR_reference": _tsr_reference}


def _point(runs: list, terrain, name: str, sums: dict | None = None) -> tuple[float, float]:
    """(mean, std) of metric `name` over the runs' units on their tiles of `terrain` (None: all);
    `sums`: the runs' pooled sums, where the caller has them."""
    if name in _WINDOWED:
        return _WINDOWED[name](runs, terrain)
    s = (_pool(runs, terrain)[1] if sums is None else sums)[name]
    return _mean_std(*(s[k].sum() for k in _SUMS))


def metric(ep: EpisodeSet, name: str) -> tuple[float, float]:
    """(mean, std) of one metric (a name of METRICS) over one evaluation's finished episodes."""
    return _point([run_stats(ep)], None, name)


def _block(runs: list, terrain=None) -> dict:
    """Every metric of the runs on their tiles of `terrain` (None: all), and the block's counts."""
    ids, sums = _pool(runs, terrain)
    block = {m: dict(zip(("mean", "std"), _point(runs, terrain, m, sums))) for m in METRICS}
    for m, values in _replicates(sums, ids.size, RESAMPLES, seed=0).items():
        block[m].update(ci95=_interval(values), se=_se(values))
    if terrain is None:  # the paper reports its table overall
        per_run = [_replicates(_pool([run])[1], PAPER_TILES, RESAMPLES, seed=0) for run in runs]
        for m in RATIO_METRICS:
            se = [_se(replicates[m]) for replicates in per_run if m in replicates]
            if len(se) == len(runs) and np.isfinite(se).all():
                block[m]["se_paper"] = float(np.sqrt(np.mean(np.square(se))))
    if len(runs) > 1:
        for m in METRICS:
            values = [_point([run], terrain, m)[0] for run in runs]
            block[m].update(per_run=values, run_sd=float(np.std(values, ddof=1)))
    tsr, diverged = sums["TSR"], sums[DIVERGED_AS_FALL]
    block.update(num_episodes=int(round(tsr["den"].sum())), num_tiles=int((tsr["den"] > 0).sum()),
                 num_spells=int(round(sums["ADT"]["den"].sum())), num_env_steps=int(round(sums["MEV"]["den"].sum())),
                 num_diverged=int(round(diverged["den"].sum() - tsr["den"].sum())))
    return block


def summarize_runs(runs: list) -> dict:
    """All metrics of one or more runs of one evaluation (`run_stats`), overall and per evaluation terrain.

    Returns {"overall": block, "per_terrain": {"hurdle": block, "step": ..., "gap": ..., "parkour": ...},
    "per_friction" (`per_friction`), "per_difficulty" (`per_difficulty`), "num_unfinished", "num_diverged",
    "dt", "num_runs", "runs"}:
    block = {metric: {"mean", "std", and where defined "ci95", "se", "se_paper", "per_run", "run_sd"}} for
    every metric of METRICS, plus "num_episodes", "num_tiles", "num_spells", "num_env_steps",
    "num_diverged"; "runs" the runs in env-seed order, which makes the result the same whatever order they
    come in. Values are floats, NaN where
    undefined. A ValueError for runs of different tiles (tile seeds) or a repeated env seed."""
    if not runs:
        raise ValueError("no run to summarise")
    tile_seeds = {run["terrain_seed"] for run in runs}
    if len(tile_seeds) > 1:
        raise ValueError(f"runs on different tiles (tile seeds {sorted(map(str, tile_seeds))}) do not pool")
    env_seeds = [run["env_seed"] for run in runs]
    if len(runs) > 1 and (None in env_seeds or len(set(env_seeds)) < len(runs)):
        raise ValueError(f"runs pool only with distinct env seeds, got {env_seeds}")
    runs = sorted(runs, key=lambda run: run["env_seed"] or 0)
    return {
        "overall": _block(runs),
        "per_terrain": {t.name.lower(): _block(runs, t) for t in EVAL_TERRAINS},
        "per_friction": per_friction(runs),
        "per_difficulty": per_difficulty(runs),
        "num_unfinished": sum(run["num_unfinished"] for run in runs),
        "num_diverged": sum(run["num_diverged"] for run in runs),
        "dt": runs[0]["dt"], "num_runs": len(runs), "runs": runs,
    }


def summarize(ep: EpisodeSet, env_seed: int | None = None, terrain_seed: int | None = None) -> dict:
    """summarize_runs of one run's finished episodes."""
    return summarize_runs([run_stats(ep, env_seed, terrain_seed)])


# ---- comparisons ---------------------------------------------------------------------------------
def z_score(mean: float, se: float, paper: float, se_paper: float) -> float:
    """z = (ours − paper) / √(SE_ours² + SE_paper²); NaN where a term is missing. |z| < 2: they agree."""
    terms = (mean, se, paper, se_paper)
    if any(x is None or not math.isfinite(x) for x in terms):
        return float("nan")
    spread = math.hypot(se, se_paper)
    return (mean - paper) / spread if spread > 0 else float("nan")


def paired_difference(a: dict, b: dict, names=("TSR",), resamples: int = RESAMPLES, seed: int = 0) -> dict | None:
    """metric → {"delta": a − b, "ci95", "se"} of two summaries on the same tiles (two rows of one table,
    a grid cell and its R_s^e = 0 cell): one bootstrap draw of the tiles serves both, so the tiles' shared
    difficulty cancels out of the difference. None when either summary keeps no runs (a result written
    before they were kept), the two ran on different tiles, or neither has an episode."""
    runs_a, runs_b = a.get("runs"), b.get("runs")
    if not runs_a or not runs_b or {r["terrain_seed"] for r in runs_a} != {r["terrain_seed"] for r in runs_b}:
        return None
    (ids_a, sums_a), (ids_b, sums_b) = _pool(runs_a), _pool(runs_b)
    ids = np.union1d(ids_a, ids_b)
    if ids.size == 0:
        return None

    def aligned(tile_ids, sums, name):
        slot = np.searchsorted(ids, tile_ids)
        out = {k: np.zeros(ids.size) for k in ("num", "den")}
        for k in out:
            out[k][slot] = sums[name][k]
        return out

    drawn = _draws(ids.size, ids.size, resamples, seed)
    out = {}
    for name in names:
        sa, sb = aligned(ids_a, sums_a, name), aligned(ids_b, sums_b, name)
        delta = _point(runs_a, None, name, sums_a)[0] - _point(runs_b, None, name, sums_b)[0]
        ta, tb = drawn @ sa["den"], drawn @ sb["den"]
        ok = (ta > 0) & (tb > 0)
        values = (drawn @ sa["num"])[ok] / ta[ok] - (drawn @ sb["num"])[ok] / tb[ok]
        out[name] = {"delta": float(delta), "ci95": _interval(values) if values.size else None, "se": _se(values)}
    return out
