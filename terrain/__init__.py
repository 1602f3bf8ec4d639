"""Extreme-parkour terrain as per-tile box lists (tile-local frame) plus grids derived from them."""

from terrain.boxes import BOX_DIM, TileSpec, aabb_box, quat_to_mat, static_boxes, tilted_box
from terrain.config import (
    NUM_GOALS,
    PRESETS,
    TerrainCfg,
    TerrainType,
    camera_terrain_cfg,
    eval_terrain_cfg,
    fixed_terrain_cfg,
    task_terrain_cfg,
    teacher_terrain_cfg,
)
from terrain.generators import GENERATORS, generate
from terrain.grid import TerrainSet, build_terrain, choose_tile, tile_grid
from terrain.raster import Grid, box_tops, edge_mask, raster_heights, reference_edge_mask, surface_heights

__all__ = [
    "BOX_DIM",
    "GENERATORS",
    "NUM_GOALS",
    "PRESETS",
    "Grid",
    "TerrainCfg",
    "TerrainSet",
    "TerrainType",
    "TileSpec",
    "aabb_box",
    "box_tops",
    "build_terrain",
    "camera_terrain_cfg",
    "choose_tile",
    "edge_mask",
    "reference_edge_mask",
    "eval_terrain_cfg",
    "fixed_terrain_cfg",
    "generate",
    "quat_to_mat",
    "raster_heights",
    "static_boxes",
    "surface_heights",
    "task_terrain_cfg",
    "teacher_terrain_cfg",
    "tile_grid",
    "tilted_box",
]
