"""One generator per tile type: `(difficulty, rng, cfg) -> TileSpec`, difficulty d ∈ [0, 1].

Sizes and ranges follow the baseline (Extreme Parkour's terrain.py, see
docs/references.md, T1-T4). Positions and lengths are drawn in whole cells
of the baseline's 5 cm lattice (`cfg.lattice`) the way it draws them (randint with an exclusive
upper bound, `n // 2` half widths), so box edges sit on cell boundaries of a 5 cm grid. Heights
are drawn continuously (no 5 mm vertical quantisation). Everything is boxes: see terrain/README.md.
"""

import numpy as np

from terrain.boxes import BoxList, TileSpec
from terrain.config import NUM_GOALS, TerrainCfg, TerrainType

NUM_OBSTACLES = NUM_GOALS - 2


def _n(length: float, cfg: TerrainCfg) -> int:
    """Length in lattice cells, rounded like the baseline's round(x / horizontal_scale)."""
    return int(round(length / cfg.lattice))


def _randint(rng: np.random.Generator, lo: int, hi: int) -> int:
    """Baseline's np.random.randint(lo, hi): hi excluded; a collapsed range gives lo."""
    return int(rng.integers(lo, hi)) if hi > lo else lo


def _final_goal_x(x: float, cfg: TerrainCfg) -> float:
    return min(x, cfg.tile_length - cfg.goal_end_margin)


