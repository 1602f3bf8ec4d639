"""Height grid and edge mask, computed from the box rows themselves.

Heights come from an exact vertical line vs oriented box test (slab test in each box's frame),
so the grid, the goals and the MuJoCo geoms are one description and cannot disagree.
"""

from dataclasses import dataclass

import numpy as np

from terrain.boxes import BOX_DIM, quat_to_mat

# A line exactly on a box's side face counts as hitting it (so the cell takes the higher
# surface): cell centres sit on edges of the 5 cm obstacle lattice when the grid is 10 cm.
_TOL = 1e-7


@dataclass(frozen=True)
class Grid:
    """Regular cell grid. Cell (ix, iy) covers [x0 + ix·hs, x0 + (ix+1)·hs) × [y0 + iy·hs, …)
    and is sampled at its centre (x0 + (ix+0.5)·hs, y0 + (iy+0.5)·hs)."""

    x0: float
    y0: float
    hs: float
    nx: int
    ny: int

    @property
    def shape(self) -> tuple:
        return (self.nx, self.ny)

    def centers(self) -> tuple:
        """Cell-centre coordinates: xs (nx,), ys (ny,)."""
        return self.x0 + (np.arange(self.nx) + 0.5) * self.hs, self.y0 + (np.arange(self.ny) + 0.5) * self.hs

    def cell_index(self, x, y) -> tuple:
        """Indices (ix, iy) of the cells containing points x, y (arrays), clipped to the grid."""
        ix = np.floor((np.asarray(x) - self.x0) / self.hs).astype(np.int64)
        iy = np.floor((np.asarray(y) - self.y0) / self.hs).astype(np.int64)
        return np.clip(ix, 0, self.nx - 1), np.clip(iy, 0, self.ny - 1)


def box_tops(boxes: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Top surface z of every box above every point: (N, B), −inf where the vertical line misses.

    The line (x, y, −t) is intersected with each box's three slabs in the box frame; the box's
    top is where the line enters, i.e. the largest z of the intersection interval.
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, BOX_DIM)
    rot = quat_to_mat(boxes[:, 6:10])  # (B, 3, 3), columns = box axes in the tile frame
    half = boxes[:, 3:6]
    rel = np.stack(
        [np.asarray(x, np.float64)[:, None] - boxes[:, 0], np.asarray(y, np.float64)[:, None] - boxes[:, 1]], -1
    )  # (N, B, 2); the line's point at z = 0 is (x, y, 0)
    # Box-frame origin o_k = Σ_j R[j,k]·(p − c)_j and direction d_k = R^T(0, 0, −1) = −R[2,k].
    origin = rel[..., 0:1] * rot[:, 0, :] + rel[..., 1:2] * rot[:, 1, :] - boxes[:, 2:3] * rot[:, 2, :]
    direction = np.broadcast_to(-rot[:, 2, :], origin.shape)
    parallel = np.abs(direction) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - origin) / direction
        t2 = (half - origin) / direction
    inside = np.abs(origin) <= half + _TOL
    t_lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    t_enter, t_exit = t_lo.max(-1), t_hi.min(-1)
    return np.where(t_enter <= t_exit + _TOL, -t_enter, -np.inf)


def surface_heights(boxes: np.ndarray, x, y, z_bottom: float) -> tuple:
    """Highest box top under each point and which box it is: (z (N,), index (N,), −1 = none → z_bottom)."""
    x, y = np.atleast_1d(np.asarray(x, np.float64)), np.atleast_1d(np.asarray(y, np.float64))
    tops = box_tops(boxes, x, y)
    idx = np.argmax(tops, axis=1)
    z = tops[np.arange(len(x)), idx]
    hit = np.isfinite(z)
    return np.where(hit, z, z_bottom), np.where(hit, idx, -1)


def _footprint(box: np.ndarray) -> tuple:
    """Tile-frame xy bounds of a box: centre ± Σ_k |R[:, k]|·h_k."""
    ext = np.abs(quat_to_mat(box[6:10])) @ box[3:6]
    return box[0] - ext[0], box[0] + ext[0], box[1] - ext[1], box[1] + ext[1]


