"""Scandots: terrain heights on a yaw-aligned grid around the base, read from the tile height grid.

The grid and the lookup follow the baseline: x ∈ {−0.45, −0.30, …, 1.20} (12) × y ∈ {−0.75, …,
0.75} (11) in the base's yaw frame, and each point reads the minimum of the cell it falls in and
its +x and +y neighbours (conservative at edges). The heights come from the same box description
as the MuJoCo geoms (terrain/raster.py), so no ray casting is needed per step.
"""

from dataclasses import dataclass

import torch


# The observation of a scan point: base height − SCAN_HEIGHT_OFFSET − terrain height, clipped to ±SCAN_CLIP m.
SCAN_HEIGHT_OFFSET = 0.3
SCAN_CLIP = 1.0


@dataclass
class ScandotCfg:
    x_points: tuple = tuple(round(-0.45 + 0.15 * i, 2) for i in range(12))
    y_points: tuple = tuple(round(-0.75 + 0.15 * i, 2) for i in range(11))


class ScandotSensor:
    """Samples `heights[tile]` (T, NX, NY) at the scan points of each world."""

    def __init__(self, cfg: ScandotCfg, heights: torch.Tensor, origin_xy, horizontal_scale: float):
        self.heights = heights
        self.origin = torch.as_tensor(origin_xy, dtype=heights.dtype, device=heights.device)
        self.hs = horizontal_scale
        xs = torch.tensor(cfg.x_points, device=heights.device)
        ys = torch.tensor(cfg.y_points, device=heights.device)
        gx, gy = torch.meshgrid(xs, ys, indexing="ij")
        self.points = torch.stack([gx.flatten(), gy.flatten()], dim=1)  # (P, 2), base yaw frame
        self.num_points = self.points.shape[0]

    def world_points(self, base_xy: torch.Tensor, yaw: torch.Tensor) -> torch.Tensor:
        """(N, P, 2) tile-local xy of the scan points."""
        c, s = torch.cos(yaw).unsqueeze(1), torch.sin(yaw).unsqueeze(1)
        px, py = self.points[:, 0], self.points[:, 1]
        return torch.stack([c * px - s * py, s * px + c * py], dim=2) + base_xy.unsqueeze(1)

    def heights_at(self, tile_ids: torch.Tensor, xy: torch.Tensor) -> torch.Tensor:
        """(N, P) grid height under tile-local points `xy` (N, P, 2) of tile `tile_ids` (N,)."""
        nx, ny = self.heights.shape[1:]
        idx = torch.floor((xy - self.origin) / self.hs).long()
        ix = idx[..., 0].clamp(0, nx - 2)
        iy = idx[..., 1].clamp(0, ny - 2)
        t = tile_ids.unsqueeze(1).expand_as(ix)
        h = self.heights
        return torch.minimum(torch.minimum(h[t, ix, iy], h[t, ix + 1, iy]), h[t, ix, iy + 1])

    def measure(self, tile_ids, base_xy, yaw) -> torch.Tensor:
        return self.heights_at(tile_ids, self.world_points(base_xy, yaw))
