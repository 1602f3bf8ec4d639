"""The deploy runtime's observation equals the training env's for the same robot state.

The runtime (legged_gym/deploy/) is fed what a robot measures, read here off the env's simulator: base
orientation and gyro, joint positions and velocities, foot contacts, the command and the waypoints.
It is built from the export metadata alone and imports nothing of the env (checked in a subprocess).
"""

import subprocess
import sys

import numpy as np
import pytest
import torch
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.deploy import ActionMapper, Command, Observer, RobotState, euler_xyz, heading_error
from legged_gym.envs.base.legged_robot import CONTACT_FORCE_N
from legged_gym.envs.export_metadata import export_metadata
from legged_gym.eval.protocols import PROTOCOLS
from legged_gym.runs import Evaluation, RunSpec, compose
from legged_gym.utils.task_registry import task_registry

STEPS = 24


def _env(task: str, num_envs: int):
    wp.set_device("cpu")
    env_cfg, _ = compose(RunSpec(task=task, variant=Evaluation(PROTOCOLS["paper"], num_envs=num_envs, seed=0)))[:2]
    env, _ = task_registry.make_env(task, env_cfg, device="cpu")
    return env, env_cfg


def _robot_state(env, i: int) -> RobotState:
    sim, scene = env.sim, env.scene
    return RobotState(base_quat_wxyz=sim.qpos[i, 3:7].double().numpy(), base_ang_vel=sim.qvel[i, 3:6].double().numpy(),
                      joint_pos=sim.qpos[i, scene.joint_qpos].double().numpy(),
                      joint_vel=sim.qvel[i, scene.joint_dof].double().numpy(),
                      foot_contact=(env.foot_force[i].norm(dim=-1) > CONTACT_FORCE_N).numpy())


def _command(env, i: int, teacher: bool) -> Command:
    if not teacher:  # the student's Δψ slots are zeroed: it predicts them from depth
        return Command(speed=float(env.commands[i]), flat_terrain=bool(env.is_flat[i]))
    goals, k = env.env_goals[i].double().numpy(), int(env.goal_idx[i])
    base_xy = env.base_pos[i, :2].double().numpy()
    _, _, yaw = euler_xyz(env.sim.qpos[i, 3:7].double().numpy())
    last = len(goals) - 1
    return Command(speed=float(env.commands[i]), delta_yaw=heading_error(goals[min(k, last), :2], base_xy, yaw),
                   delta_next_yaw=heading_error(goals[min(k + 1, last), :2], base_xy, yaw),
                   flat_terrain=bool(env.is_flat[i]))


@pytest.mark.parametrize("task, num_envs", [("go2_parkour_teacher", 3), ("go2_multiview", 2)])
def test_deploy_observation_equals_the_env_observation(task, num_envs):
    env, env_cfg = _env(task, num_envs)
    teacher = env_cfg.env.kind == "teacher"
    metadata = export_metadata(env, env_cfg, task, "run/model_0.pt")
    observers = [Observer(metadata) for _ in range(num_envs)]
    mappers = [ActionMapper(metadata) for _ in range(num_envs)]
    lay = env.layout
    keep = torch.ones(lay.num_obs)
    if not teacher:
        keep[slice(*lay.yaw_slice)] = 0.0
    gen = torch.Generator().manual_seed(0)
    obs, dones, resets = env.get_observations()["policy"], torch.zeros(num_envs, dtype=torch.bool), 0
    for step in range(STEPS):
        for i in range(num_envs):
            if dones[i]:
                observers[i].reset(), mappers[i].reset()
                resets += 1
            ours = observers[i].observe(_robot_state(env, i), _command(env, i, teacher))
            theirs = (obs[i] * keep).double().numpy()
            np.testing.assert_allclose(ours["proprio"], theirs[lay.proprio], atol=1e-5, err_msg=f"step {step}")
            np.testing.assert_allclose(ours["history"], theirs[lay.history], atol=1e-5, err_msg=f"step {step}")
            if teacher:
                o = observers[i]
                _, _, yaw = euler_xyz(env.sim.qpos[i, 3:7].double().numpy())
                base = env.base_pos[i].double().numpy()
                xy = torch.as_tensor(o.scan_world_xy(base[:2], yaw), dtype=torch.float32)
                heights = env.scandots.heights_at(env.tile_ids[i:i + 1], xy[None])[0].double().numpy()
                np.testing.assert_allclose(o.scandots(base, heights), theirs[lay.scan], atol=1e-5)
        actions = 2.0 * torch.randn(num_envs, env.num_actions, generator=gen)
        targets = [mappers[i].targets(actions[i].numpy()) for i in range(num_envs)]
        for i in range(num_envs):
            observers[i].record_action(mappers[i].clipped(actions[i].numpy()))
        if step == 12:  # env 0 upside down: its episode ends, the next observation is a fresh episode's
            env.sim.qpos[0, 3:7] = torch.tensor([0.0, 1.0, 0.0, 0.0])
        obs_td, _, dones, _ = env.step(actions)
        obs, dones = obs_td["policy"], dones.bool()
        ran = ~dones.numpy()  # a reset world's targets are back at the default pose
        np.testing.assert_allclose(np.stack(targets)[ran], env.sim.ctrl.double().numpy()[ran], atol=1e-5)
    assert resets >= 1  # the reset path was exercised


def test_the_runtime_imports_nothing_of_the_training_stack():
    code = ("import sys; import legged_gym.deploy; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('torch', 'warp', 'mujoco_warp', 'rsl_rl', 'terrain') "
            "or m.startswith(('legged_gym.envs', 'legged_gym.sim', 'legged_gym.sensors', 'legged_gym.utils'))]; "
            "print(bad); sys.exit(bool(bad))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_metadata_lists_every_proprio_term_the_runtime_builds():
    metadata = {"observation": {"proprio_terms": [["ang_vel", 3], ["unknown_term", 1]], "slices": {"proprio": [0, 4]},
                                "scales": {}, "history_len": 2, "history_zeroed": [0, 0]},
                "default_joint_angles": [0.0] * 12}
    with pytest.raises(ValueError, match="does not know: \\['unknown_term'\\]"):
        Observer(metadata)
    metadata["observation"]["slices"]["proprio"] = [0, 50]
    with pytest.raises(ValueError, match="add up to 4"):
        Observer(metadata)


def test_deploy_depth_processing_equals_the_sensors():
    """A rendered frame (with misses) and a random one through the runtime's NumPy crop, resize and
    normalisation equal the training sensor's torch processing."""
    from legged_gym.deploy import DepthProcessor
    from legged_gym.envs.export_metadata import depth_metadata
    from legged_gym.sensors.depth import process_depth

    env, env_cfg = _env("go2_multiview", 2)
    processor = DepthProcessor(depth_metadata(env, env_cfg, ("ego", "exo"), True))
    sensor = env.depth.sensor
    sensor.render_raw()
    rendered = sensor.raw.clone()
    assert (rendered == 0).any() and (rendered > 0).any()  # the exo camera sees past the tile: misses
    noise = torch.rand(rendered.shape, generator=torch.Generator().manual_seed(0)) * 4.0
    for raw in (rendered, torch.where(noise < 0.3, torch.zeros_like(noise), noise)):
        expected = process_depth(raw, sensor.cfg).numpy()
        for w in range(raw.shape[0]):
            for s in range(raw.shape[1]):
                np.testing.assert_allclose(processor.process(raw[w, s].double().numpy()), expected[w, s], atol=1e-5)
    with pytest.raises(ValueError, match="60×106"):
        processor.process(np.zeros((58, 87)))
