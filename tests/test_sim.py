"""Physics of the simulation core on MuJoCo Warp (CPU, a few worlds)."""

import math

import mujoco
import mujoco_warp as mjw
import numpy as np
import pytest
import torch
import warp as wp
from mujoco_warp._src.types import vec6
from scipy import stats

from legged_gym.envs.base.legged_robot_config import Go2ParkourCfg
from legged_gym.sensors.scandots import ScandotCfg, ScandotSensor
from legged_gym.sim.backend import SimCfg, WarpSim
from legged_gym.sim.model_builder import geom_ids_with_prefix
from legged_gym.sim.randomization import DomainRandCfg, DomainRandomizer
from legged_gym.sim.scene import JOINTS, Go2Scene
from legged_gym.sim.terrain_layout import TerrainLayout

NO_RANDOMISATION = DomainRandCfg(
    randomize_friction=False, randomize_base_mass=False, randomize_base_com=False, randomize_motor=False,
    push_robots=False,
)
DEFAULT_Q = torch.tensor([Go2ParkourCfg.init_state.default_joint_angles[j] for j in JOINTS])
STEPS_PER_S = 50


def standing(scene: Go2Scene, base_xy, base_z=0.34):
    """Put tile 0 in every world and the robot at `base_xy` (N, 2), joints at the default pose."""
    sim, n = scene.sim, scene.sim.num_worlds
    everyone = torch.ones(n, dtype=torch.bool)
    scene.layout.place(torch.zeros(n, dtype=torch.long), everyone)
    scene.randomizer.apply()
    pos = torch.cat([torch.as_tensor(base_xy, dtype=torch.float32), torch.full((n, 1), base_z)], dim=1)
    sim.reset_worlds(everyone, scene.default_qpos(pos, DEFAULT_Q.expand(n, -1)), torch.zeros_like(sim.qvel))
    sim.ctrl[:] = DEFAULT_Q


def mean_foot_force(scene, seconds):
    """Foot contact forces (N, 4, 3) averaged over `seconds` of control steps."""
    total = torch.zeros(scene.sim.num_worlds, 4, 3)
    steps = int(seconds * STEPS_PER_S)
    for _ in range(steps):
        scene.sim.step()
        total += scene.sim.body_contact_force[:, scene.foot_bodies]
    return total / steps


def run(sim, seconds):
    for _ in range(int(seconds * STEPS_PER_S)):
        sim.step()


@pytest.fixture(scope="module")
def flat_scene(flat_terrain):
    return Go2Scene(flat_terrain, 2, "cpu", SimCfg(), NO_RANDOMISATION)


def test_pd_holds_the_standing_height(flat_scene):
    standing(flat_scene, torch.tensor([[1.0, 0.0], [1.0, 0.0]]))
    run(flat_scene.sim, 1.0)
    settled = flat_scene.sim.qpos[:, 2].clone()
    heights = []
    for _ in range(2 * STEPS_PER_S):
        flat_scene.sim.step()
        heights.append(flat_scene.sim.qpos[:, 2].clone())
    heights = torch.stack(heights)
    assert (settled > 0.22).all(), settled
    assert (heights - settled).abs().max() < 0.02


def test_feet_carry_the_weight_upwards(flat_scene):
    standing(flat_scene, torch.tensor([[1.0, 0.0], [1.0, 0.0]]))
    run(flat_scene.sim, 1.0)
    foot = mean_foot_force(flat_scene, seconds=0.5)
    weight = float(flat_scene.mjm.body_subtreemass[1]) * 9.81
    assert (foot[..., 2] > 0).all()
    np.testing.assert_allclose(foot[..., 2].sum(dim=1).numpy(), weight, rtol=0.03)


def test_parameters_not_randomised_stay_nominal_and_only_masked_worlds_redraw(flat_terrain):
    scene = Go2Scene(flat_terrain, 3, "cpu", SimCfg(), DomainRandCfg(randomize_friction=False, randomize_motor=False))
    r = scene.randomizer
    r.resample(torch.tensor([True, True, False]))
    assert (r.friction == 1.0).all() and (r.kp_scale == 1.0).all() and (r.kd_scale == 1.0).all()
    assert (r.added_mass[:2] > 0).all() and r.added_mass[2] == 0 and (r.com_offset[2] == 0).all()
    assert (scene.sim.body_mass[:, r.base] == r.nominal_base_mass + r.added_mass).all()
    priv = r.privileged_params()
    torch.testing.assert_close(priv[:, 0], r.added_mass)
    torch.testing.assert_close(priv[:, 4], r.friction)
    assert (priv[:, 5:] == 0).all()  # s − 1 of unrandomised motors


