"""sim2sim's world and probes, without an export: the tile's MuJoCo model, the physics settings a
probe changes and the sensor noise it adds (the runs themselves are tested in test_play.py)."""

import mujoco
import numpy as np

from legged_gym.deploy import RobotState
from legged_gym.scripts.sim2sim import NOISE_SCALES, Course, Probe, noisy, tile_set
from legged_gym.sim.scene import JOINTS

RUN_TERRAIN = {"preset": "teacher", "y_range": None, "horizontal_scale": None}
METADATA = {"joint_order": list(JOINTS), "kp": 30.0, "kd": 0.6}  # what a Course reads of an export


def test_a_probe_sets_the_physics_options_of_the_course():
    tiles = tile_set(RUN_TERRAIN, "teacher", "gap", 0.5, seed=1)
    trained = Course(tiles, METADATA).model.opt
    assert (trained.cone, trained.iterations, trained.timestep) == (mujoco.mjtCone.mjCONE_ELLIPTIC, 4, 0.005)
    probed = Course(tiles, METADATA, probe=Probe(cone="pyramidal", solver_iterations=2, timestep=0.002)).model.opt
    assert (probed.cone, probed.iterations, probed.timestep) == (mujoco.mjtCone.mjCONE_PYRAMIDAL, 2, 0.002)


def test_a_course_holds_the_tile_the_terrain_package_draws():
    tiles = tile_set(RUN_TERRAIN, "eval", "step", 1.0, seed=3, rows=5, cols=5)
    course = Course(tiles, METADATA, 1, 2)
    np.testing.assert_array_equal(course.goals, tiles.goals[1, 2])
    assert course.model.ngeom > Course(tile_set(RUN_TERRAIN, "teacher", "flat", 0.0, seed=3), METADATA).model.ngeom


def test_sensor_noise_stays_within_its_scales():
    state = RobotState(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), np.zeros(12), np.zeros(12), np.ones(4, bool))
    assert noisy(state, 0.0, np.random.default_rng(0)) is state
    rng = np.random.default_rng(0)
    for _ in range(50):
        n = noisy(state, 2.0, rng)
        assert np.abs(n.base_ang_vel).max() <= 2 * NOISE_SCALES["ang_vel"]
        assert np.abs(n.joint_pos).max() <= 2 * NOISE_SCALES["joint_pos"]
        assert np.abs(n.joint_vel).max() <= 2 * NOISE_SCALES["joint_vel"]
        assert abs(np.linalg.norm(n.base_quat_wxyz) - 1.0) < 1e-12
        tilt = 2 * np.arccos(min(1.0, abs(n.base_quat_wxyz[0])))
        assert tilt <= np.hypot(2, 2) * NOISE_SCALES["tilt"] + 1e-9
        assert n.foot_contact.all()
