"""Per-world terrain: write a world's tile boxes into the terrain slots of its batched fields.

MuJoCo Warp does not recompute the pose of world-body geoms while stepping: it reads
`d.geom_xpos` / `d.geom_xmat`. So a tile is placed by writing the slot poses there and the
sizes (with their bounding box and sphere) into the world's own `geom_size` / `geom_aabb` /
`geom_rbound`. Writes are masked `torch.where`s: only the masked worlds change.
"""

import numpy as np
import torch

from legged_gym.sim.backend import WarpSim
from legged_gym.sim.model_builder import parked_box
from legged_gym.utils.math import quat_to_mat


def _padded_tile_boxes(boxes: np.ndarray, num_boxes: np.ndarray) -> np.ndarray:
    """(R, C, K, 10) → (R·C, K, 10) with the unused rows replaced by a parked box."""
    rows, cols, k, _ = boxes.shape
    flat = boxes.reshape(rows * cols, k, 10).copy()
    unused = np.arange(k)[None, :] >= num_boxes.reshape(-1, 1)
    flat[unused] = parked_box()
    return flat


class TerrainLayout:
    """Holds every tile's slot contents on the device and places tiles into worlds."""

    def __init__(self, sim: WarpSim, boxes: np.ndarray, num_boxes: np.ndarray, slot_ids: np.ndarray):
        k = boxes.shape[2]
        if len(slot_ids) != k or np.any(np.diff(slot_ids) != 1):
            raise ValueError(f"terrain needs {k} consecutive slot geoms, the model has {list(slot_ids)}")
        self.sim = sim
        self.slots = slice(int(slot_ids[0]), int(slot_ids[0]) + k)
        tiles = torch.as_tensor(_padded_tile_boxes(boxes, num_boxes), dtype=torch.float32, device=sim.device)
        self.pos = tiles[..., 0:3].contiguous()
        self.half = tiles[..., 3:6].contiguous()
        self.mat = quat_to_mat(tiles[..., 6:10]).contiguous()
        # MuJoCo's local bounding box of a box is centred at the geom with the half sizes.
        self.aabb = torch.stack([torch.zeros_like(self.half), self.half], dim=2)
        self.rbound = self.half.norm(dim=-1)

    def place(self, tile_ids: torch.Tensor, mask: torch.Tensor):
        """Put tile `tile_ids[w]` (flat index row·cols + col) into every masked world w."""
        sim, s = self.sim, self.slots
        m = mask.view(-1, 1, 1)
        sim.geom_xpos[:, s] = torch.where(m, self.pos[tile_ids], sim.geom_xpos[:, s])
        sim.geom_size[:, s] = torch.where(m, self.half[tile_ids], sim.geom_size[:, s])
        sim.geom_rbound[:, s] = torch.where(mask.view(-1, 1), self.rbound[tile_ids], sim.geom_rbound[:, s])
        m4 = mask.view(-1, 1, 1, 1)
        sim.geom_xmat[:, s] = torch.where(m4, self.mat[tile_ids], sim.geom_xmat[:, s])
        sim.geom_aabb[:, s] = torch.where(m4, self.aabb[tile_ids], sim.geom_aabb[:, s])
