"""Shared fixtures: Warp on the CPU, compiled once per session; small scenes of a few worlds."""

import os

import pytest
import warp as wp

os.environ.setdefault("MUJOCO_GL", "egl")
wp.config.log_level = wp.LOG_WARNING  # no per-module load lines
wp.set_device("cpu")


@pytest.fixture(scope="session")
def flat_terrain():
    import terrain

    return terrain.build_terrain(terrain.fixed_terrain_cfg("flat", 0.0, num_rows=1, num_cols=1))


@pytest.fixture(scope="session")
def gap_terrain():
    import terrain

    return terrain.build_terrain(terrain.fixed_terrain_cfg("gap", 1.0, num_rows=1, num_cols=1))
