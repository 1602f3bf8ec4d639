"""Shared fixtures: Warp on the CPU, compiled once per session; small scenes of a few worlds."""

import os

import pytest
import torch
import warp as wp

os.environ.setdefault("MUJOCO_GL", "egl")
wp.config.log_level = wp.LOG_WARNING  # no per-module load lines
wp.set_device("cpu")
# One thread per test process: the suite's tensors are small, so a second intra-op thread only adds
# synchronisation (a teacher's training test took 30% less time here), and pytest-xdist's two workers
# (pytest.ini) each take one of CI's two cores.
torch.set_num_threads(1)


@pytest.fixture(scope="session")
def flat_terrain():
    import terrain

    return terrain.build_terrain(terrain.fixed_terrain_cfg("flat", 0.0, num_rows=1, num_cols=1))


@pytest.fixture(scope="session")
def gap_terrain():
    import terrain

    return terrain.build_terrain(terrain.fixed_terrain_cfg("gap", 1.0, num_rows=1, num_cols=1))
