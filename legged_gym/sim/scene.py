"""The Go2 on per-world parkour tiles: simulator, terrain layout, randomiser and the ids the env reads."""

import mujoco
import numpy as np
import torch

from legged_gym.sim.backend import SimCfg, WarpSim
from legged_gym.sim.model_builder import (
    GO2_XML,
    TERRAIN_BORDER_PREFIX,
    TERRAIN_SLOT_PREFIX,
    build_spec,
    geom_ids_with_prefix,
)
from legged_gym.sim.randomization import DomainRandCfg, DomainRandomizer
from legged_gym.sim.terrain_layout import TerrainLayout

LEGS = ("FL", "FR", "RL", "RR")
JOINTS = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in ("hip", "thigh", "calf"))


def _body_ids(mjm, names):
    return [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]


class Go2Scene:
    def __init__(self, terrain, num_worlds: int, device: str, sim_cfg: SimCfg, dr_cfg: DomainRandCfg, seed: int = 0,
                 robot_xml: str = GO2_XML):
        self.terrain = terrain
        self.mjm = build_spec(terrain.boxes.shape[2], terrain.static_boxes, robot_xml).compile()
        self.sim = WarpSim(self.mjm, num_worlds, device, sim_cfg)
        mjm, dev = self.mjm, self.sim.device
        self.base_body = mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_BODY, "base")
        self.foot_bodies = torch.tensor(_body_ids(mjm, [f"{leg}_foot" for leg in LEGS]), device=dev)
        self.penalised_bodies = torch.tensor(
            _body_ids(mjm, [f"{leg}_{part}" for leg in LEGS for part in ("thigh", "calf")]), device=dev
        )
        joint_ids = [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_JOINT, j) for j in JOINTS]
        self.joint_qpos = torch.tensor(mjm.jnt_qposadr[joint_ids], device=dev)
        self.joint_dof = torch.tensor(mjm.jnt_dofadr[joint_ids], device=dev)
        self.joint_range = torch.tensor(mjm.jnt_range[joint_ids], device=dev, dtype=torch.float32)
        self.torque_limits = torch.tensor(mjm.actuator_forcerange[:, 1], device=dev, dtype=torch.float32)
        self.ego_camera = mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_CAMERA, "ego_camera")
        self.exo_camera = mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_CAMERA, "exo_camera")

        slot_ids = geom_ids_with_prefix(mjm, TERRAIN_SLOT_PREFIX)
        terrain_geoms = np.concatenate([slot_ids, geom_ids_with_prefix(mjm, TERRAIN_BORDER_PREFIX)])
        self.layout = TerrainLayout(self.sim, terrain.boxes, terrain.num_boxes, slot_ids)
        self.generator = torch.Generator(device=dev).manual_seed(seed)
        self.randomizer = DomainRandomizer(self.sim, dr_cfg, terrain_geoms, self.base_body, self.generator)

        rows, cols = terrain.tile_types.shape
        self.num_cols = cols
        self.heights = torch.as_tensor(terrain.heights.reshape(rows * cols, *terrain.heights.shape[2:]), device=dev)
        self.edge_mask = torch.as_tensor(terrain.edge_mask.reshape(rows * cols, *terrain.edge_mask.shape[2:]),
                                         device=dev)
        self.reference_edge_mask = torch.as_tensor(
            terrain.reference_edge_mask.reshape(rows * cols, *terrain.reference_edge_mask.shape[2:]), device=dev)
        self.goals = torch.as_tensor(terrain.goals.reshape(rows * cols, *terrain.goals.shape[2:]), device=dev)
        self.spawn = torch.as_tensor(terrain.spawn.reshape(rows * cols, 3), device=dev, dtype=torch.float32)
        self.tile_types = torch.as_tensor(terrain.tile_types.reshape(-1), device=dev)
        self.origin_xy = tuple(float(v) for v in terrain.origin_xy)
        self._origin = torch.tensor(self.origin_xy, device=dev)
        self.horizontal_scale = float(terrain.horizontal_scale)

    def tile_index(self, level: torch.Tensor, column: torch.Tensor) -> torch.Tensor:
        return level * self.num_cols + column

    def cell_index(self, xy: torch.Tensor):
        """Grid cell (ix, iy) containing tile-local points xy (..., 2), clamped to the grid."""
        nx, ny = self.heights.shape[1:]
        idx = torch.floor((xy - self._origin) / self.horizontal_scale).long()
        return idx[..., 0].clamp(0, nx - 1), idx[..., 1].clamp(0, ny - 1)

    def default_qpos(self, base_pos: torch.Tensor, joint_pos: torch.Tensor) -> torch.Tensor:
        """Full qpos (N, nq): base at `base_pos`, upright and facing +x, joints at `joint_pos`."""
        n = base_pos.shape[0]
        qpos = torch.zeros(n, self.mjm.nq, device=base_pos.device)
        qpos[:, 0:3] = base_pos
        qpos[:, 3] = 1.0
        qpos[:, self.joint_qpos] = joint_pos
        return qpos
