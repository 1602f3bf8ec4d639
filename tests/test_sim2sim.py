"""sim2sim's world and probes, without an export: the tile's MuJoCo model, the physics settings a
probe changes, the sensor noise it adds and the student's cameras (the runs themselves are tested in
test_play.py and test_play_student.py)."""

import mujoco
import numpy as np
import torch
import warp as wp

from legged_gym.deploy import RobotState
from legged_gym.envs.export_metadata import depth_metadata
from legged_gym.runs import Play
from legged_gym.eval.sim2sim_world import NOISE_SCALES, CameraRig, Course, Probe, noisy, tile_set
from legged_gym.sim.scene import JOINTS
from legged_gym.utils.config import class_to_dict
from legged_gym.utils.task_registry import task_registry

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


def test_the_camera_rig_renders_what_the_training_sensor_renders():
    """The student's two cameras in C MuJoCo (OpenGL depth through the runtime's processing) against
    MuJoCo Warp's ray-cast sensor, for the same robot state, tile and camera poses."""
    wp.set_device("cpu")
    env_cfg, _ = task_registry.get_cfgs("go2_multiview")
    Play("step", 0.5).apply(env_cfg)
    env_cfg.env.num_envs = 2
    env, _ = task_registry.make_env("go2_multiview", env_cfg, device="cpu")
    for _ in range(8):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    run = {"env_cfg": class_to_dict(env_cfg)}
    tiles = tile_set(run["env_cfg"]["terrain"], "eval", "step", 0.5, env_cfg.seed, 5, 5)
    metadata = {**METADATA, "depth": depth_metadata(env, env_cfg, ("ego", "exo"), True)}
    trained = env.depth.sensor.render()
    for w in range(env.num_envs):  # env k is on tile k of the evaluation set, as in play.py
        course = Course(tiles, metadata, w // 5, w % 5)
        course.data.qpos[:] = env.sim.qpos[w].double().numpy()
        rig = CameraRig(course, metadata, run)
        for field in ("cam_pos0", "cam_mat0", "cam_quat"):
            getattr(rig, field)[0] = getattr(env.sim, field)[w]
        gap = (rig.render()[0] - trained[w]).abs()
        rig.close()
        assert gap.mean() < 1e-4 and gap.max() < 5e-3  # normalised depth: 5e-3 is 1.5 cm of the 3 m range
