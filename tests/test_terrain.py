"""Terrain package: obstacle sizes vs the baseline's ranges, derived grids vs hand-computed values."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from terrain import (
    Grid,
    TerrainCfg,
    TerrainType,
    aabb_box,
    build_terrain,
    camera_terrain_cfg,
    choose_tile,
    edge_mask,
    eval_terrain_cfg,
    fixed_terrain_cfg,
    generate,
    raster_heights,
    surface_heights,
    teacher_terrain_cfg,
)

CFG = TerrainCfg()
SEEDS = range(40)
TYPES = list(TerrainType)


def _specs(name, d, seeds=SEEDS, cfg=CFG):
    return [generate(TerrainType.from_name(name), d, np.random.default_rng(s), cfg) for s in seeds]


@pytest.fixture(scope="module")
def tiles():
    """One small TerrainSet per (type, difficulty): 1 row × 3 tiles (different seeds per column)."""
    return {(t, d): build_terrain(fixed_terrain_cfg(t, d, num_rows=1, num_cols=3, seed=7))
            for t in ("parkour", "hurdle", "flat", "step", "gap", "demo") for d in (0.0, 1.0)}


def _h(ts, c, x, y):
    """Grid height of tile (0, c) in the cell containing (x, y)."""
    ix, iy = ts.cell_index(x, y)
    return float(ts.heights[0, c, ix, iy])


# ---------------------------------------------------------------- obstacle sizes per type


@pytest.mark.parametrize("d, gap_size", [(0.0, 0.1), (1.0, 0.8)])
def test_gap_sizes_and_depth(d, gap_size, tiles):
    specs = _specs("gap", d)
    for s in specs:
        p = s.params
        assert p["gap_size"] == pytest.approx(gap_size)
        assert 0.2 <= p["depth"] <= 1.0
        assert 0.6 - 1e-9 <= p["half_valid_width"] <= 1.2 + 1e-9
        assert np.all(np.diff(p["gap_x"]) >= 0.8 + gap_size - 1e-9)
        assert np.all(np.diff(p["gap_x"]) < 1.5 + gap_size)
    depths = [s.params["depth"] for s in specs]
    assert min(depths) < 0.4 and max(depths) > 0.8  # the whole range is used
    ts = tiles[("gap", d)]
    for c in range(3):
        p = ts.params[0][c]
        for gx in p["gap_x"]:
            # Along y = 0.025 (inside every band): pit cells exactly across the hole.
            row = [_h(ts, c, gx + (k + 0.5) * 0.05, 0.025) for k in range(-12, 12)]
            pit = [k for k, z in zip(range(-12, 12), row) if z == pytest.approx(-p["depth"])]
            assert pit == list(range(-round(gap_size / 0.1), round(gap_size / 0.1)))
            assert row[0] == 0.0 and row[-1] == 0.0
        # Beside a segment (goal 2 sits in segment 1): ground inside the band, pit outside.
        gx, gy = ts.goals[0, c, 2, :2]
        edge = gy + p["half_valid_width"]
        assert _h(ts, c, gx, edge - 0.025) == 0.0
        assert _h(ts, c, gx, edge + 0.025) == pytest.approx(-p["depth"])


# Stone length 2·round(U(0.9−0.3d, 1−0.2d)/2, 1): U(0.9, 1) always rounds to 1.0; U(0.6, 0.8) to 0.6 or 0.8.
@pytest.mark.parametrize("d, lengths, incline, last_incline", [(0.0, {1.0}, 0.0, 0.1), (1.0, {0.6, 0.8}, 0.25, 0.25)])
def test_parkour_stones(d, lengths, incline, last_incline, tiles):
    specs = _specs("parkour", d)
    assert {round(s.params["stone_len"], 6) for s in specs} == lengths
    for s in specs:
        p = s.params
        assert 0.2 <= p["depth"] <= 1.0
        assert p["incline"] == pytest.approx(incline) and p["last_incline"] == pytest.approx(last_incline)
        rises = [st["rise"] for st in p["stones"]]
        assert np.allclose(np.abs(rises), [incline] * 5 + [last_incline])
        ys = np.array([st["y"] for st in p["stones"]])
        assert np.all(ys[1:] * ys[:-1] < 0)  # alternating sides
        assert np.all((np.abs(ys) >= 0.2 - 1e-9) & (np.abs(ys) < 0.3 + 0.1 * d))
        if incline > 0:
            assert np.all(np.sign(rises) == np.sign(ys))  # rising toward the outer side
        last = p["stones"][-1]
        assert last["x1"] - last["x0"] == pytest.approx(1.6)
    ts = tiles[("parkour", d)]
    for c in range(3):
        p = ts.params[0][c]
        assert _h(ts, c, 5.0, 1.5) == pytest.approx(-p["depth"])  # pit
        for st in p["stones"]:
            xc = (st["x0"] + st["x1"]) / 2
            # The stone's outermost cells (centres at ±0.475 m) read ∓/± incline.
            assert _h(ts, c, xc, st["y"] + 0.475) == pytest.approx(st["rise"], abs=0.005)
            assert _h(ts, c, xc, st["y"] - 0.475) == pytest.approx(-st["rise"], abs=0.005)
            assert _h(ts, c, xc, st["y"] + 0.025) == pytest.approx(st["rise"] * 0.025 / 0.475, abs=1e-4)


@pytest.mark.parametrize("d, thickness, h_lo, h_hi", [(0.0, 0.1, 0.1, 0.15), (1.0, 0.4, 0.2, 0.4)])
def test_hurdle_sizes(d, thickness, h_lo, h_hi, tiles):
    heights = []
    for s in _specs("hurdle", d):
        p = s.params
        assert p["thickness"] == pytest.approx(thickness)
        assert 0.4 - 1e-9 <= p["half_valid_width"] <= 0.8 + 1e-9
        assert all(1.2 - 1e-9 <= sp < 2.2 for sp in p["spacing"])
        heights += [hd["height"] for hd in p["hurdles"]]
        hurdle_boxes = s.boxes[np.array(s.kinds) == "hurdle"]
        assert len(hurdle_boxes) == 6
        assert np.allclose(hurdle_boxes[:, 2] - hurdle_boxes[:, 5], 0.0)  # standing on the ground
    assert h_lo <= min(heights) and max(heights) <= h_hi
    ts = tiles[("hurdle", d)]
    for c in range(3):
        p = ts.params[0][c]
        for hd in p["hurdles"]:
            line = np.array([_h(ts, c, hd["x"] - 0.5 + k * 0.05 + 0.025, hd["y"] + 0.025) for k in range(20)])
            assert np.isclose(line, hd["height"], atol=1e-6).sum() == round(thickness / 0.05)
            assert set(np.round(line, 6)) == {0.0, round(hd["height"], 6)}
            # Ground beside the hurdle's band.
            assert _h(ts, c, hd["x"], hd["y"] + p["half_valid_width"] + 0.025) == 0.0
            assert _h(ts, c, hd["x"], hd["y"] + p["half_valid_width"] - 0.025) == pytest.approx(hd["height"])


@pytest.mark.parametrize("d, h", [(0.0, 0.1), (1.0, 0.45)])
def test_step_profile(d, h, tiles):
    for s in _specs("step", d):
        p = s.params
        assert p["step_height"] == pytest.approx(h)
        assert np.allclose(p["tops"], [h, 2 * h, 3 * h, 3 * h, 2 * h, h])
        lengths = [b - a for a, b in p["spans"]]
        assert all(0.3 + h - 0.05 < L < 1.5 + h + 0.05 for L in lengths)
        assert 0.5 - 1e-9 <= p["half_valid_width"] <= 1.0 + 1e-9
    ts = tiles[("step", d)]
    profile = np.array([h, 2 * h, 3 * h, 3 * h, 2 * h, h])
    for c in range(3):
        goals = ts.goals[0, c]
        assert np.allclose(goals[1:7, 2], profile, atol=1e-6)
        assert np.allclose([_h(ts, c, x, y) for x, y in goals[1:7, :2]], profile, atol=1e-6)
        assert goals[0, 2] == 0.0 and goals[7, 2] == 0.0
        x0, x1 = ts.params[0][c]["spans"][2]
        assert _h(ts, c, (x0 + x1) / 2, 1.85) == 0.0  # ground outside the band


def test_flat_is_flat(tiles):
    for d in (0.0, 1.0):
        ts = tiles[("flat", d)]
        assert np.all(ts.heights == 0.0) and not ts.edge_mask.any()
        assert np.all(ts.num_boxes == 1)
    for s in _specs("flat", 0.5):
        assert all(1.5 - 1e-9 <= sp < 2.4 for sp in s.params["spacing"])


def test_demo_course(tiles):
    ts = tiles[("demo", 0.0)]
    for c in range(3):
        p, g = ts.params[0][c], ts.goals[0, c]
        assert 0.3 <= p["block_height"] <= 0.36 and 0.35 <= p["step_height"] <= 0.45
        assert 0.5 - 0.025 <= p["trenches"][0] <= 0.8 + 0.025 and 0.1 - 0.025 <= p["trenches"][1] <= 0.4 + 0.025
        assert g[0, 2] == pytest.approx(p["block_height"], abs=1e-6)
        assert np.allclose(g[1:5, 2], p["step_height"], atol=1e-6)
        assert np.allclose(g[5:7, 2], p["ramp_mid"], atol=1e-6)  # ramp centres
        assert g[7, 2] == 0.0
        assert np.all(np.diff(g[:, 0]) > 0)
        # Trenches: ground level between step blocks that stand step_height above it.
        for x0, width in zip(p["trench_x"], p["trenches"]):
            assert _h(ts, c, x0 + width / 2, 0.025) == 0.0
            assert _h(ts, c, x0 - 0.025, 0.025) == pytest.approx(p["step_height"])
        assert _h(ts, c, p["trench_x"][0] + p["trenches"][0] + 0.025, 0.025) == pytest.approx(p["step_height"])
        assert ts.num_boxes[0, c] == 14  # ground, block, 4 steps, 2 ramps × (3 supports + slab)
    assert np.array_equal(ts.difficulty, np.zeros((1, 3), np.float32))


# ---------------------------------------------------------------- goals, boxes, border


@pytest.mark.parametrize("name", ["parkour", "hurdle", "flat", "step", "gap", "demo"])
def test_goals_on_walkable_ground(name):
    for d in (0.0, 0.3, 0.7, 1.0):
        for s in _specs(name, d, seeds=range(25)):
            assert s.goals_xy.shape == (8, 2)
            x, y = s.goals_xy.T
            assert np.all(np.diff(x) > 0)
            assert np.all((x > 0) & (x <= CFG.tile_length - CFG.goal_end_margin + 1e-9))
            assert np.all(np.abs(y) < CFG.tile_width / 2 - CFG.pad_width)
            z, idx = surface_heights(s.boxes, x, y, CFG.z_bottom)
            kinds = [s.kinds[i] for i in idx]
            assert -1 not in list(idx)
            assert not {"pit", "hurdle"} & set(kinds), kinds
            assert np.all(z >= -0.3)  # never in a pit (stone surfaces go down to −0.26)


def test_box_budget_and_layout():
    for t in TYPES:
        for d in (0.0, 0.5, 1.0):
            for s in _specs(t.name, d, seeds=range(30)):
                assert 1 <= len(s.boxes) <= CFG.max_boxes
                assert np.allclose(np.linalg.norm(s.boxes[:, 6:10], axis=1), 1.0)
                assert np.all(s.boxes[:, 3:6] > 0)
    with pytest.raises(AssertionError):
        generate(TerrainType.PARKOUR, 1.0, np.random.default_rng(0), TerrainCfg(max_boxes=20))
    # Walking-surface boxes reach z_bottom: gap segment walls are full vertical faces.
    s = _specs("gap", 1.0, seeds=[3])[0]
    seg = s.boxes[np.array(s.kinds) == "segment"]
    assert np.allclose(seg[:, 2] - seg[:, 5], CFG.z_bottom) and np.allclose(seg[:, 2] + seg[:, 5], 0.0)


def test_terrain_set_arrays(tiles):
    ts = tiles[("gap", 1.0)]
    nx, ny = round(22 / 0.05), round(8 / 0.05)
    assert ts.heights.shape == (1, 3, nx, ny) and ts.heights.dtype == np.float32
    assert ts.edge_mask.shape == (1, 3, nx, ny) and ts.edge_mask.dtype == bool
    assert ts.boxes.shape == (1, 3, 32, 10) and ts.goals.shape == (1, 3, 8, 3)
    assert ts.origin_xy == (-2.0, -4.0) and ts.horizontal_scale == 0.05
    assert np.all(ts.tile_types == TerrainType.GAP)
    k = ts.num_boxes[0, 0]
    assert k == 9 and np.all(ts.boxes[0, 0, k:] == 0) and np.all(ts.boxes[0, 0, :k, 6] != 0)
    assert np.array_equal(ts.spawn[0], np.tile([1.0, 0.0, 0.0], (3, 1)))
    # Border: flat at 0 all around, including the 0.1 m rim inside the tile beside the pit.
    h = ts.heights[0, 0]
    assert np.all(h[:, :40] == 0) and np.all(h[:, -40:] == 0) and np.all(h[:40] == 0) and np.all(h[-40:] == 0)
    depth = ts.params[0][0]["depth"]
    assert _h(ts, 0, 9.0, 1.925) == 0.0 and _h(ts, 0, 9.0, 1.875) == pytest.approx(-depth)
    assert _h(ts, 0, 9.0, -1.925) == 0.0 and _h(ts, 0, 9.0, -1.875) == pytest.approx(-depth)
    assert ts.static_boxes.shape == (4, 10)
    # Cell helper: cell (ix, iy) covers [x0 + ix·hs, x0 + (ix+1)·hs).
    assert ts.cell_index(np.array([-2.0, 0.0, 0.049, 19.99]), np.array([-4.0, 0.0, 0.051, 3.99])) == (
        pytest.approx([0, 40, 40, 439]), pytest.approx([0, 80, 81, 159]))
    xs, ys = ts.grid.centers()
    assert xs[40] == pytest.approx(0.025) and ys[80] == pytest.approx(0.025)


def test_goals_match_heights(tiles):
    for key in [("hurdle", 1.0), ("gap", 1.0), ("step", 1.0), ("flat", 0.0)]:
        ts = tiles[key]
        for c in range(3):
            for x, y, z in ts.goals[0, c]:
                assert z == pytest.approx(_h(ts, c, x, y), abs=1e-6)


# ---------------------------------------------------------------- raster and edge mask


def test_raster_tilted_box_matches_analytic_surface():
    cx, cy, cz, hx, hy, hz, th = 1.0, 0.5, -0.3, 0.4, 0.3, 0.2, 0.3
    box = np.array([cx, cy, cz, hx, hy, hz, np.cos(th / 2), np.sin(th / 2), 0, 0])
    c, s = np.cos(th), np.sin(th)
    y_lo, y_face_end, y_hi = cy - hy * c - hz * s, cy - hz * s + hy * c, cy + hy * c + hz * s
    face_y = np.array([y_lo + 1e-3, cy - 0.2, cy, cy + 0.1, y_face_end - 1e-3])
    side_y = np.array([y_face_end + 0.02, (y_face_end + y_hi) / 2, y_hi - 0.02])
    z_face, _ = surface_heights(box, np.full(5, cx + 0.3), face_y, -9.0)
    assert np.allclose(z_face, cz + hz / c + (face_y - cy) * np.tan(th), atol=1e-12)
    # Beyond the top face on the high side the +y side face is on top (it leans outward).
    z_side, _ = surface_heights(box, np.full(3, cx - 0.3), side_y, -9.0)
    assert np.allclose(z_side, cz + hy * s + (cy + hy * c - side_y) / s * c, atol=1e-12)
    z_out, idx = surface_heights(box, [cx, cx, cx + hx + 0.01], [y_lo - 0.01, y_hi + 0.01, cy], -9.0)
    assert np.all(z_out == -9.0) and np.all(idx == -1)
    # Same through the grid: cell centres at x0 + (i + 0.5)·hs.
    grid = Grid(x0=0.5, y0=0.0, hs=0.05, nx=20, ny=20)
    h = raster_heights(box[None], grid, -9.0)
    ys = grid.centers()[1]
    on_face = (ys > y_lo) & (ys < y_face_end)
    assert np.allclose(h[10, on_face], cz + hz / c + (ys[on_face] - cy) * np.tan(th), atol=1e-12)
    assert np.all(h[10, ys < y_lo] == -9.0) and np.all(h[10, ys > y_hi] == -9.0)


def test_raster_general_rotation():
    rot = Rotation.from_euler("zyx", [0.7, 0.2, -0.15])
    x, y, z, w = rot.as_quat()
    centre, half = np.array([0.3, -0.2, 0.1]), np.array([0.5, 0.4, 0.25])
    box = np.array([*centre, *half, w, x, y, z])
    n = rot.as_matrix()[:, 2]  # top face normal
    face = centre + half[2] * n
    px = face[0] + np.array([-0.1, 0.0, 0.05, 0.1])
    py = face[1] + np.array([0.1, 0.0, -0.08, 0.02])
    expected = face[2] - (n[0] * (px - face[0]) + n[1] * (py - face[1])) / n[2]
    z_top, idx = surface_heights(box, px, py, -5.0)
    assert np.allclose(z_top, expected, atol=1e-12) and np.all(idx == 0)


def test_raster_is_the_highest_box_top_at_every_cell_centre():
    """The raster (a slice per unrotated box, the slab test for the others) equals the point query over
    every box, bit for bit, with boxes overlapping, reaching past the grid and one tilted."""
    rng = np.random.default_rng(5)
    low, size = rng.uniform(-0.3, 1.6, (12, 3)), rng.uniform(0.05, 0.8, (12, 3))
    boxes = [aabb_box(x, x + dx, y, y + dy, z - 1.0, z) for (x, y, z), (dx, dy, _) in zip(low, size)]
    tilted = np.array([0.7, 0.6, 0.1, 0.3, 0.2, 0.15, np.cos(0.2), np.sin(0.2), 0.0, 0.0])
    boxes = np.stack([*boxes, tilted])
    grid = Grid(x0=0.0, y0=0.0, hs=0.05, nx=30, ny=28)
    xs, ys = grid.centers()
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    expected, _ = surface_heights(boxes, gx.ravel(), gy.ravel(), -2.0)
    np.testing.assert_array_equal(raster_heights(boxes, grid, -2.0), expected.reshape(grid.shape))


def _step_scene():
    return np.stack([
        aabb_box(0.0, 3.0, -1.0, 1.0, -1.5, 0.0),  # ground
        aabb_box(1.0, 2.0, -0.5, 0.5, -1.5, 0.2),  # 0.2 m step: edges at x = 1, 2 and y = ±0.5
        aabb_box(2.4, 2.8, -0.3, 0.3, -1.5, 0.05),  # 5 cm bump: below edge_rise, never an edge
    ])


@pytest.mark.parametrize("hs, edge_width, xs, ys, cols, rows", [
    # hs 0.05: centres 0.975 | 1.025 and 1.975 | 2.025 (ix 19, 20, 39, 40); y centres ±0.475 / ±0.525.
    (0.05, 0.05, [19, 20, 39, 40], [9, 10, 29, 30], slice(20, 40), slice(10, 30)),
    # hs 0.1: centres 0.95 | 1.05 and 1.95 | 2.05 (distance 0.05 ≤ edge_width: still one per side).
    (0.1, 0.05, [9, 10, 19, 20], [4, 5, 14, 15], slice(10, 20), slice(5, 15)),
    # A 10 cm band at 5 cm cells: two cells per side.
    (0.05, 0.1, [18, 19, 20, 21, 38, 39, 40, 41], [8, 9, 10, 11, 28, 29, 30, 31], slice(20, 40), slice(10, 30)),
])
def test_edge_mask_known_step(hs, edge_width, xs, ys, cols, rows):
    grid = Grid(x0=0.0, y0=-1.0, hs=hs, nx=round(3 / hs), ny=round(2 / hs))
    h = raster_heights(_step_scene(), grid, -1.5)
    ix, iy = grid.cell_index(1.5, 0.0)
    assert h[ix, iy] == pytest.approx(0.2) and h[grid.cell_index(2.6, 0.0)] == pytest.approx(0.05)
    expected = np.zeros(grid.shape, bool)
    expected[xs, rows] = True  # x-steps, rows inside the step's y span
    expected[cols, ys] = True  # y-steps, columns inside its x span
    assert np.array_equal(edge_mask(h, hs, edge_width, 0.075), expected)


def test_edge_mask_on_gap_tile(tiles):
    ts = tiles[("gap", 0.0)]
    p, m = ts.params[0][0], ts.edge_mask[0, 0]
    ix, iy = ts.cell_index(p["gap_x"][0], 0.025)  # a 10 cm hole: its two cells are the far sides' edges
    assert m[ix - 3 : ix + 3, iy].tolist() == [False, True, True, True, True, False]
    assert not m[ts.cell_index(1.0, 0.0)]


# ---------------------------------------------------------------- tile choice and determinism


def test_curriculum_columns_follow_proportions():
    cfg = teacher_terrain_cfg()
    types = [choose_tile(cfg, 0, j, None)[0] for j in range(40)]
    expected = [15] * 8 + [16] * 8 + [17] * 8 + [18] * 8 + [19] * 8
    assert types == expected
    cam = camera_terrain_cfg()
    # cumulative .2 .4 .45 .65 .85 1.0 against j/20 + 0.001
    expected = [15] * 4 + [16] * 4 + [17] + [18] * 4 + [19] * 4 + [20] * 3
    assert [choose_tile(cam, 0, j, None)[0] for j in range(20)] == expected
    assert [choose_tile(cfg, i, 0, None)[1] for i in (0, 3, 9)] == pytest.approx([0.0, 1 / 3, 1.0])
    assert cam.horizontal_scale == 0.1 and cam.y_range == (-0.1, 0.1) and cam.num_cols == 20


def test_random_and_fixed_modes():
    cfg = eval_terrain_cfg()
    draws = [choose_tile(cfg, 0, 0, np.random.default_rng(s)) for s in range(400)]
    kinds = {t for t, _ in draws}
    assert kinds == {TerrainType.PARKOUR, TerrainType.HURDLE, TerrainType.STEP, TerrainType.GAP}
    diffs = np.array([d for _, d in draws])
    assert diffs.min() >= 0 and diffs.max() <= 1 and diffs.std() > 0.2
    ts = build_terrain(fixed_terrain_cfg("gap", 0.5, num_rows=1, num_cols=2))
    assert np.all(ts.tile_types == TerrainType.GAP) and np.all(ts.difficulty == 0.5)
    assert all(p["gap_size"] == pytest.approx(0.4) for p in ts.params[0])  # 0.1 + 0.7·0.5 → 8 cells
    with pytest.raises(KeyError):
        fixed_terrain_cfg("stairs", 0.5)
    with pytest.raises(ValueError):
        TerrainCfg(proportions={"hurdel": 1.0}).type_probabilities()


def test_determinism():
    cfg = camera_terrain_cfg(num_rows=2, num_cols=4, seed=11)
    a, b = build_terrain(cfg), build_terrain(cfg)
    for name in ("tile_types", "difficulty", "boxes", "num_boxes", "heights", "edge_mask", "goals", "spawn"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    c = build_terrain(camera_terrain_cfg(num_rows=2, num_cols=4, seed=12))
    assert not np.array_equal(a.boxes, c.boxes)
    assert a.heights.shape == (2, 4, 220, 80)


def test_reference_edge_mask_marks_the_lower_cell_of_x_steps_only():
    """The released code's x_edge_mask: a rise along x above 1.5 cells' width marks the lower cell,
    dilated by ⌊0.05 m / raster⌋ cells along x; a step along y or a low rise marks nothing."""
    from terrain import reference_edge_mask

    h = np.zeros((8, 6))
    h[5:, :] = 0.2  # a 0.2 m step up along x between cells 4 and 5
    h[:, 4:] += 0.3  # and one along y, which is not an edge there
    at_10cm = reference_edge_mask(h, 0.1)
    assert at_10cm[4].all() and at_10cm.sum() == 6  # the lower cell in every column, nothing else
    at_5cm = reference_edge_mask(h, 0.05)  # ⌊0.05/0.05⌋ = 1 cell of dilation along x
    assert at_5cm[3:6].all() and at_5cm.sum() == 18
    low = np.zeros((8, 6))
    low[5:, :] = 0.12  # below 0.15 m at 10 cm
    assert not reference_edge_mask(low, 0.1).any()