def raster_heights(boxes: np.ndarray, grid: Grid, z_bottom: float, base: np.ndarray | None = None) -> np.ndarray:
    """Height grid (nx, ny) float64: the highest box top at each cell centre, z_bottom under no box.

    Each box is evaluated only on the cells under its footprint (vectorised over those cells); an
    unrotated box needs no slab test there (its top covers the footprint), which makes a 400-tile
    build 3.6x faster. `base` is a grid to start from (e.g. static boxes).
    """
    heights = np.full(grid.shape, z_bottom, np.float64) if base is None else np.array(base, np.float64)
    for box in np.asarray(boxes, np.float64).reshape(-1, BOX_DIM):
        unrotated = box[6] == 1.0 and not box[7:10].any()
        xlo, xhi, ylo, yhi = _footprint(box)
        i0 = max(int(np.ceil((xlo - grid.x0) / grid.hs - 0.5 - 1e-6)), 0)
        i1 = min(int(np.floor((xhi - grid.x0) / grid.hs - 0.5 + 1e-6)), grid.nx - 1)
        j0 = max(int(np.ceil((ylo - grid.y0) / grid.hs - 0.5 - 1e-6)), 0)
        j1 = min(int(np.floor((yhi - grid.y0) / grid.hs - 0.5 + 1e-6)), grid.ny - 1)
        if i1 < i0 or j1 < j0:
            continue
        window = heights[i0 : i1 + 1, j0 : j1 + 1]
        if unrotated:  # every cell under the footprint is under the top face: the slab test gives cz + hz
            np.maximum(window, box[2] + box[5], out=window)
            continue
        xs = grid.x0 + (np.arange(i0, i1 + 1) + 0.5) * grid.hs
        ys = grid.y0 + (np.arange(j0, j1 + 1) + 0.5) * grid.hs
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        top = box_tops(box, gx.ravel(), gy.ravel())[:, 0].reshape(gx.shape)
        np.maximum(window, top, out=window)
    return heights


def edge_mask(heights: np.ndarray, hs: float, edge_width: float, edge_rise: float) -> np.ndarray:
    """Cells whose centre lies within `edge_width` of a vertical step, measured along the step's axis.

    A step is the boundary between two neighbouring cells (in x or in y) whose heights differ by
    more than `edge_rise`. The k-th cell away from it (k = 0 touches it) has its centre at
    (k + 0.5)·hs, so `edge_width` = 0.05 marks one cell per side at hs 0.05 and at hs 0.1.
    """
    mask = np.zeros(heights.shape, dtype=bool)
    reach = max(int(np.floor(edge_width / hs - 0.5 + 1e-9)) + 1, 0)  # cells per side
    for axis in (0, 1):
        marked = np.moveaxis(mask, axis, 0)  # a view: writing it writes `mask`
        step = np.abs(np.diff(np.moveaxis(heights, axis, 0), axis=0)) > edge_rise  # between i and i+1
        n = len(step)
        for k in range(min(reach, n)):
            marked[: n - k] |= step[k:]  # cell i−k on the low side of step i
            marked[1 + k :] |= step[: n - k]  # cell i+1+k on the high side
    return mask


def reference_edge_mask(heights: np.ndarray, hs: float, slope_threshold: float = 1.5,
                        edge_width: float = 0.05) -> np.ndarray:
    """The released code's edge cells (its `x_edge_mask`, which its MEV counts): the lower cell of
    every step along x whose rise exceeds slope_threshold·hs (0.15 m at 10 cm), dilated by
    ⌊edge_width/hs⌋ cells along x (none at 10 cm). Steps along y are not edges there.
    Source: Remy-Rahem-UdeS/multiview-parkour, legged_gym/legged_gym/utils/terrain.py
    (convert_heightfield_to_trimesh's `move_x != 0`, and the binary dilation after its call)."""
    rise = np.diff(heights, axis=0)
    lower = np.zeros(heights.shape, dtype=bool)
    lower[:-1] |= rise > slope_threshold * hs  # cell i below cell i+1
    lower[1:] |= -rise > slope_threshold * hs  # cell i+1 below cell i
    mask = lower.copy()
    for k in range(1, int(edge_width / hs + 1e-9) + 1):
        mask[k:] |= lower[:-k]
        mask[:-k] |= lower[k:]
    return mask
