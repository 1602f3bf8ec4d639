"""Box rows and the small builder the generators use.

A box row is 10 floats `[cx, cy, cz, hx, hy, hz, qw, qx, qy, qz]`: centre, HALF sizes and a unit
quaternion (w first), in the tile-local frame. It is what MuJoCo's box geom takes (pos, size,
quat), so the same rows feed the simulator, the height grid and the tests.
"""

from dataclasses import dataclass, field

import numpy as np

from terrain.config import TerrainCfg

BOX_DIM = 10
# Support columns under a tilted stone: more columns, less lean on its high edge, more boxes.
STONE_SUPPORTS = 3


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in w, x, y, z order."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def aabb_box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> np.ndarray:
    """Axis-aligned box spanning [x0, x1] × [y0, y1] × [z0, z1]."""
    if not (x1 > x0 and y1 > y0 and z1 > z0):
        raise ValueError(f"empty box {(x0, x1, y0, y1, z0, z1)}")
    return np.array(
        [(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2, (x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2, 1, 0, 0, 0],
        dtype=np.float64,
    )


def tilted_box(x0: float, x1: float, yc: float, half_w: float, z_mid: float, slope: float, half_t: float):
    """Box rotated about x whose top face is z = z_mid + slope·(y − yc) over y ∈ yc ± half_w.

    `half_t` is the half thickness along the face normal. The top face spans exactly
    [yc − half_w, yc + half_w] horizontally, so its half size along the tilted axis is
    half_w / cos θ.
    """
    theta = np.arctan(slope)
    c, s = np.cos(theta), np.sin(theta)
    # Centre = top-face centre minus half_t along the face normal (0, −sin θ, cos θ).
    centre = [(x0 + x1) / 2, yc + half_t * s, z_mid - half_t * c]
    half = [(x1 - x0) / 2, half_w / c, half_t]
    quat = [np.cos(theta / 2), np.sin(theta / 2), 0.0, 0.0]
    return np.array([*centre, *half, *quat], dtype=np.float64)


@dataclass
class TileSpec:
    """One tile: its boxes, what each box is, the goal xy and the drawn obstacle parameters."""

    boxes: np.ndarray  # (n, 10) float64
    kinds: tuple  # (n,) str per box: ground, platform, pit, segment, hurdle, step, block, stone, ramp, support
    goals_xy: np.ndarray  # (NUM_GOALS, 2)
    params: dict


@dataclass
class BoxList:
    """Accumulates boxes with their kind; `finish` checks the tile's box budget."""

    cfg: TerrainCfg
    rows: list = field(default_factory=list)
    kinds: list = field(default_factory=list)

    def add(self, box: np.ndarray, kind: str) -> None:
        self.rows.append(box)
        self.kinds.append(kind)

    def block(self, x0, x1, y0, y1, z0, z1, kind):
        """Axis-aligned box, clipped to the tile's width."""
        half = self.cfg.tile_width / 2
        self.add(aabb_box(x0, x1, max(y0, -half), min(y1, half), z0, z1), kind)

    def column(self, x0, x1, y0, y1, top, kind):
        """Walkable block from `z_bottom` up to `top`, so its side walls are full vertical faces."""
        self.block(x0, x1, y0, y1, self.cfg.z_bottom, top, kind)

    def ground(self, top=0.0, kind="ground"):
        """The whole tile rectangle as one block with its top at `top` (ground or pit floor)."""
        self.column(0.0, self.cfg.tile_length, -self.cfg.tile_width / 2, self.cfg.tile_width / 2, top, kind)

    def stone(self, x0, x1, yc, z_mid, rise, kind="stone"):
        """A 1 m wide stone tilted across y: a tilted slab resting on vertical support columns.

        `rise` is the height above z_mid at the centre of the stone's outermost 5 cm lattice cell
        (the baseline's linspace(−rise, rise) over the stone's cells), so the slope is
        rise / (0.5 − lattice/2). The supports are STONE_SUPPORTS strips across y, each topped at
        the surface's lowest point over it, so the walls are vertical; only the slab's side face
        on the high edge leans out (≈ sin²θ / STONE_SUPPORTS: 8 cm wide at the steepest stone).
        """
        half_w = 0.5
        slope = rise / (half_w - self.cfg.lattice / 2)
        edges = yc + np.linspace(-half_w, half_w, STONE_SUPPORTS + 1)
        for lo, hi in zip(edges[:-1], edges[1:]):
            self.column(x0, x1, lo, hi, z_mid + slope * ((lo if slope >= 0 else hi) - yc), "support")
        # Thick enough to reach the supports: the surface rises `drop` across one strip.
        drop = 2 * half_w * abs(slope) / STONE_SUPPORTS
        half_t = 0.5 * drop / np.hypot(1.0, slope) + 0.005
        self.add(tilted_box(x0, x1, yc, half_w, z_mid, slope, half_t), kind)

    def finish(self, goals_xy, params) -> TileSpec:
        boxes = np.stack(self.rows)
        assert len(boxes) <= self.cfg.max_boxes, f"{len(boxes)} boxes > max_boxes={self.cfg.max_boxes}"
        goals = np.asarray(goals_xy, dtype=np.float64)
        return TileSpec(boxes=boxes, kinds=tuple(self.kinds), goals_xy=goals, params=params)


def static_boxes(cfg: TerrainCfg) -> np.ndarray:
    """Flat border at height 0 around the tile, the same for every tile: (4, 10).

    The strips reach `pad_width` into the tile, which is the baseline's 0.1 m rim at height 0
    along every tile edge (it bounds the pits of parkour and gap tiles).
    """
    L, hw, b, p, zb = cfg.tile_length, cfg.tile_width / 2, cfg.border_size, cfg.pad_width, cfg.z_bottom
    return np.stack(
        [
            aabb_box(-b, L + b, -hw - b, -hw + p, zb, 0.0),
            aabb_box(-b, L + b, hw - p, hw + b, zb, 0.0),
            aabb_box(-b, p, -hw, hw, zb, 0.0),
            aabb_box(L - p, L + b, -hw, hw, zb, 0.0),
        ]
    )
