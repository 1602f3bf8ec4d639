"""The parkour env: registry, VecEnv contract, safe resets, pushes, observation layout."""

import json
import math

import pytest
import torch

import legged_gym.envs  # noqa: F401
from legged_gym.envs.base.legged_robot import LeggedRobot
from legged_gym.envs.go2.multiview import MultiViewParkour
from legged_gym.utils.task_registry import UnknownTaskError, task_registry
from rsl_rl_ext.modules.obs_layout import ObsLayout


def small_cfg(num_envs=3, **terrain):
    env_cfg, _ = task_registry.get_cfgs("go2_parkour_teacher")
    env_cfg.env.num_envs = num_envs
    env_cfg.terrain.num_rows = terrain.get("num_rows", 2)
    env_cfg.terrain.num_cols = terrain.get("num_cols", 5)
    return env_cfg


def make_env(cfg):
    env, _ = task_registry.make_env("go2_parkour_teacher", cfg, device="cpu")
    return env


def test_every_task_states_its_kind_and_an_env_refuses_the_other():
    for name in task_registry.task_classes:
        env_cfg, train_cfg = task_registry.get_cfgs(name)
        student = hasattr(train_cfg, "student")
        assert env_cfg.env.kind == ("student" if student else "teacher"), name
        assert task_registry.task_classes[name].KIND == env_cfg.env.kind, name
    with pytest.raises(ValueError, match="LeggedRobot runs teacher tasks; this config's env.kind is 'student'"):
        LeggedRobot(task_registry.get_cfgs("go2_multiview")[0])
    with pytest.raises(ValueError, match="MultiViewParkour runs student tasks"):
        MultiViewParkour(task_registry.get_cfgs("go2_parkour_teacher")[0])


def test_unknown_task_names_the_registered_ones():
    with pytest.raises(UnknownTaskError, match="go2_parkour_teacher"):
        task_registry.get_cfgs("go2_parkor")
    assert "go2_parkour_teacher" in task_registry.task_classes


def test_configs_are_fresh_copies():
    a, _ = task_registry.get_cfgs("go2_parkour_teacher")
    a.env.num_envs = 1
    b, _ = task_registry.get_cfgs("go2_parkour_teacher")
    assert b.env.num_envs == 6144  # the baseline teacher's env count, untouched by a's edit


def test_step_contract_and_observation_layout():
    env = make_env(small_cfg())
    obs = env.get_observations()
    layout = ObsLayout()
    assert obs["policy"].shape == (3, layout.num_obs) == (3, 714)
    o, rew, dones, extras = env.step(torch.zeros(3, 12))
    assert rew.shape == (3,) and dones.shape == (3,) and extras["time_outs"].shape == (3,)
    p = o["policy"]
    assert torch.isfinite(p).all()
    assert torch.equal(p[:, 7], env.commands)
    assert ((env.commands >= 0.3) & (env.commands <= 0.8)).all()
    torch.testing.assert_close(p[:, layout.priv_explicit], env.base_lin_vel * 2.0)
    torch.testing.assert_close(p[:, layout.priv_latent], env.scene.randomizer.privileged_params())
    hist = p[:, layout.history].view(3, 10, 50)
    assert (hist[:, :, 5:7] == 0).all(), "the history carries no heading"
    torch.testing.assert_close(p[:, 46:50], env.contact_filt.float() - 0.5)


def _rollout(env, steps, poison_at=None):
    for k in range(steps):
        if k == poison_at:
            env.sim.qvel[1, :] = float("nan")
        env.step(torch.full((env.num_envs, 12), 0.1))
    return env.get_observations()["policy"].clone()


def test_a_nan_world_is_reset_and_the_others_are_bit_identical():
    clean = _rollout(make_env(small_cfg()), 8)
    env = make_env(small_cfg())
    poisoned = _rollout(env, 8, poison_at=4)
    assert int(env.bad_world_count) == 1
    assert torch.isfinite(poisoned).all()
    assert env.episode_length_buf[1] == 3  # reset after step 5, then 3 more steps
    assert torch.equal(poisoned[0], clean[0]) and torch.equal(poisoned[2], clean[2])