def test_randomised_mass_com_and_friction_reach_the_physics(flat_terrain):
    dr = DomainRandCfg(push_robots=False)
    scene = Go2Scene(flat_terrain, 3, "cpu", SimCfg(), dr)
    r = scene.randomizer
    r.resample(torch.ones(3, dtype=torch.bool))
    assert len(set(r.friction.tolist())) == 3 and len(set(r.added_mass.tolist())) == 3
    assert torch.unique(r.kp_scale).numel() == 36
    r.friction[:] = 1.0
    r.added_mass[:] = torch.tensor([0.0, 3.0, 0.0])
    r.com_offset[:] = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    r.kp_scale[:] = 1.0
    r.kd_scale[:] = 1.0
    r.apply()
    standing(scene, torch.tensor([[1.0, 0.0]] * 3))
    run(scene.sim, 1.0)
    fz = mean_foot_force(scene, seconds=0.5)[..., 2]
    total = fz.sum(dim=1)
    assert total[1] - total[0] == pytest.approx(3.0 * 9.81, rel=0.1)
    front_share = fz[:, :2].sum(dim=1) / total
    assert front_share[2] > front_share[0] + 0.1


@pytest.mark.parametrize("law", ["contact", "average"])
def test_the_solver_takes_the_friction_law_s_contact_friction(flat_terrain, law):
    """The robot-terrain contacts the solver gets carry the drawn μ ("contact") or its mean with the
    terrain's 1.0 ("average", Isaac Gym's PhysX); the privileged observation carries μ under both."""
    scene = Go2Scene(flat_terrain, 2, "cpu", SimCfg(), DomainRandCfg(push_robots=False, friction_law=law))
    r = scene.randomizer
    r.friction[:] = torch.tensor([0.6, 2.0])
    standing(scene, torch.tensor([[1.0, 0.0]] * 2))
    run(scene.sim, 0.2)
    contact, count = scene.sim.d.contact, int(scene.sim.d.nacon.numpy()[0])
    world = wp.to_torch(contact.worldid)[:count].long()
    friction = wp.to_torch(contact.friction)[:count, 0]
    expected = torch.tensor([0.6, 2.0]) if law == "contact" else torch.tensor([0.8, 1.5])
    assert count >= 8  # four feet in each world
    torch.testing.assert_close(friction, expected[world])
    torch.testing.assert_close(r.privileged_params()[:, 4], torch.tensor([0.6, 2.0]))


def test_applied_torque_is_strength_times_gain_times_error(flat_terrain):
    scene = Go2Scene(flat_terrain, 2, "cpu", SimCfg(), NO_RANDOMISATION)
    r = scene.randomizer
    r.kp_scale[:] = torch.tensor([[0.8], [1.2]])
    r.kd_scale[:] = 1.1
    r.apply()
    standing(scene, torch.tensor([[1.0, 0.0]] * 2), base_z=1.0)
    error = 0.05 * torch.linspace(-1, 1, 12)
    q = scene.sim.qpos.clone()
    q[:, scene.joint_qpos] = DEFAULT_Q - error
    scene.sim.reset_worlds(torch.ones(2, dtype=torch.bool), q, torch.zeros_like(scene.sim.qvel))
    scene.sim.forward()
    expected = torch.tensor([[0.8], [1.2]]) * 30.0 * error
    torch.testing.assert_close(scene.sim.actuator_force, expected, atol=1e-4, rtol=1e-4)


def test_torque_is_clipped_to_the_limits(flat_terrain):
    scene = Go2Scene(flat_terrain, 1, "cpu", SimCfg(), NO_RANDOMISATION)
    standing(scene, torch.tensor([[1.0, 0.0]]), base_z=1.0)
    scene.sim.ctrl[:] = DEFAULT_Q + 3.0  # 90 N·m of demand on every joint
    scene.sim.forward()
    torch.testing.assert_close(scene.sim.actuator_force[0], scene.torque_limits)
    assert scene.torque_limits.tolist() == pytest.approx([23.7, 23.7, 45.43] * 4)


def test_robot_falls_into_a_gap_but_stands_two_cm_from_its_edge(gap_terrain):
    p = gap_terrain.params[0][0]
    assert p["gap_size"] == pytest.approx(0.8)
    gap_x = p["gap_x"][0]
    segment_y = float(gap_terrain.goals[0, 0, 1, 1])
    scene = Go2Scene(gap_terrain, 2, "cpu", SimCfg(), NO_RANDOMISATION)
    # Front foot spheres (0.176 m ahead of the base) 2 cm inside the near edge of the gap.
    edge_x = gap_x - p["gap_size"] / 2
    standing(scene, torch.tensor([[gap_x + 0.05, segment_y], [edge_x - 0.02 - 0.022 - 0.176, segment_y]]))
    run(scene.sim, 1.5)
    feet_z = scene.sim.xpos[:, scene.foot_bodies, 2]
    assert p["depth"] >= 0.2
    assert (feet_z[0] < -0.1).all(), "the robot over the gap should fall in"
    assert (feet_z[1] > 0.0).all() and scene.sim.qpos[1, 2] > 0.2, "the robot 2 cm inside the edge should stay up"


