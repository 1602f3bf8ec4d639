"""Each reward term against a hand-computed value, and the parkour task logic."""

import math

import pytest
import torch

from legged_gym.envs.base import parkour
from legged_gym.envs.base import rewards as R


def state(**over):
    n = 2
    base = dict(
        base_lin_vel_world=torch.tensor([[0.6, 0.8, 0.0], [0.2, 0.0, 0.0]]),
        base_lin_vel_body=torch.tensor([[0.5, 0.0, 0.3], [0.0, 0.0, -0.2]]),
        base_ang_vel_body=torch.tensor([[1.0, 2.0, 5.0], [0.0, -1.0, 0.0]]),
        goal_dir_xy=torch.tensor([[1.0, 0.0], [0.0, 1.0]]),
        command_vel=torch.tensor([0.5, 0.5]),
        delta_yaw=torch.tensor([0.5, -1.0]),
        dof_pos_error=torch.arange(24, dtype=torch.float32).view(2, 12) / 10,
        dof_vel=torch.ones(n, 12),
        last_dof_vel=torch.zeros(n, 12),
        dt=0.02,
        hip_ids=torch.tensor([0, 3, 6, 9]),
        penalised_contact_force=torch.tensor([[[0.0, 0.0, 0.2]] + [[0.0, 0.0, 0.0]] * 7,
                                              [[0.05, 0.0, 0.0]] * 8]),
        actions=torch.ones(n, 12),
        last_actions=torch.zeros(n, 12),
        torques=torch.full((n, 12), 2.0),
        last_torques=torch.full((n, 12), 1.0),
        foot_contact_force=torch.tensor([[[0.0, 0.0, 50.0]] * 4, [[30.0, 0.0, 5.0]] + [[0.0, 0.0, 40.0]] * 3]),
        foot_contact=torch.tensor([[True, True, False, False], [True, True, True, True]]),
        foot_on_edge=torch.tensor([[True, False, True, False], [False, False, False, False]]),
    )
    base.update(over)
    return R.RewardState(**base)


def close(a, b):
    torch.testing.assert_close(a, torch.tensor(b, dtype=torch.float32), rtol=1e-5, atol=1e-6)


def test_each_term_by_hand():
    s = state()
    close(R.tracking_goal_vel(s), [0.5 / (0.5 + 1e-5), 0.0])  # min(0.6, 0.5)/0.5; nothing toward +y
    close(R.tracking_yaw(s), [math.exp(-0.5), math.exp(-1.0)])
    close(R.lin_vel_z(s), [0.09, 0.04])
    close(R.ang_vel_xy(s), [5.0, 1.0])
    e = torch.arange(24, dtype=torch.float32).view(2, 12) / 10
    close(R.dof_error(s), (e**2).sum(1).tolist())
    close(R.dof_acc(s), [12 * 2500.0, 12 * 2500.0])  # (1/0.02)² per joint
    close(R.hip_pos(s), (e[:, [0, 3, 6, 9]] ** 2).sum(1).tolist())
    close(R.collision(s), [1.0, 0.0])  # 0.2 N counts, 0.05 N does not
    close(R.action_rate(s), [math.sqrt(12), math.sqrt(12)])  # a norm, not its square
    close(R.delta_torques(s), [12.0, 12.0])
    close(R.torques(s), [48.0, 48.0])
    close(R.feet_stumble(s), [0.0, 1.0])  # 30 N sideways > 4 × 5 N
    close(R.feet_edge(s), [1.0, 0.0])  # only the foot both in contact and on an edge


def test_total_reward_is_dt_weighted_sum_clipped_at_zero():
    s = state()
    scales = {"tracking_yaw": 0.5, "torques": -1e-5}
    reward, terms = R.total_reward(s, scales, only_positive=False)
    expected = 0.02 * (0.5 * torch.tensor([math.exp(-0.5), math.exp(-1.0)]) - 1e-5 * 48.0)
    torch.testing.assert_close(reward, expected)
    assert terms.shape == (2, 2)
    torch.testing.assert_close(terms[:, 1], torch.full((2,), -0.02 * 1e-5 * 48.0))  # the order of `scales`
    clipped, _ = R.total_reward(s, {"torques": -1.0}, only_positive=True)
    assert (clipped == 0).all()


def test_goal_switching_needs_the_delay_inside_the_radius():
    idx, timer = torch.tensor([0, 0, 7]), torch.tensor([5, 0, 5])
    dist = torch.tensor([0.1, 0.1, 0.1])
    idx, timer = parkour.advance_goals(idx, timer, dist, threshold=0.3, delay_steps=5, num_goals=8)
    assert idx.tolist() == [1, 0, 8] and timer.tolist() == [0, 1, 0]
    idx, timer = parkour.advance_goals(idx, timer, torch.tensor([0.5, 0.5, 0.1]), 0.3, 5, 8)
    assert idx.tolist() == [1, 0, 8] and timer.tolist() == [0, 0, 0]  # left the radius; all done


def test_goal_lookup_saturates_at_the_last_goal():
    goals = torch.arange(2 * 8 * 3, dtype=torch.float32).view(2, 8, 3)
    out = parkour.goal_at(goals, torch.tensor([3, 9]))
    assert torch.equal(out, torch.stack([goals[0, 3], goals[1, 7]]))


def test_heading_error_is_wrapped():
    d = parkour.heading_error(torch.tensor([[0.0, 1.0], [-1.0, -0.01]]), torch.zeros(2, 2), torch.tensor([0.0, 3.0]))
    assert d[0].item() == pytest.approx(math.pi / 2)
    assert -math.pi <= d[1].item() < math.pi and abs(d[1].item()) < 0.2


def test_command_sampler_is_uniform_in_range():
    from scipy import stats

    v = parkour.sample_commands(20000, (0.3, 0.8), torch.Generator().manual_seed(0), "cpu")
    assert v.min() >= 0.3 and v.max() <= 0.8
    assert stats.kstest(v.numpy(), stats.uniform(0.3, 0.5).cdf).pvalue > 0.01


def test_curriculum_rule():
    level = torch.tensor([3, 3, 3, 0, 9])
    distance = torch.tensor([9.0, 5.0, 1.0, 0.0, 20.0])
    # v_cmd 0.5 over 20 s: threshold 10 m → up above 8 m, down below 4 m.
    new = parkour.update_levels(level, distance, torch.full((5,), 0.5), 20.0, 0.8, 0.4, 10,
                                torch.Generator().manual_seed(0))
    assert new[:4].tolist() == [4, 3, 2, 0]
    assert 0 <= new[4] < 10  # passed the top: sent to a random level


def test_scales_must_weigh_exactly_the_registered_terms():
    from legged_gym.utils.task_registry import task_registry

    env_cfg, _ = task_registry.get_cfgs("go2_parkour_teacher")
    R.check_scales({name: 0.0 for name in R.REWARD_TERMS})
    env_cfg.rewards.scales.traking_yaw = 0.5  # misspelt
    with pytest.raises(ValueError, match=r"unknown term\(s\) \['traking_yaw'\]"):
        task_registry.make_env("go2_parkour_teacher", env_cfg, device="cpu")
    with pytest.raises(ValueError, match=r"no weight for \['torques'\] \(0 switches a term off\)"):
        R.check_scales({name: 1.0 for name in R.REWARD_TERMS if name != "torques"})