def test_pushes_come_every_push_interval():
    cfg = small_cfg(num_envs=2)
    cfg.domain_rand.push_interval_s = 0.1  # 5 control steps
    env = make_env(cfg)
    calls = []
    real = env.scene.randomizer.pushed_velocity
    env.scene.randomizer.pushed_velocity = lambda v: calls.append(env.common_step_counter) or real(v)
    for _ in range(12):
        env.step(torch.zeros(2, 12))
    assert calls == [5, 10]


def test_terminations_fall_flip_timeout_and_all_goals():
    env = make_env(small_cfg(num_envs=4))
    env.step(torch.zeros(4, 12))
    q = env.sim.qpos
    q[0, 3:7] = torch.tensor([0.6967, 0.7174, 0.0, 0.0])  # rolled by 1.6 rad
    q[1, 2] = -0.5  # below the terrain (in a pit)
    env.episode_length_buf[2] = env.max_episode_length
    env.goal_idx[3] = env.cfg.env.num_goals
    _, _, _, extras = env.step(torch.zeros(4, 12))
    assert extras["step"].fell.tolist() == [True, True, False, False]
    assert not extras["step"].diverged.any()
    assert env.time_out_buf.tolist() == [False, False, True, True]  # both bootstrap as time-outs
    assert (env.episode_length_buf == 0).all()


def test_action_delay_switches_after_the_configured_env_steps():
    cfg = small_cfg(num_envs=2)
    cfg.control.delay_switch_env_steps = 3
    env = make_env(cfg)
    first = torch.full((2, 12), 0.4)
    env.step(first)
    applied_now = env.sim.ctrl.clone()
    torch.testing.assert_close(applied_now, env.default_dof_pos + 0.25 * first)  # no delay yet
    env.step(torch.zeros(2, 12))
    env.step(torch.zeros(2, 12))
    assert env.action_delay() == 1
    env.step(first)  # delayed: the previous (zero) action is applied
    torch.testing.assert_close(env.sim.ctrl, env.default_dof_pos.expand(2, -1))


def test_finished_episodes_log_their_per_term_sums_per_second():
    env = make_env(small_cfg(num_envs=3))
    names = list(env.reward_scales)
    env.episode_sums = torch.arange(3 * len(names), dtype=torch.float).view(3, len(names))
    env._record_episode(torch.tensor([True, False, True]))
    seconds = env.cfg.env.episode_length_s
    for i, name in enumerate(names):
        logged = env.last_episode[f"rew_{name}"]
        assert logged.tolist() == pytest.approx([i / seconds, 0.0, (2 * len(names) + i) / seconds])


def test_delay_flag_gives_the_one_step_delay_from_the_start():
    from legged_gym.runs import RunSpec, compose
    from legged_gym.utils import cli

    args = cli.train_parser().parse_args(["--task", "go2_parkour_teacher", "--delay"])
    env_cfg, _, _ = compose(RunSpec(task=args.task, args=args))
    assert (env_cfg.control.action_delay, env_cfg.control.delay_switch_env_steps) == (1, None)
    env_cfg.env.num_envs, env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 2, 5
    env = make_env(env_cfg)
    assert env.action_delay() == 1
    env.step(torch.full((2, 12), 0.4))  # the first action waits one step: the reset's zero action is applied
    torch.testing.assert_close(env.sim.ctrl, env.default_dof_pos.expand(2, -1))


def test_student_env_reports_how_many_worlds_a_frame_may_reach():
    """extras: how many worlds' frames may be fresh (all of these 2 at frame steps and deliveries 20 ms later,
    none between), and the frame slot that pairs them (a frame's render step and its delivery share one)."""
    env_cfg, _ = task_registry.get_cfgs("go2_multiview")
    env_cfg.env.num_envs, env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 2, 5
    env, _ = task_registry.make_env("go2_multiview", env_cfg, device="cpu")
    slots = {}
    for _ in range(12):
        obs, _, _, extras = env.step(torch.zeros(2, 12))
        max_fresh = extras["max_fresh"]
        assert max_fresh == (2 if env.common_step_counter % 5 in (0, 1) else 0)
        assert int(obs["depth_fresh"].sum()) <= max_fresh
        assert (extras["frame_slot"] is None) is (max_fresh == 0)
        slots[env.common_step_counter] = extras["frame_slot"]
    renders = [k for k in slots if k % 5 == 0 and k + 1 in slots]
    assert len(renders) == 2 and all(slots[k] == slots[k + 1] != slots[k + 5] for k in renders[:1])