def _sphere_wall_sim():
    """A foot sphere (r 0.022, 0.2 kg, no gravity) 5 mm in front of a 0.4 m step in a terrain slot."""
    import terrain

    spec = mujoco.MjSpec()
    spec.option.gravity = [0, 0, 0]
    spec.option.timestep = 0.005
    body = spec.worldbody.add_body(name="ball", pos=[0.1 - 0.022 - 0.005, 0.0, 0.2])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.022, 0, 0], mass=0.2, contype=2, conaffinity=1,
                  friction=[0.4, 0.005, 0.0001])
    spec.worldbody.add_geom(name="terrain_slot_0", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01] * 3,
                            pos=[0, 0, -100], contype=1, conaffinity=2)
    mjm = spec.compile()
    sim = WarpSim(mjm, 1, "cpu", SimCfg(decimation=4))
    step = terrain.aabb_box(0.1, 1.1, -1.0, 1.0, -1.0, 0.4)  # wall face at x = 0.1, top at 0.4
    slot = geom_ids_with_prefix(mjm, "terrain_slot_")
    layout = TerrainLayout(sim, step[None, None, None], np.array([[1]]), slot)
    layout.place(torch.zeros(1, dtype=torch.long), torch.ones(1, dtype=torch.bool))
    return sim


def test_foot_pushed_into_a_step_face_barely_penetrates():
    sim = _sphere_wall_sim()
    xfrc = wp.to_torch(sim.d.xfrc_applied)
    xfrc[0, 1, 0] = 20.0  # a constant 20 N horizontal push, starting 5 mm from the face
    deepest = 0.0
    for _ in range(STEPS_PER_S):
        sim.step()
        deepest = max(deepest, float(sim.qpos[0, 0]) + 0.022 - 0.1)
    assert 0.0 < deepest < 0.01
    assert abs(float(sim.qpos[0, 2]) - 0.2) < 0.005, "the foot must not climb the wall"


def test_masked_reset_touches_only_the_masked_worlds(flat_scene):
    standing(flat_scene, torch.tensor([[1.0, 0.0], [1.0, 0.0]]))
    run(flat_scene.sim, 0.2)
    sim = flat_scene.sim
    before_q, before_v = sim.qpos.clone(), sim.qvel.clone()
    new_q = torch.full_like(sim.qpos, 7.0)
    sim.reset_worlds(torch.tensor([True, False]), new_q, torch.ones_like(sim.qvel))
    assert torch.equal(sim.qpos[1], before_q[1]) and torch.equal(sim.qvel[1], before_v[1])
    assert torch.equal(sim.qpos[0], new_q[0]) and torch.equal(sim.qvel[0], torch.ones_like(sim.qvel[0]))


def test_unhealthy_worlds_are_detected(flat_scene):
    standing(flat_scene, torch.tensor([[1.0, 0.0], [1.0, 0.0]]))
    sim = flat_scene.sim
    assert not sim.unhealthy_worlds().any()
    sim.qvel[1, 3] = float("nan")
    assert sim.unhealthy_worlds().tolist() == [False, True]
    sim.qvel[1, 3] = 0.0
    sim.overflow[0] = int(mjw.OverflowType.NARROWPHASE)
    assert sim.unhealthy_worlds().tolist() == [True, False]
    sim.overflow[0] = int(mjw.OverflowType.ITERATIONS)  # solver limits are not fatal
    assert not sim.unhealthy_worlds().any()
    sim.overflow[0] = 0