def _hurdle_course(d: float, rng, cfg: TerrainCfg, flat: bool) -> TileSpec:
    """Flat ground with 6 thin hurdles (or none for `flat`); goals mid-way between them."""
    c = cfg.lattice
    x_lo, x_hi = (_n(1.5, cfg), _n(2.4, cfg)) if flat else (_n(1.2, cfg), _n(2.2, cfg))
    y_lo, y_hi = _n(cfg.y_range[0], cfg), _n(cfg.y_range[1], cfg)
    b = BoxList(cfg)
    b.ground()
    dis = _n(cfg.platform_len, cfg)
    goals = [((dis - 1) * c, 0.0)]
    spacing, hurdles = [], []
    if not flat:
        half_valid = _n(rng.uniform(0.4, 0.8), cfg) * c
        half_thick = (_n(0.1 + 0.3 * d, cfg) // 2) * c
    for _ in range(NUM_OBSTACLES):
        rx, ry = _randint(rng, x_lo, x_hi), _randint(rng, y_lo, y_hi)
        dis += rx
        spacing.append(rx * c)
        if not flat:
            x, y, h = dis * c, ry * c, rng.uniform(0.1 + 0.1 * d, 0.15 + 0.25 * d)
            b.block(x - half_thick, x + half_thick, y - half_valid, y + half_valid, 0.0, h, "hurdle")
            hurdles.append({"x": x, "y": y, "height": h})
        goals.append(((dis - rx // 2) * c, ry * c))
    goals.append((_final_goal_x((dis + _randint(rng, x_lo, x_hi)) * c, cfg), 0.0))
    params = {"spacing": spacing}
    if not flat:
        params.update(hurdles=hurdles, thickness=2 * half_thick, half_valid_width=half_valid)
    return b.finish(goals, params)


def hurdle(d: float, rng, cfg: TerrainCfg) -> TileSpec:
    """6 hurdles 0.1+0.3d thick, U(0.1+0.1d, 0.15+0.25d) high, spaced U(1.2, 2.2), ±U(0.4, 0.8) wide."""
    return _hurdle_course(d, rng, cfg, flat=False)


def flat(d: float, rng, cfg: TerrainCfg) -> TileSpec:
    """Flat ground, goals spaced U(1.5, 2.4) (the baseline's hurdle course without hurdles)."""
    return _hurdle_course(d, rng, cfg, flat=True)


def step(d: float, rng, cfg: TerrainCfg) -> TileSpec:
    """6 steps of height h = 0.1+0.35d: levels h, 2h, 3h, 3h, 2h, h, each U(0.3, 1.5)+h long.

    Each step is a column ±U(0.5, 1) wide around its own lateral offset; ground is 0 outside.
    """
    c = cfg.lattice
    h = 0.1 + 0.35 * d
    x_lo, x_hi = _n(0.3 + h, cfg), _n(1.5 + h, cfg)
    y_lo, y_hi = _n(cfg.y_range[0], cfg), _n(cfg.y_range[1], cfg)
    half_valid = _n(rng.uniform(0.5, 1.0), cfg) * c
    b = BoxList(cfg)
    b.ground()
    dis = _n(cfg.platform_len, cfg)
    goals = [((dis - _n(1.0, cfg)) * c, 0.0)]
    level, tops, spans = 0, [], []
    for i in range(NUM_OBSTACLES):
        rx, ry = _randint(rng, x_lo, x_hi), _randint(rng, y_lo, y_hi)
        level += 1 if i < NUM_OBSTACLES // 2 else (-1 if i > NUM_OBSTACLES // 2 else 0)
        x0, dis = dis * c, dis + rx
        b.column(x0, dis * c, ry * c - half_valid, ry * c + half_valid, level * h, "step")
        tops.append(level * h)
        spans.append((x0, dis * c))
        goals.append(((dis - rx // 2) * c, ry * c))
    goals.append((_final_goal_x((dis + _randint(rng, x_lo, x_hi)) * c, cfg), 0.0))
    return b.finish(goals, {"step_height": h, "tops": tops, "spans": spans, "half_valid_width": half_valid})


def gap(d: float, rng, cfg: TerrainCfg) -> TileSpec:
    """6 real holes 0.1+0.7d wide over a pit U(0.2, 1) deep; walkable segments ±U(0.6, 1.2) wide.

    Segment pitch is U(0.8, 1.5)+gap; the pit also lies beside each segment. The start platform
    and the ground after the last gap span the full width.
    """
    c, half_w = cfg.lattice, cfg.tile_width / 2
    g = _n(0.1 + 0.7 * d, cfg)
    half_gap = g // 2
    depth = rng.uniform(0.2, 1.0)
    half_valid = _n(rng.uniform(0.6, 1.2), cfg) * c
    x_lo, x_hi = _n(0.8, cfg) + g, _n(1.5, cfg) + g
    y_lo, y_hi = _n(cfg.y_range[0], cfg), _n(cfg.y_range[1], cfg)
    b = BoxList(cfg)
    b.ground(-depth, "pit")
    dis = start = _n(cfg.platform_len, cfg)
    b.column(0.0, dis * c, -half_w, half_w, 0.0, "platform")
    goals = [((dis - 1) * c, 0.0)]
    gap_x = []
    for _ in range(NUM_OBSTACLES):
        rx, ry = _randint(rng, x_lo, x_hi), _randint(rng, y_lo, y_hi)
        dis += rx
        b.column(start * c, (dis - half_gap) * c, ry * c - half_valid, ry * c + half_valid, 0.0, "segment")
        goals.append(((dis - rx // 2) * c, ry * c))
        gap_x.append(dis * c)
        start = dis + half_gap
    b.column(start * c, cfg.tile_length, -half_w, half_w, 0.0, "platform")
    goals.append((_final_goal_x((dis + _randint(rng, x_lo, x_hi)) * c, cfg), 0.0))
    params = {"gap_size": 2 * half_gap * c, "gap_x": gap_x, "depth": depth, "half_valid_width": half_valid}
    return b.finish(goals, params)


def parkour(d: float, rng, cfg: TerrainCfg) -> TileSpec:
    """Pit U(0.2, 1) deep with 6 tilted 1 m wide stones alternating left/right, then a platform.

    Stone length U(0.9−0.3d, 1−0.2d) rounded to 0.2 m (last stone 1.6 m), pitch = length +
    U(−0.1, 0.1+0.3d), lateral offset ±U(0.2, 0.3+0.1d). Incline 0.25d (last: incline+0.1−0.1d),
    rising toward the stone's outer side as in the baseline. A stone that would overlap the next
    one (or the start platform) ends where the next begins: the baseline's later writes win.
    """
    c, half_w = cfg.lattice, cfg.tile_width / 2
    depth = rng.uniform(0.2, 1.0)
    stone_len = 2 * round(rng.uniform(0.9 - 0.3 * d, 1.0 - 0.2 * d) / 2.0, 1)
    sl, last = _n(stone_len, cfg), _n(1.6, cfg)
    x_lo, x_hi = sl + _n(-0.1, cfg), sl + _n(0.1 + 0.3 * d, cfg)
    y_lo, y_hi = _n(0.2, cfg), _n(0.3 + 0.1 * d, cfg)
    incline = 0.25 * d
    last_incline = incline + 0.1 - 0.1 * d
    platform = _n(cfg.platform_len, cfg)
    dis = platform - _randint(rng, x_lo, x_hi) + sl // 2
    goals = [((platform - sl // 2) * c, 0.0)]
    side = 1 if _randint(rng, 0, 2) else -1
    stones = []
    for i in range(NUM_OBSTACLES):
        dis += _randint(rng, x_lo, x_hi)
        y = side * _randint(rng, y_lo, y_hi)
        if i == NUM_OBSTACLES - 1:
            dis += last // 4
            half, rise = last // 2, last_incline
        else:
            half, rise = sl // 2, incline
        stones.append({"x0": dis - half, "x1": dis + half, "y": y * c, "rise": side * rise})
        goals.append((dis * c, y * c))
        side = -side
    for a, nxt in zip(stones, stones[1:]):
        a["x1"] = min(a["x1"], nxt["x0"])
    goals.append((_final_goal_x((dis + 2 * _randint(rng, x_lo, x_hi)) * c, cfg), 0.0))

    b = BoxList(cfg)
    b.ground(-depth, "pit")
    b.column(0.0, min(platform, stones[0]["x0"]) * c, -half_w, half_w, 0.0, "platform")
    for s in stones:
        s["x0"], s["x1"] = s["x0"] * c, s["x1"] * c
        b.stone(s["x0"], s["x1"], s["y"], 0.0, s["rise"])
    b.column((dis + last // 2 + 1) * c, cfg.tile_length, -half_w, half_w, 0.0, "platform")
    params = {"depth": depth, "stone_len": sl * c, "incline": incline, "last_incline": last_incline, "stones": stones}
    return b.finish(goals, params)


def demo(d: float, rng, cfg: TerrainCfg) -> TileSpec:
    """The baseline's fixed show course (difficulty unused), on flat ground:

    block 0.30–0.36 m high → two 0.35–0.45 m step segments (same height) → 0.5–0.8 m trench →
    two more segments at that height → 0.1–0.4 m trench → two tilted ramps (left, right).
    """
    c = cfg.lattice

    def cells(lo, hi):  # baseline's round(U(lo, hi) / hs), in metres
        return _n(rng.uniform(lo, hi), cfg) * c

    b = BoxList(cfg)
    b.ground()
    x = 2.0
    depth, height, half = cells(0.35, 0.4), rng.uniform(0.3, 0.36), cells(0.5, 0.6)
    goals = [(x + depth / 2, 0.0)]
    b.column(x, x + depth, -half, half, height, "block")
    x += cells(1.5, 2.5)  # run-up measured from the block's start, as in the baseline
    step_h = rng.uniform(0.35, 0.45)
    trenches, trench_x = [], []
    for pair, (lo, hi) in enumerate([(0.45, 0.8), (0.25, 0.6)]):
        half = cells(0.5, 0.6)
        for _ in range(2):
            length = cells(lo, hi)
            goals.append((x + length / 2, 0.0))
            b.column(x, x + length, -half, half, step_h, "step")
            x += length
        trenches.append(cells(0.5, 0.8) if pair == 0 else cells(0.1, 0.4))
        trench_x.append(x)
        x += trenches[-1]
    left_y, right_y = cells(0.15, 0.3), -cells(0.15, 0.3)
    slope_h, ramp_len = rng.uniform(0.15, 0.22), cells(0.75, 0.85)
    ramp_mid = slope_h + rng.uniform(0.0, 0.2)
    for y, sign in ((left_y, 1), (right_y, -1)):
        goals.append((x + ramp_len / 2, y))
        b.stone(x, x + ramp_len, y, ramp_mid, sign * slope_h, "ramp")
        x += ramp_len + trenches[-1]
    goals.append((x + 0.4, left_y))
    params = {"block_height": height, "step_height": step_h, "trenches": trenches, "trench_x": trench_x,
              "ramp_rise": slope_h, "ramp_mid": ramp_mid, "ramp_y": (left_y, right_y)}
    return b.finish(goals, params)


GENERATORS = {
    TerrainType.PARKOUR: parkour,
    TerrainType.HURDLE: hurdle,
    TerrainType.FLAT: flat,
    TerrainType.STEP: step,
    TerrainType.GAP: gap,
    TerrainType.DEMO: demo,
}


def generate(terrain_type: TerrainType, difficulty: float, rng, cfg: TerrainCfg) -> TileSpec:
    return GENERATORS[TerrainType(terrain_type)](difficulty, rng, cfg)