def test_sensor_configs_are_set_from_the_task_and_saved_with_the_run():
    from legged_gym.utils.config import class_to_dict, update_from_dict

    env_cfg, _ = task_registry.get_cfgs("go2_multiview")
    env_cfg.env.num_envs, env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 2, 5
    env_cfg.depth_camera.d_max = 2.0  # Extreme Parkour's clip
    env_cfg.scandots.y_points = (-0.15, 0.0, 0.15)
    saved = json.loads(json.dumps(class_to_dict(env_cfg)))  # as config.json holds it
    assert "fovy_deg" not in saved["depth_camera"]  # a derived property is not a setting
    reloaded, _ = task_registry.get_cfgs("go2_multiview")
    update_from_dict(reloaded, saved)
    env, _ = task_registry.make_env("go2_multiview", reloaded, device="cpu")
    assert env.depth.sensor.cfg.d_max == 2.0
    assert env.scandots.points.shape[0] == 12 * 3


def test_a_task_overrides_its_sensor_sections_in_the_class_body():
    """A field set in a task's subclass of a sensor config reaches the sensor (a dataclass's own
    __init__ would put the parent's default back)."""
    from legged_gym.envs.go2.go2_multiview_config import Go2MultiviewCfg

    class Cfg(Go2MultiviewCfg):
        class exo_camera(Go2MultiviewCfg.exo_camera):
            sphere_radius = 0.25

        class remote_dropout(Go2MultiviewCfg.remote_dropout):
            mode = "full"

        class ego_camera(Go2MultiviewCfg.ego_camera):
            pitch_range_deg = (2.0, 2.0)

    cfg = Cfg()
    cfg.env.num_envs, cfg.terrain.num_rows, cfg.terrain.num_cols = 2, 2, 5
    env = MultiViewParkour(cfg, device="cpu")
    assert env.depth.exo_pose.radius.view(-1).tolist() == pytest.approx([0.25, 0.25])
    assert not env.dropout.connected.any()  # "full": never connected
    assert env.depth.ego_pitch.pitch.tolist() == pytest.approx([math.radians(2.0)] * 2)


def test_a_run_saved_before_the_sensor_sections_loads_into_them(tmp_path):
    """config.json of a run saved with the camera and dropout settings under `depth` (and the decimation
    under `control`) reads into today's sections; a key no config has is an error, not an attribute the
    code never reads."""
    from legged_gym.runs import RunSpec, compose
    from legged_gym.utils.config import class_to_dict

    saved = class_to_dict(task_registry.get_cfgs("go2_multiview")[0])
    for section in ("exo_camera", "ego_camera", "remote_dropout"):
        del saved[section]
    saved["depth"].update(sphere_radius=0.3, exo_angle_noise_deg=4.0, exo_resample="run", dropout_mode="off",
                          ego_pitch_range_deg=[-1.0, 1.0], dropout_law="reference")
    saved["control"]["decimation"] = saved["sim"].pop("decimation") + 1
    (tmp_path / "config.json").write_text(json.dumps({"task": "go2_multiview", "env_cfg": saved}))
    env_cfg, _, _ = compose(RunSpec(checkpoint=str(tmp_path)))
    exo = env_cfg.exo_camera
    assert (exo.sphere_radius, exo.angle_range_deg, exo.resample) == (0.3, [4.0] * 3, "run")
    assert (env_cfg.remote_dropout.mode, env_cfg.remote_dropout.law) == ("off", "reference")
    assert env_cfg.ego_camera.pitch_range_deg == [-1.0, 1.0] and not hasattr(env_cfg.depth, "sphere_radius")
    assert env_cfg.sim.decimation == 5 and not hasattr(env_cfg.control, "decimation")
    saved["depth"]["sphere_raduis"] = 0.1
    (tmp_path / "config.json").write_text(json.dumps({"task": "go2_multiview", "env_cfg": saved}))
    with pytest.raises(KeyError, match="depth.sphere_raduis"):
        compose(RunSpec(checkpoint=str(tmp_path)))