def test_box_slides_at_low_friction_and_holds_at_high(tmp_path):
    """A 35° slope (tan 35° = 0.70): μ = 0.6 slides, μ = 2.0 holds, in one batch.

    (At 30°, tan = 0.577 < 0.6, so a box at μ = 0.6 holds there: Coulomb, not a bug.)
    """
    ang = math.radians(35)
    xml = f"""<mujoco><compiler angle="radian"/><option timestep="0.005" cone="elliptic"/><worldbody>
      <geom name="slope" type="box" size="2 1 0.1" euler="0 {ang} 0" contype="1" conaffinity="2"/>
      <body name="block" pos="0 0 0.19" euler="0 {ang} 0"><freejoint/>
        <geom type="box" size="0.1 0.1 0.05" mass="1" contype="2" conaffinity="1" friction="0.4 0.005 0.0001"/>
      </body></worldbody></mujoco>"""
    sim = WarpSim(mujoco.MjModel.from_xml_string(xml), 2, "cpu", SimCfg())
    r = DomainRandomizer(sim, DomainRandCfg(), [0], base_body_id=1, generator=torch.Generator().manual_seed(0))
    r.friction[:] = torch.tensor([0.6, 2.0])
    r.apply()
    start = sim.qpos[:, :3].clone()
    run(sim, 1.0)
    moved = (sim.qpos[:, :3] - start).norm(dim=1)
    # Coulomb: a = g·(sin 35° − 0.6·cos 35°) = 0.81 m/s² → 0.40 m in 1 s; μ = 2 holds.
    assert moved[0] == pytest.approx(0.40, abs=0.1) and moved[1] < 0.02


def _push_randomizer(mode: str) -> DomainRandomizer:
    sim = WarpSim(mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='0.1'/>"
                                                   "</body></worldbody></mujoco>"), 4000, "cpu", SimCfg())
    return DomainRandomizer(sim, DomainRandCfg(max_push_vel_xy=0.5, push_mode=mode), [], 1,
                            torch.Generator().manual_seed(1))


def test_added_push_is_a_kick_of_uniform_direction_and_speed():
    before = torch.full((4000, 2), 0.3)
    v = _push_randomizer("add").pushed_velocity(before) - before
    speed, angle = v.norm(dim=1).numpy(), torch.atan2(v[:, 1], v[:, 0]).numpy()
    assert stats.kstest(speed, stats.uniform(0, 0.5).cdf).pvalue > 0.01
    assert stats.kstest(angle, stats.uniform(-math.pi, 2 * math.pi).cdf).pvalue > 0.01


def test_set_push_replaces_the_velocity_with_uniform_axes():
    v = _push_randomizer("set").pushed_velocity(torch.full((4000, 2), 3.0))  # the old velocity is gone
    for axis in (0, 1):
        assert stats.kstest(v[:, axis].numpy(), stats.uniform(-0.5, 1.0).cdf).pvalue > 0.01


def test_unknown_push_mode_is_refused():
    with pytest.raises(ValueError, match="push_mode"):
        DomainRandCfg(push_mode="kick")


def test_scandots_agree_with_rays_cast_in_mujoco():
    import terrain

    tiles = terrain.build_terrain(terrain.fixed_terrain_cfg("step", 1.0, num_rows=1, num_cols=2, seed=3))
    scene = Go2Scene(tiles, 2, "cpu", SimCfg(), NO_RANDOMISATION)
    scene.layout.place(torch.tensor([0, 1]), torch.ones(2, dtype=torch.bool))
    sensor = ScandotSensor(ScandotCfg(), scene.heights, scene.origin_xy, scene.horizontal_scale)
    base_xy = torch.tensor([[4.0, 0.1], [6.5, -0.2]])
    yaw = torch.tensor([0.3, -0.5])
    pts = sensor.world_points(base_xy, yaw)  # (2, P, 2)
    grid_h = sensor.heights_at(torch.tensor([0, 1]), pts)
    n, p = pts.shape[:2]
    start = torch.cat([pts, torch.full((n, p, 1), 5.0)], dim=2)
    pnt = wp.from_torch(start.contiguous(), dtype=wp.vec3)
    vec = wp.from_torch(torch.tensor([0.0, 0.0, -1.0]).expand(n, p, 3).contiguous(), dtype=wp.vec3)
    dist = wp.zeros((n, p), dtype=float)
    geomid = wp.zeros((n, p), dtype=int)
    normal = wp.zeros((n, p), dtype=wp.vec3)
    robot_bodies = wp.array(np.full(p, -1, dtype=np.int32), dtype=wp.int32)
    mjw.rays(scene.sim.m, scene.sim.d, pnt, vec, vec6(1, 0, 0, 0, 0, 0), True, robot_bodies, dist, geomid, normal)
    ray_h = 5.0 - wp.to_torch(dist)
    # Within one cell: the ray height lies within the heights of the 3×3 cells around the point.
    hs = scene.horizontal_scale
    shifts = torch.tensor([[dx, dy] for dx in (-hs, 0, hs) for dy in (-hs, 0, hs)])
    around = torch.stack([sensor.heights_at(torch.tensor([0, 1]), pts + s) for s in shifts])
    lo, hi = around.min(dim=0).values, around.max(dim=0).values
    assert ((ray_h >= lo - 1e-3) & (ray_h <= hi + 1e-3)).all()
    assert (grid_h - ray_h).abs().median() < 1e-3
    assert ray_h.max() > 0.3, "the scan should see the steps"
