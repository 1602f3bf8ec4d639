"""Terrain configuration: one dataclass plus the presets of the baseline's three uses.

Obstacle ranges that never change between uses (gap size formula, hurdle heights, ...) live in
terrain/generators.py next to the code that draws them; this file holds what a run may change.
"""

import math
from dataclasses import dataclass, field, replace
from enum import IntEnum

# Waypoints per tile: start-platform goal, 6 obstacle goals, final goal (baseline `num_goals`).
NUM_GOALS = 8


class TerrainType(IntEnum):
    """Tile types, numbered as the baseline's `env_class` so logs and rewards can be compared."""

    PARKOUR = 15  # tilted ramps over a pit
    HURDLE = 16
    FLAT = 17
    STEP = 18
    GAP = 19
    DEMO = 20

    @classmethod
    def from_name(cls, name: str) -> "TerrainType":
        return cls[name.upper()]


TYPE_NAMES = tuple(t.name.lower() for t in TerrainType)


def _real(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _whole(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# What `proportions` takes (a TerrainCfg's, a task's terrain section's), and the test.
PROPORTIONS = (f"a {{type: share}} dict over {', '.join(TYPE_NAMES)} (shares ≥ 0, a positive sum)",
               lambda v: isinstance(v, dict) and set(v) <= set(TYPE_NAMES) and all(map(_real, v.values()))
               and min(v.values(), default=0) >= 0 and sum(v.values()) > 0)


def _teacher_proportions() -> dict:
    return {"parkour": 0.2, "hurdle": 0.2, "flat": 0.2, "step": 0.2, "gap": 0.2, "demo": 0.0}


@dataclass
class TerrainCfg:
    # Tile: x ∈ [0, tile_length] forward, y ∈ [-tile_width/2, tile_width/2].
    tile_length: float = 18.0
    tile_width: float = 4.0
    num_rows: int = 10  # difficulty axis
    num_cols: int = 40  # type axis
    # Type share per name (keys: TerrainType names in lower case; missing = 0; normalised).
    proportions: dict = field(default_factory=_teacher_proportions)
    # True: difficulty = row/(num_rows-1), type from the column. False: both drawn per tile, unless
    # type_by_column (the released evaluation: type from the column, difficulty drawn per tile).
    curriculum: bool = True
    type_by_column: bool = False
    difficulty_range: tuple = (0.0, 1.0)  # non-curriculum difficulty U(lo, hi)
    fixed_type: str | None = None  # every tile of this type (overrides proportions)
    fixed_difficulty: float | None = None  # every tile at this difficulty
    seed: int = 0
    # Lateral offset range of goals / obstacle bands (teacher ±0.4, camera ±0.1).
    y_range: tuple = (-0.4, 0.4)
    platform_len: float = 2.5  # flat start platform at height 0
    spawn_xy: tuple = (1.0, 0.0)  # baseline env origin: tile start + 1 m
    goal_end_margin: float = 0.45  # final goal x <= tile_length - margin
    # Obstacle geometry is drawn on the baseline's 5 cm lattice whatever the raster scale.
    lattice: float = 0.05
    # Geometry limits.
    z_bottom: float = -1.5  # every walking surface box reaches down here (below the 1 m pits)
    max_boxes: int = 32
    border_size: float = 2.0  # flat ground at 0 around the tile (static boxes)
    pad_width: float = 0.1  # baseline's 0.1 m rim at height 0 inside the tile edge
    # Derived grids.
    horizontal_scale: float = 0.05  # height grid cell size
    edge_width: float = 0.05  # cells whose centre is this close to a step are edge cells
    edge_rise: float = 0.075  # a neighbour height difference above this is a step

    def type_probabilities(self) -> list:
        """Normalised share of each TerrainType, in enum order (the curriculum's column order)."""
        takes, ok = PROPORTIONS
        if not ok(self.proportions):
            raise ValueError(f"proportions must be {takes}, got {self.proportions!r}")
        p = [float(self.proportions.get(name, 0.0)) for name in TYPE_NAMES]
        return [v / sum(p) for v in p]


def teacher_terrain_cfg(**overrides) -> TerrainCfg:
    """Teacher (scandots) training: 10 × 40 curriculum, five parkour types at 0.2 each."""
    return replace(TerrainCfg(), **overrides)


def camera_terrain_cfg(**overrides) -> TerrainCfg:
    """Student (depth) distillation: 10 × 20 tiles at 10 cm, with demo courses, narrow goal band."""
    cfg = TerrainCfg(
        num_cols=20,
        horizontal_scale=0.1,
        proportions={"parkour": 0.2, "hurdle": 0.2, "flat": 0.05, "step": 0.2, "gap": 0.2, "demo": 0.15},
        y_range=(-0.1, 0.1),
    )
    return replace(cfg, **overrides)


def eval_terrain_cfg(**overrides) -> TerrainCfg:
    """Evaluation: 5 × 5 tiles, random difficulty U(0, 1), four obstacle types at 0.25 each."""
    cfg = TerrainCfg(
        num_rows=5,
        num_cols=5,
        curriculum=False,
        difficulty_range=(0.0, 1.0),
        proportions={"parkour": 0.25, "hurdle": 0.25, "step": 0.25, "gap": 0.25},
    )
    return replace(cfg, **overrides)


# A task's terrain config names one of these (`terrain.preset` in the env config).
PRESETS = {"teacher": teacher_terrain_cfg, "camera": camera_terrain_cfg, "eval": eval_terrain_cfg}
# The keys of a task's terrain section that set a preset's field (their default None keeps the preset's, so
# their type is not the default's): the field, what the key takes and the test, checked before any tile is
# built (a bad --env_set value fails here, not deep in the tile generators).
SECTION_FIELDS = {
    "num_rows": ("num_rows", "a whole number ≥ 1", lambda v: _whole(v) and v >= 1),
    "num_cols": ("num_cols", "a whole number ≥ 1", lambda v: _whole(v) and v >= 1),
    "horizontal_scale": ("horizontal_scale", "a number > 0 (m)", lambda v: _real(v) and v > 0),
    "y_range": ("y_range", "[lo, hi] (m) with lo ≤ hi", lambda v: isinstance(v, (list, tuple)) and len(v) == 2
                and all(map(_real, v)) and v[0] <= v[1]),
    "proportions": ("proportions", *PROPORTIONS),
    "only_type": ("fixed_type", f"one of {', '.join(TYPE_NAMES)}", lambda v: v in TYPE_NAMES),
    "difficulty": ("fixed_difficulty", "a number in [0, 1]", lambda v: _real(v) and 0 <= v <= 1),
    "seed": ("seed", "a whole number ≥ 0", lambda v: _whole(v) and v >= 0),
}


def task_terrain_cfg(task_terrain, seed: int) -> TerrainCfg:
    """The TerrainCfg of a task's `terrain` section (an object with its fields as attributes, e.g. the env
    config's class, or a run's saved section): its preset, with the fields it sets (None: the preset's;
    SECTION_FIELDS, ValueError naming the key for a value it does not take). `seed` (the env's) draws the
    tiles unless the section names its own (an evaluation's tile seed)."""
    field = lambda key: getattr(task_terrain, key, None)  # noqa: E731  (a saved run may predate a field)
    if field("preset") not in PRESETS:
        raise ValueError(f"unknown terrain preset '{field('preset')}'; choose from {sorted(PRESETS)}")
    overrides = {"seed": seed}
    for key, (name, takes, ok) in SECTION_FIELDS.items():
        if field(key) is not None:
            if not ok(field(key)):
                raise ValueError(f"terrain.{key} must be {takes}, got {field(key)!r}")
            overrides[name] = field(key)
    if field("types_by_column"):
        overrides["type_by_column"] = True
    return PRESETS[field("preset")](**overrides)


def fixed_terrain_cfg(terrain: str, difficulty: float, **overrides) -> TerrainCfg:
    """Every tile the same type at one difficulty (e.g. `play.py --terrain gap --difficulty 0.5`)."""
    TerrainType.from_name(terrain)  # fail early on a typo
    cfg = TerrainCfg(num_rows=5, num_cols=5, curriculum=False, fixed_type=terrain, fixed_difficulty=difficulty)
    return replace(cfg, **overrides)
