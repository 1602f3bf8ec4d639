"""Build the whole tile grid: choose each tile's type and difficulty, generate it, derive its grids.

Every array is per tile in the tile-local frame (x ∈ [0, L] forward, y ∈ [−W/2, W/2]); a
simulator world holds one tile, so placing tile (r, c) in the world is the consumer's offset.
"""

from dataclasses import dataclass

import numpy as np

from terrain.boxes import BOX_DIM, static_boxes
from terrain.config import NUM_GOALS, TerrainCfg, TerrainType
from terrain.generators import generate
from terrain.raster import Grid, edge_mask, raster_heights, reference_edge_mask, surface_heights


@dataclass
class TerrainSet:
    """All tiles of a run. R = num_rows (difficulty), C = num_cols (type)."""

    tile_types: np.ndarray  # (R, C) int32, TerrainType values (15..20)
    difficulty: np.ndarray  # (R, C) float32
    boxes: np.ndarray  # (R, C, max_boxes, 10) float32; rows >= num_boxes are zeros
    num_boxes: np.ndarray  # (R, C) int32
    static_boxes: np.ndarray  # (S, 10) float32, the border, same for every tile
    heights: np.ndarray  # (R, C, NX, NY) float32, top z at cell centres (tile + static boxes)
    edge_mask: np.ndarray  # (R, C, NX, NY) bool
    reference_edge_mask: np.ndarray  # (R, C, NX, NY) bool, the released code's x-edges (its MEV only)
    goals: np.ndarray  # (R, C, 8, 3) float32, tile-local x, y and the surface z there
    spawn: np.ndarray  # (R, C, 3) float32, tile-local spawn x, y and the ground z there
    grid: Grid  # cell geometry of `heights` / `edge_mask`
    params: list  # [R][C] dicts of the drawn obstacle parameters

    @property
    def origin_xy(self) -> tuple:
        """Tile-local xy of the grid's corner: cell (ix, iy) starts at origin + (ix, iy)·hs."""
        return (self.grid.x0, self.grid.y0)

    @property
    def horizontal_scale(self) -> float:
        return self.grid.hs

    def cell_index(self, x, y) -> tuple:
        """(ix, iy) of the cells containing tile-local points x, y: floor((xy − origin)/hs), clipped."""
        return self.grid.cell_index(x, y)


def tile_grid(cfg: TerrainCfg) -> Grid:
    """Grid over the tile plus its border: x ∈ [−B, L+B], y ∈ [−W/2−B, W/2+B] at horizontal_scale."""
    b, hs = cfg.border_size, cfg.horizontal_scale
    nx = int(round((cfg.tile_length + 2 * b) / hs))
    ny = int(round((cfg.tile_width + 2 * b) / hs))
    return Grid(x0=-b, y0=-cfg.tile_width / 2 - b, hs=hs, nx=nx, ny=ny)


def choose_tile(cfg: TerrainCfg, row: int, col: int, rng: np.random.Generator) -> tuple:
    """(TerrainType, difficulty) of tile (row, col).

    Curriculum: difficulty = row/(num_rows−1); the type is the first whose cumulative share
    exceeds col/num_cols + 0.001 (the baseline's column split). Otherwise the difficulty is drawn
    from `rng`, U(difficulty_range), and so is the type, by proportions, unless `type_by_column`
    keeps the column split (the released evaluation's terrain). `fixed_type` / `fixed_difficulty`
    override either.
    """
    probs = cfg.type_probabilities()
    types = list(TerrainType)
    if cfg.curriculum:
        difficulty = row / (cfg.num_rows - 1) if cfg.num_rows > 1 else 0.0
    else:
        difficulty = float(rng.uniform(*cfg.difficulty_range))
    if cfg.curriculum or cfg.type_by_column:
        k = int(np.searchsorted(np.cumsum(probs), col / cfg.num_cols + 0.001, side="right"))
        terrain_type = types[min(k, len(types) - 1)]
    else:
        terrain_type = types[int(rng.choice(len(types), p=probs))]
    if cfg.fixed_type is not None:
        terrain_type = TerrainType.from_name(cfg.fixed_type)
    if cfg.fixed_difficulty is not None:
        difficulty = float(cfg.fixed_difficulty)
    return terrain_type, difficulty


def build_terrain(cfg: TerrainCfg) -> TerrainSet:
    """Generate every tile and its derived grids; deterministic given cfg.seed."""
    R, C, K = cfg.num_rows, cfg.num_cols, cfg.max_boxes
    grid = tile_grid(cfg)
    static = static_boxes(cfg)
    static_heights = raster_heights(static, grid, cfg.z_bottom)
    out = dict(
        tile_types=np.zeros((R, C), np.int32),
        difficulty=np.zeros((R, C), np.float32),
        boxes=np.zeros((R, C, K, BOX_DIM), np.float32),
        num_boxes=np.zeros((R, C), np.int32),
        heights=np.zeros((R, C, *grid.shape), np.float32),
        edge_mask=np.zeros((R, C, *grid.shape), bool),
        reference_edge_mask=np.zeros((R, C, *grid.shape), bool),
        goals=np.zeros((R, C, NUM_GOALS, 3), np.float32),
        spawn=np.zeros((R, C, 3), np.float32),
    )
    params = [[None] * C for _ in range(R)]
    for r in range(R):
        for c in range(C):
            rng = np.random.default_rng([cfg.seed, r, c])
            terrain_type, difficulty = choose_tile(cfg, r, c, rng)
            spec = generate(terrain_type, difficulty, rng, cfg)
            heights = raster_heights(spec.boxes, grid, cfg.z_bottom, base=static_heights).astype(np.float32)
            every_box = np.concatenate([spec.boxes, static])
            goal_z, _ = surface_heights(every_box, spec.goals_xy[:, 0], spec.goals_xy[:, 1], cfg.z_bottom)
            spawn_z, _ = surface_heights(every_box, [cfg.spawn_xy[0]], [cfg.spawn_xy[1]], cfg.z_bottom)
            out["tile_types"][r, c] = terrain_type
            out["difficulty"][r, c] = difficulty
            out["boxes"][r, c, : len(spec.boxes)] = spec.boxes
            out["num_boxes"][r, c] = len(spec.boxes)
            out["heights"][r, c] = heights
            out["edge_mask"][r, c] = edge_mask(heights, grid.hs, cfg.edge_width, cfg.edge_rise)
            out["reference_edge_mask"][r, c] = reference_edge_mask(heights, grid.hs)
            out["goals"][r, c] = np.column_stack([spec.goals_xy, goal_z])
            out["spawn"][r, c] = (*cfg.spawn_xy, spawn_z[0])
            params[r][c] = {"type": terrain_type.name.lower(), "difficulty": difficulty, **spec.params}
    return TerrainSet(static_boxes=static.astype(np.float32), grid=grid, params=params, **out)
