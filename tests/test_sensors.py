"""Depth cameras, camera perturbations, remote dropout and visual latency (CPU, a few worlds)."""

import dataclasses
import math
import time

import mujoco
import pytest
import torch
import warp as wp
from scipy import stats

from legged_gym.envs.base.legged_robot_config import Go2ParkourCfg
from legged_gym.sensors.depth import (
    TALL_ROWS_MAX,
    DepthCameraCfg,
    DepthPipeline,
    DepthSensor,
    metric_depth,
    process_depth,
    resize,
)
from legged_gym.sensors.frame_buffer import DelayedFrameBuffer
from legged_gym.sensors.dropout import RemoteDropout, RemoteDropoutCfg
from legged_gym.sensors.remote_camera import (
    EgoCameraCfg,
    EgoCameraPitch,
    ExoCameraCfg,
    ExoCameraPose,
    exo_rotation,
    mean_offset_norm,
    sample_sphere_offsets,
    world_radii,
)
from legged_gym.sim.backend import SimCfg
from legged_gym.sim.randomization import DomainRandCfg
from legged_gym.sim.scene import JOINTS, Go2Scene
from legged_gym.utils.math import quat_from_euler_xyz, quat_to_mat

NO_RANDOMISATION = DomainRandCfg(
    randomize_friction=False, randomize_base_mass=False, randomize_base_com=False, randomize_motor=False,
    push_robots=False,
)
DEFAULT_Q = torch.tensor([Go2ParkourCfg.init_state.default_joint_angles[j] for j in JOINTS])
BASE_Z = 0.34
EGO_MOUNT = (0.32715, -0.00003, 0.04297)
EXO_OFFSET = (0.27, 0.0, 1.03)
TRUNK_RADIUS = 0.057
WALL_DIST = 1.2  # planar distance from the ego camera of world 0 to the box face
NUM_WORLDS = 3
FAR_XY = (8.0, 0.0)  # worlds 1, 2: nothing but flat ground in view


# ---- scene --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scene(flat_terrain):
    """One flat tile plus a 3 m wide, 1 m high box whose face is WALL_DIST ahead of world 0's ego camera."""
    import terrain

    face_x = 1.0 + EGO_MOUNT[0] + WALL_DIST
    boxes = flat_terrain.boxes.copy()
    k = int(flat_terrain.num_boxes[0, 0])
    boxes[0, 0, k] = terrain.aabb_box(face_x, face_x + 0.3, -1.5, 1.5, 0.0, 1.0)
    tiles = dataclasses.replace(flat_terrain, boxes=boxes, num_boxes=flat_terrain.num_boxes + 1)
    sc = Go2Scene(tiles, NUM_WORLDS, "cpu", SimCfg(), NO_RANDOMISATION)
    sc.layout.place(torch.zeros(NUM_WORLDS, dtype=torch.long), torch.ones(NUM_WORLDS, dtype=torch.bool))
    return sc


@pytest.fixture(scope="module")
def sensor(scene):
    return DepthSensor(scene.sim, scene.mjm, [scene.ego_camera, scene.exo_camera], DepthCameraCfg())


@pytest.fixture(autouse=True)
def nominal_cameras(request):
    """Every test starts from the model's nominal camera fields."""
    if "scene" in request.fixturenames:
        sc = request.getfixturevalue("scene")
        sim, mjm = sc.sim, sc.mjm
        sim.cam_pos0[:] = torch.as_tensor(mjm.cam_pos0, dtype=torch.float32)
        sim.cam_mat0[:] = torch.as_tensor(mjm.cam_mat0, dtype=torch.float32).view(-1, 3, 3)
        sim.cam_quat[:] = torch.as_tensor(mjm.cam_quat, dtype=torch.float32)
    yield


def place(scene, xy=None, yaw=None):
    """Robots standing (default joints) at base (x, y, BASE_Z) with heading `yaw`; no physics step."""
    n = NUM_WORLDS
    xy = torch.tensor([[1.0, 0.0], FAR_XY, FAR_XY]) if xy is None else torch.as_tensor(xy, dtype=torch.float32)
    yaw = torch.zeros(n) if yaw is None else torch.as_tensor(yaw, dtype=torch.float32)
    pos = torch.cat([xy, torch.full((n, 1), BASE_Z)], dim=1)
    qpos = scene.default_qpos(pos, DEFAULT_Q.expand(n, -1))
    qpos[:, 3:7] = quat_from_euler_xyz(torch.zeros(n), torch.zeros(n), yaw)
    scene.sim.reset_worlds(torch.ones(n, dtype=torch.bool), qpos, torch.zeros_like(scene.sim.qvel))


def cam_pose(scene, cam):
    d = scene.sim.d
    return wp.to_torch(d.cam_xpos)[:, cam].clone(), wp.to_torch(d.cam_xmat)[:, cam].clone()


def pixel_of(point, cam_pos, cam_mat, cfg: DepthCameraCfg):
    """(row, col) (continuous, pixel centres at integers) where a world point appears."""
    local = cam_mat.T @ (point - cam_pos)
    t = math.tan(math.radians(cfg.fovy_deg) / 2)
    x, y = local[0] / -local[2], local[1] / -local[2]
    col = (x / (t * cfg.width / cfg.height) + 1) / 2 * cfg.width - 0.5
    row = (1 - y / t) / 2 * cfg.height - 0.5
    return float(row), float(col)


# ---- depth images -------------------------------------------------------------------------------
def test_images_have_the_network_shape_and_range(scene, sensor):
    place(scene)
    images = sensor.render()
    assert images.shape == (NUM_WORLDS, 2, 58, 87) and images.dtype == torch.float32
    assert torch.isfinite(images).all()
    assert images.min() >= -0.5 and images.max() <= 0.5
    torch.testing.assert_close(images, process_depth(sensor.raw, sensor.cfg))
    # The sky above the horizon in front of the far robots is a miss: 0 raw, far (+0.5) processed.
    assert (sensor.raw[1, 0, :5] == 0).all()
    torch.testing.assert_close(images[1, 0, :5], torch.full((5, 87), 0.5))
    assert (metric_depth(sensor.raw, sensor.cfg)[1, 0, :5] == 3.0).all()


@pytest.mark.parametrize("mode, size", [("bicubic", (58, 87)), ("bilinear", (58, 87)), ("bicubic", (29, 87))])
def test_resize_is_torchs_interpolation_bit_for_bit(mode, size):
    """One image stacked N·S·H rows tall where the height is kept (its rows around each row weigh exactly 0),
    torch's batched call where it is not: the same values either way."""
    images = 3.0 * torch.rand(5, 2, 58, 98, generator=torch.Generator().manual_seed(0))
    expected = torch.nn.functional.interpolate(images, size=size, mode=mode, align_corners=False)
    assert torch.equal(resize(images, size, mode), expected)


def test_resize_takes_the_batched_call_past_the_rows_torch_indexes_exactly():
    """Past 2^23 stacked rows torch's float32 source row rounds (a tall image would read its neighbour's)."""
    images = torch.rand(TALL_ROWS_MAX // 58 + 200, 1, 58, 3, generator=torch.Generator().manual_seed(0))
    expected = torch.nn.functional.interpolate(images, size=(58, 2), mode="bicubic", align_corners=False)
    assert torch.equal(resize(images, (58, 2), "bicubic"), expected)


def test_a_bvh_fit_to_the_placed_tiles_renders_the_same_images(scene, sensor):
    place(scene)
    before = sensor.render_raw().clone()
    tree = sensor.rc.bvh_id
    sensor.fit_bvh()
    assert sensor.rc.bvh_id != tree  # a new tree, over the geoms where they are now
    roots = sensor.rc.group_root.numpy()
    assert len(set(roots.tolist())) == NUM_WORLDS  # one subtree per world
    assert torch.equal(sensor.render_raw(), before)


def test_render_time_per_frame(scene, sensor):
    place(scene)
    sensor.render()
    reps = 10
    t0 = time.perf_counter()
    for _ in range(reps):
        sensor.render()
    ms = (time.perf_counter() - t0) / reps * 1e3
    print(f"\nrender + process, {NUM_WORLDS} worlds × 2 cameras 106×60 on CPU: {ms:.1f} ms/frame")
    assert ms < 1000


def test_box_ahead_of_the_ego_camera_reads_its_planar_distance(scene, sensor):
    place(scene)
    raw = sensor.render_raw()
    ego = raw[0, 0]
    assert abs(float(ego[29:31, 52:54].mean()) - WALL_DIST) < 0.01
    # Planar depth: every pixel of the face (not only the centre) reads the same distance, although
    # the off-axis rays travel up to 1/cos(43.5°) = 1.38 times as far.
    face = ego[15:35, 2:-2]
    assert (face - WALL_DIST).abs().max() < 0.01
    # Without the box (worlds 1, 2) the centre pixels are a miss: the ego camera looks at the horizon.
    assert (raw[1:, 0, 29:31, 52:54] == 0).all()


def test_the_far_plane_is_at_d_max_and_leaves_the_model_as_it_was(scene, sensor):
    """Ground ahead of the far robots: a row's planar depth is h / tan(angle below the axis); rows nearer
    than d_max read it, rows beyond read as a miss (d_max once processed, as clipping gives), and the
    model keeps its own far plane for MuJoCo's renderers."""
    assert scene.mjm.vis.map.zfar == pytest.approx(mujoco.MjModel.from_xml_string("<mujoco/>").vis.map.zfar)
    place(scene)
    raw = sensor.render_raw()
    cfg = sensor.cfg
    cam_pos, _ = cam_pose(scene, scene.ego_camera)
    height = float(cam_pos[1, 2])
    t = math.tan(math.radians(cfg.fovy_deg) / 2)
    below = [(r, -(1 - 2 * (r + 0.5) / cfg.height) * t) for r in range(cfg.height)]
    ground = {r: height / y for r, y in below if y > 0}  # planar depth of each row that sees the ground
    near = [r for r, d in ground.items() if d < cfg.d_max - 0.2]
    far = [r for r, d in ground.items() if d > cfg.d_max + 0.2]
    assert near and far
    for w in (1, 2):
        expected = torch.tensor([ground[r] for r in near]).view(-1, 1)
        assert (raw[w, 0, near] - expected).abs().max() < 0.01
        assert (raw[w, 0, far] == 0).all()
    assert (metric_depth(raw, cfg)[1:, 0, far] == cfg.d_max).all()


def test_exo_camera_sees_the_trunk_and_the_ground_at_their_heights(scene, sensor):
    place(scene)
    raw = sensor.render_raw()
    cam_pos, cam_mat = cam_pose(scene, scene.exo_camera)
    height = BASE_Z + EXO_OFFSET[2]
    for w in range(NUM_WORLDS):
        torch.testing.assert_close(cam_pos[w, 2], torch.tensor(height), atol=1e-5, rtol=0)
        exo = raw[w, 1]
        # Centre: straight below the camera, 0.27 m ahead of the base (the head, top 2 mm below the trunk's).
        assert abs(float(exo[29:31, 52:54].mean()) - (height - (BASE_Z + TRUNK_RADIUS))) < 0.02
        # Corners: flat ground at z = 0 reads the camera height (planar depth, vertical optical axis).
        for r, c in ((0, 0), (0, -1), (-1, 0), (-1, -1)):
            assert abs(float(exo[r, c]) - height) < 0.01
        # The pixel over the trunk's centre line (base origin) reads camera height − trunk top.
        base = scene.sim.qpos[w, 0:3]
        row, col = pixel_of(base + torch.tensor([0.0, 0.0, TRUNK_RADIUS]), cam_pos[w], cam_mat[w], sensor.cfg)
        assert row > 35, "the base lies behind the camera, i.e. in the lower half (image up = +x)"
        assert abs(float(exo[round(row), round(col)]) - (EXO_OFFSET[2] - TRUNK_RADIUS)) < 0.01


def test_exo_orientation_ignores_the_robot_yaw(scene):
    place(scene, yaw=[0.0, 0.0, 0.0])
    scene.sim.forward()
    pos0, mat0 = cam_pose(scene, scene.exo_camera)
    _, ego0 = cam_pose(scene, scene.ego_camera)
    place(scene, yaw=[math.pi / 2, 0.0, math.pi / 2])
    scene.sim.forward()
    pos1, mat1 = cam_pose(scene, scene.exo_camera)
    _, ego1 = cam_pose(scene, scene.ego_camera)
    torch.testing.assert_close(mat1, mat0)
    torch.testing.assert_close(pos1, pos0)  # a world-frame offset: it does not swing round with the robot
    assert not torch.allclose(ego1[0], ego0[0], atol=1e-3), "the ego camera does turn with the robot"


def test_exo_pose_perturbation_reaches_the_camera(scene):
    cfg = ExoCameraCfg(sphere_radius=0.3, resample="frame")
    pose = ExoCameraPose(scene.sim, scene.exo_camera, cfg, torch.Generator().manual_seed(1))
    everyone = torch.ones(NUM_WORLDS, dtype=torch.bool)
    pose.reset(everyone)  # "frame" mode: the episode start draws nothing (the next frame draws for all)
    assert torch.equal(pose.offset, torch.tensor(EXO_OFFSET).expand(NUM_WORLDS, 3))
    pose.on_frame()
    place(scene)
    scene.sim.forward()
    cam_pos, cam_mat = cam_pose(scene, scene.exo_camera)
    torch.testing.assert_close(cam_pos, scene.sim.xpos[:, scene.base_body] + pose.offset)
    torch.testing.assert_close(cam_mat, pose.rotation)
    displacement = (pose.offset - torch.tensor(EXO_OFFSET)).norm(dim=1)
    assert (displacement <= 0.3 + 1e-6).all() and (displacement > 0).all()
    assert (pose.rpy.abs() <= math.radians(5.0) + 1e-6).all()
    # Masked resample: only world 1 moves, the others keep their pose bit for bit.
    before_off, before_rot = pose.offset.clone(), pose.rotation.clone()
    pose.resample(torch.tensor([False, True, False]))
    assert torch.equal(pose.offset[[0, 2]], before_off[[0, 2]])
    assert torch.equal(pose.rotation[[0, 2]], before_rot[[0, 2]])
    assert not torch.equal(pose.offset[1], before_off[1])
    assert torch.equal(scene.sim.cam_pos0[:, scene.exo_camera], pose.offset)
    # "frame" mode draws a new pose per depth frame, "episode" mode keeps it.
    before = pose.offset.clone()
    pose.on_frame()
    assert not torch.equal(pose.offset, before)
    fixed = ExoCameraPose(scene.sim, scene.exo_camera, dataclasses.replace(cfg, resample="episode"),
                          torch.Generator().manual_seed(2))
    fixed.reset(everyone)
    assert not torch.equal(fixed.offset, torch.tensor(EXO_OFFSET).expand(NUM_WORLDS, 3))
    before = fixed.offset.clone()
    fixed.on_frame()
    assert torch.equal(fixed.offset, before)
    # "run" mode draws one pose per world at creation and holds it through frames and episode starts.
    held = ExoCameraPose(scene.sim, scene.exo_camera, dataclasses.replace(cfg, resample="run"),
                         torch.Generator().manual_seed(3))
    drawn = held.offset.clone()
    assert not torch.equal(drawn, torch.tensor(EXO_OFFSET).expand(NUM_WORLDS, 3))
    assert torch.equal(scene.sim.cam_pos0[:, scene.exo_camera], drawn)
    held.on_frame()
    held.reset(everyone)
    assert torch.equal(held.offset, drawn)
    # Without noise the pose is the model's nominal one, whatever was written before.
    ExoCameraPose(scene.sim, scene.exo_camera, ExoCameraCfg(angle_range_deg=(0, 0, 0)), torch.Generator()).on_frame()
    nominal = torch.as_tensor(scene.mjm.cam_mat0[scene.exo_camera], dtype=torch.float32).view(3, 3)
    assert torch.equal(scene.sim.cam_mat0[:, scene.exo_camera], nominal.expand(NUM_WORLDS, 3, 3))
    assert torch.equal(scene.sim.cam_pos0[:, scene.exo_camera], torch.tensor(EXO_OFFSET).expand(NUM_WORLDS, 3))


def test_exo_angle_laws():
    nominal = torch.tensor([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # view −z, image up +x
    a = math.radians(5.0)
    view = lambda rot: -rot[..., :, 2]  # noqa: E731 (optical axis in the world)
    zero = torch.zeros(1, 3)
    for law in ("paper", "reference"):
        torch.testing.assert_close(exo_rotation(nominal, zero, law)[0], nominal)
    # Paper law: roll tilts the view sideways, pitch fore/aft, yaw keeps it vertical.
    rot = exo_rotation(nominal, torch.tensor([[a, 0, 0], [0, a, 0], [0, 0, a]]), "paper")
    torch.testing.assert_close(view(rot), torch.tensor([[0, math.sin(a), -math.cos(a)],
                                                        [-math.sin(a), 0, -math.cos(a)], [0, 0, -1.0]]))
    # Reference law = Isaac Gym's euler ZYX (ψ, 90° + θ, φ) in Isaac camera axes (x view, y left, z up).
    rpy = torch.tensor([[0.03, -0.07, 0.05], [a, 0, 0], [0, a, 0]])
    isaac_to_mj = torch.tensor([[0.0, 0, -1], [-1, 0, 0], [0, 1, 0]])  # columns: MuJoCo camera axes
    isaac = quat_to_mat(quat_from_euler_xyz(rpy[:, 0], math.pi / 2 + rpy[:, 1], rpy[:, 2]))
    ref = exo_rotation(nominal, rpy, "reference")
    torch.testing.assert_close(ref, isaac @ isaac_to_mj)
    # ... where roll only spins the image about the (vertical) optical axis, like yaw.
    torch.testing.assert_close(view(ref[1]), torch.tensor([0, 0, -1.0]))
    torch.testing.assert_close(view(ref[2]), torch.tensor([-math.sin(a), 0, -math.cos(a)]))


def test_ego_pitch_looks_down_when_positive(scene):
    pitch = EgoCameraPitch(scene.sim, scene.ego_camera, EgoCameraCfg(), torch.Generator().manual_seed(3))
    pitch.pitch = torch.tensor([math.radians(5.0), 0.0, math.radians(-5.0)])
    pitch.write()
    place(scene)
    scene.sim.forward()
    _, mat = cam_pose(scene, scene.ego_camera)
    view = -mat[:, :, 2]
    s = math.sin(math.radians(5.0))
    torch.testing.assert_close(view[:, 2], torch.tensor([-s, 0.0, s]), atol=1e-5, rtol=0)
    c = math.cos(math.radians(5.0))
    torch.testing.assert_close(view[:, 0], torch.tensor([c, 1.0, c]), atol=1e-5, rtol=0)
    # Resampled per world at reset, within ±5°, masked.
    pitch.resample(torch.tensor([True, False, True]))
    assert pitch.pitch[1] == 0.0 and (pitch.pitch.abs() <= math.radians(5.0)).all()
    assert pitch.pitch[0] != math.radians(5.0)


def test_exo_sphere_radius_per_block_of_worlds(scene):
    """A tuple of radii gives each equal block of worlds its own R_s (one env, several R_s^e)."""
    assert world_radii((0.1, 0.3), 6, "cpu").view(-1).tolist() == pytest.approx([0.1] * 3 + [0.3] * 3)
    for bad in ((0.1, 0.2), (-0.1,), ()):
        with pytest.raises(ValueError, match="sphere_radius"):
            world_radii(bad, NUM_WORLDS, "cpu")
    pose = ExoCameraPose(scene.sim, scene.exo_camera, ExoCameraCfg(sphere_radius=(0.0, 0.2, 0.5)),
                         torch.Generator().manual_seed(2))
    displacements = []
    for _ in range(200):
        pose.on_frame()
        displacements.append((pose.offset - torch.tensor(EXO_OFFSET)).norm(dim=1))
    largest = torch.stack(displacements).amax(dim=0)
    assert largest[0] == 0.0
    assert 0.18 < largest[1] <= 0.2 + 1e-6 and 0.45 < largest[2] <= 0.5 + 1e-6


@pytest.mark.parametrize("resample", ["frame", "episode", "run"])
def test_set_radius_takes_every_world_to_the_new_radius_at_once(scene, resample):
    """The web viewer's R_s control: a new pose for every world now, within the new radius, whatever
    the resample mode (in "run" mode no later draw would come)."""
    pose = ExoCameraPose(scene.sim, scene.exo_camera, ExoCameraCfg(sphere_radius=0.0, resample=resample),
                         torch.Generator().manual_seed(5))
    radius = pose.radius
    pose.set_radius(0.4)
    assert pose.radius is radius and torch.equal(radius, torch.full((NUM_WORLDS, 1), 0.4))  # in place
    assert pose.cfg.sphere_radius == 0.4
    displacement = (pose.offset - torch.tensor(EXO_OFFSET)).norm(dim=1)
    assert (displacement > 0).all() and (displacement <= 0.4 + 1e-6).all()
    assert torch.equal(scene.sim.cam_pos0[:, scene.exo_camera], pose.offset)
    with pytest.raises(ValueError, match="must be ≥ 0 m"):
        pose.set_radius(-0.1)


# ---- sphere sampler -----------------------------------------------------------------------------
def test_paper_sphere_law_is_uniform_in_the_ball():
    g = torch.Generator().manual_seed(0)
    z = sample_sphere_offsets(20000, 0.4, "paper", g).double()
    r = z.norm(dim=1)
    assert r.max() <= 0.4 + 1e-6
    assert stats.kstest(((r / 0.4) ** 3).numpy(), "uniform").pvalue > 1e-3  # CDF (r/R)³
    unit = z / r.unsqueeze(1)
    assert stats.kstest(((unit[:, 2] + 1) / 2).numpy(), "uniform").pvalue > 1e-3  # Archimedes: z ~ U(−1, 1)
    azimuth = torch.atan2(unit[:, 1], unit[:, 0])
    assert stats.kstest(((azimuth + math.pi) / (2 * math.pi)).numpy(), "uniform").pvalue > 1e-3


def test_reference_sphere_law_reaches_the_cube_root_of_r():
    g = torch.Generator().manual_seed(1)
    radius = 0.1
    z = sample_sphere_offsets(20000, radius, "reference", g).double()
    r = z.norm(dim=1)
    r_max = radius ** (1 / 3)  # 0.464 m, not 0.1 m
    assert r.max() <= r_max + 1e-6 and r.max() > 0.99 * r_max
    assert stats.kstest((r ** 3 / radius).numpy(), "uniform").pvalue > 1e-3  # CDF r³/R on [0, R^(1/3)]
    unit = z / r.unsqueeze(1)
    assert stats.kstest(((unit[:, 0] + 1) / 2).numpy(), "uniform").pvalue > 1e-3


@pytest.mark.parametrize("law", ["paper", "reference"])
@pytest.mark.parametrize("radius", [0.1, 0.3, 0.5])
def test_mean_offset_norm_is_the_samplers_mean_displacement(law, radius):
    g = torch.Generator().manual_seed(3)
    drawn = sample_sphere_offsets(40000, radius, law, g).double().norm(dim=1).mean().item()
    assert mean_offset_norm(radius, law) == pytest.approx(drawn, rel=0.01)
    with pytest.raises(ValueError, match="sphere law"):
        mean_offset_norm(radius, "uniform")


def test_zero_radius_is_exactly_zero():
    g = torch.Generator().manual_seed(2)
    for law in ("paper", "reference"):
        assert torch.equal(sample_sphere_offsets(1000, 0.0, law, g), torch.zeros(1000, 3))


# ---- dropout ------------------------------------------------------------------------------------
def simulate_dropout(cfg, num_worlds=2000, frames=2400, seed=0):
    """Step the process, recording every completed spell: (state, length, minimum, start frame)."""
    rd = RemoteDropout(num_worlds, cfg, torch.Generator().manual_seed(seed))
    history, spells = [], []
    for j in range(frames):
        was, length, minimum = rd.connected.clone(), rd.spell_len.clone(), rd.min_duration.clone()
        now = rd.step().clone()
        history.append(now)
        ended = was != now
        spells.append(torch.stack([was[ended].float(), length[ended].float(), minimum[ended],
                                   (j - length[ended]).float()], dim=1))
    return rd, torch.stack(history), torch.cat(spells)


def test_paper_dropout_minimum_geometric_tail_and_fraction():
    cfg = RemoteDropoutCfg(law="paper")
    rd, history, spells = simulate_dropout(cfg)
    off = spells[spells[:, 0] == 0]
    on = spells[(spells[:, 0] == 1) & (spells[:, 3] > 0)]  # connected spells after a reconnection
    assert len(off) > 10000
    # Minimum: a stream stays dropped for at least its own T_d, drawn from N(2.0, 0.1) s.
    assert (off[:, 1] * cfg.frame_dt >= off[:, 2] - 1e-6).all()
    assert abs(float(off[:, 2].mean()) - 2.0) < 0.01 and abs(float(off[:, 2].std()) - 0.1) < 0.01
    # Tail: frames beyond the minimum ~ Geometric(0.1) on {0, 1, ...} (spells starting early enough
    # that the end of the run cannot cut them).
    early = off[off[:, 3] < history.shape[0] - 300]
    extra = (early[:, 1] - torch.ceil(early[:, 2] / cfg.frame_dt - 1e-6)).long()
    assert extra.min() == 0
    counts = torch.bincount(extra, minlength=200).double()
    g = torch.arange(30, dtype=torch.float64)
    expected = len(extra) * cfg.p_reconnect * (1 - cfg.p_reconnect) ** g
    chi2 = float(((counts[:30] - expected) ** 2 / expected).sum())
    assert stats.chi2(29).sf(chi2) > 1e-3, chi2
    # Connected spells: Geometric(0.1) on {1, 2, ...}, mean 10 frames.
    assert on[:, 1].min() == 1 and abs(float(on[:, 1].mean()) - 10.0) < 0.3
    # Mean disconnected spell 29.5 frames; disconnected fraction 29.5/39.5 = 0.747 once stationary.
    assert abs(float(off[:, 1].mean()) - 29.5) < 0.3
    fraction = 1.0 - history[600:].float().mean()
    assert abs(float(fraction) - 29.5 / 39.5) < 0.01, fraction
    # The logging counters agree with the trajectory.
    torch.testing.assert_close(rd.disconnected_fraction(), 1.0 - history.float().mean())
    assert int(rd.spell_hist[0].sum()) == len(off) and int(rd.spell_hist[1].sum()) == int((spells[:, 0] == 1).sum())
    assert abs(float(rd.mean_completed_spell_s()) - float(off[:, 1].mean()) * 0.1) < 1e-3
    world_minutes = history.numel() * cfg.frame_dt / 60.0  # history: (frames, worlds)
    assert float(rd.dropouts_per_world_minute()) == pytest.approx(len(off) / world_minutes, rel=1e-5)


def test_reference_dropout_minimum_holds_for_both_states():
    cfg = RemoteDropoutCfg(law="reference")
    rd, history, spells = simulate_dropout(cfg)
    assert (spells[:, 1] * cfg.frame_dt >= spells[:, 2] - 1e-6).all()
    for state in (0, 1):
        lengths = spells[(spells[:, 0] == state) & (spells[:, 3] < history.shape[0] - 300), 1]
        assert lengths.min() >= 16 and abs(float(lengths.mean()) - 29.5) < 0.4
    fraction = 1.0 - history[600:].float().mean()
    assert abs(float(fraction) - 0.5) < 0.015, fraction


def test_full_and_off_modes():
    g = torch.Generator().manual_seed(4)
    full = RemoteDropout(8, RemoteDropoutCfg(mode="full"), g)
    off = RemoteDropout(8, RemoteDropoutCfg(mode="off"), g)
    for _ in range(100):
        assert not full.step().any() and off.step().all()
    assert float(full.disconnected_fraction()) == 1.0 and float(off.disconnected_fraction()) == 0.0
    full.reset(torch.ones(8, dtype=torch.bool))
    assert not full.connected.any()


@pytest.mark.parametrize("mode", ["off", "random"])
def test_forced_disconnect_holds_the_chosen_worlds_from_their_cut_on(mode):
    dropout = RemoteDropout(4, RemoteDropoutCfg(mode=mode), torch.Generator().manual_seed(7))
    free = RemoteDropout(4, RemoteDropoutCfg(mode=mode), torch.Generator().manual_seed(7))
    episode_s = torch.zeros(4)
    dropout.force_disconnect(torch.tensor([True, False, False, False]), 0.3, lambda: episode_s)
    for frame in range(40):
        episode_s += 0.1
        if frame == 20:
            episode_s[0] = 0.0  # world 0 starts a new episode: connected again until its cut
            dropout.reset(torch.tensor([True, False, False, False]))
            free.reset(torch.tensor([True, False, False, False]))
        held, b_t = dropout.step(), free.step()
        assert torch.equal(held[1:], b_t[1:])  # other worlds: the mode's own process, draw for draw
        if episode_s[0] >= 0.3 - 1e-6:
            assert not held[0]
        else:  # before the cut (also after the new episode's reset) world 0 follows the mode
            assert bool(held[0]) == bool(b_t[0])
    if mode == "off":  # the counters keep the mode's decisions, not the hold
        assert dropout.disconnected_frames == free.disconnected_frames == 0


def test_set_mode_switches_every_world_at_once():
    """The web viewer's switch: "full" disconnects every world at once and holds it, "off" connects it,
    "random" carries on from the state it finds; in place, for a captured step."""
    dropout = RemoteDropout(8, RemoteDropoutCfg(mode=("off", "random")), torch.Generator().manual_seed(3))
    full = dropout._full
    dropout.set_mode("full")
    assert dropout._full is full and full.all() and not dropout.connected.any()
    for _ in range(50):
        assert not dropout.step().any()
    dropout.set_mode("off")
    assert dropout.connected.all() and dropout.step().all()
    dropout.set_mode("random")
    assert dropout.cfg.mode == "random" and dropout.connected.all()
    assert not torch.stack([dropout.step() for _ in range(200)]).all()  # the law drops again
    with pytest.raises(ValueError, match="unknown remote-dropout mode"):
        dropout.set_mode("sometimes")


def test_dropout_modes_per_block_of_worlds():
    """A tuple of modes: each equal block of worlds follows its own mode; a block in "random" draws the
    same process as a whole env in that mode with the same generator."""
    blocks = RemoteDropout(12, RemoteDropoutCfg(mode=("off", "random", "full")), torch.Generator().manual_seed(6))
    alone = RemoteDropout(12, RemoteDropoutCfg(mode="random"), torch.Generator().manual_seed(6))
    for _ in range(300):
        b, a = blocks.step(), alone.step()
        assert b[:4].all() and not b[8:].any()
        assert torch.equal(b[4:8], a[4:8])
    blocks.reset(torch.ones(12, dtype=torch.bool))
    assert blocks.connected.tolist() == [True] * 8 + [False] * 4
    with pytest.raises(ValueError, match="dropout mode"):
        RemoteDropout(8, RemoteDropoutCfg(mode=("off", "random", "full")), torch.Generator())
    with pytest.raises(ValueError, match="unknown remote-dropout mode .sometimes."):
        RemoteDropout(8, RemoteDropoutCfg(mode=("off", "sometimes")), torch.Generator())


def test_dropped_stream_is_zero_with_flag_zero():
    images = torch.rand(3, 2, 58, 87) - 0.5
    available = torch.tensor([True, False, True])
    out, b = RemoteDropout.apply(images, available)
    assert b.shape == (3, 1) and b.squeeze(1).tolist() == [1.0, 0.0, 1.0]
    assert (out[1, 1] == 0).all()
    assert torch.equal(out[:, 0], images[:, 0]) and torch.equal(out[[0, 2], 1], images[[0, 2], 1])


def test_dropout_reset_touches_only_masked_worlds():
    rd = RemoteDropout(4, RemoteDropoutCfg(), torch.Generator().manual_seed(5))
    rd.connected[:] = False
    rd.spell_len[:] = 7
    before = rd.min_duration.clone()
    rd.reset(torch.tensor([True, False, True, False]))
    assert rd.connected.tolist() == [True, False, True, False]
    assert rd.spell_len.tolist() == [0, 7, 0, 7]
    assert torch.equal(rd.min_duration[[1, 3]], before[[1, 3]])


# ---- latency ------------------------------------------------------------------------------------
def synthetic(step, n=3):
    """Frame 'rendered' at `step`: every pixel of world w reads 1000·w + step."""
    return (1000.0 * torch.arange(n) + step).view(n, 1, 1).expand(n, 2, 2).clone()


def test_frame_k_is_delivered_at_k_plus_one_and_held_for_five_steps():
    buf = DelayedFrameBuffer(3, (2, 2), update_interval=5, delay=1)
    seen = []
    for k in range(23):
        out = buf.step(k, synthetic(k) if buf.is_frame_step(k) else None)
        seen.append(out[:, 0, 0].clone())
    seen = torch.stack(seen) - 1000.0 * torch.arange(3)
    assert seen[0].tolist() == [0.0] * 3, "the first frame of an episode fills the buffer at once"
    for k in range(1, 23):
        assert seen[k].tolist() == [5.0 * ((k - 1) // 5)] * 3, k  # frame 5·⌊(k−1)/5⌋
    for frame in (0, 5, 10, 15):
        assert (seen[frame + 1:frame + 6] == frame).all()  # held for 5 steps, k+1 … k+5
    with pytest.raises(ValueError):
        buf.step(23, synthetic(23))


def test_latency_buffer_masked_reset():
    buf = DelayedFrameBuffer(3, (2, 2), update_interval=5, delay=1)
    for k in range(13):
        buf.step(k, synthetic(k) if buf.is_frame_step(k) else None)
    buf.reset(torch.tensor([False, True, False]))
    offset = 1000.0 * torch.arange(3)
    for k in range(13, 17):
        out = buf.step(k, synthetic(k) if buf.is_frame_step(k) else None)[:, 0, 0] - offset
        if k < 15:  # world 1 waits for its first frame; the others are untouched
            assert out.tolist() == [10.0, -1000.0, 10.0] and buf.valid.tolist() == [True, False, True]
        elif k == 15:  # its first frame arrives and is delivered at once; the others still see frame 10
            assert out.tolist() == [10.0, 15.0, 10.0]
        else:
            assert out.tolist() == [15.0] * 3
    zero_delay = DelayedFrameBuffer(1, (1,), update_interval=5, delay=0)
    zero_delay.step(0, torch.zeros(1, 1))
    assert float(zero_delay.step(5, torch.ones(1, 1))) == 1.0


def test_pipeline_delivers_rendered_frames_with_latency_and_dropout(scene, sensor):
    g = torch.Generator().manual_seed(6)
    exo = ExoCameraPose(scene.sim, scene.exo_camera, ExoCameraCfg(angle_range_deg=(0, 0, 0), resample="frame"), g)
    dropout = RemoteDropout(NUM_WORLDS, RemoteDropoutCfg(mode="full"), g)
    pipe = DepthPipeline(sensor, exo_pose=exo, dropout=dropout)
    place(scene)
    pipe.reset(torch.ones(NUM_WORLDS, dtype=torch.bool))
    frame0 = sensor.render()
    delivered = []
    for k in range(7):
        if k == 3:  # the robots move after frame 0: nothing changes before frame 5 is delivered (step 6)
            place(scene, xy=[[1.5, 0.0], [8.5, 0.0], [8.5, 0.3]])
        images, b = pipe.step(k)
        delivered.append((images.clone(), b.clone()))
    for k in range(6):
        torch.testing.assert_close(delivered[k][0][:, 0], frame0[:, 0])
    assert not torch.allclose(delivered[6][0][:, 0], frame0[:, 0])
    for images, b in delivered:  # "full" dropout: the exo stream reaches the network as zeros, b_t = 0
        assert (images[:, 1] == 0).all() and (b == 0).all()
    assert delivered[0][0].shape == (NUM_WORLDS, 2, 58, 87)


def test_a_camera_the_policy_does_not_read_is_not_rendered_and_its_slot_stays_zero(scene, sensor):
    """An exo-only pipeline renders one camera into slot 1 of the two-slot stack: the same exo image as
    the two-camera render's, zeros where the onboard image would be; a slot given twice is refused."""
    exo_only = DepthSensor(scene.sim, scene.mjm, [scene.exo_camera], DepthCameraCfg())
    pipe = DepthPipeline(exo_only, delay=0, streams=[1], num_streams=2)
    place(scene)
    pipe.reset(torch.ones(NUM_WORLDS, dtype=torch.bool))
    images, b = pipe.step(0)
    both = sensor.render()
    assert images.shape == both.shape == (NUM_WORLDS, 2, 58, 87) and (b == 1).all()
    torch.testing.assert_close(images[:, 1], both[:, 1], rtol=0, atol=0)
    assert (images[:, 0] == 0).all() and (both[:, 0] != 0).any()
    with pytest.raises(ValueError, match="its own slot"):
        DepthPipeline(sensor, streams=[1, 1], num_streams=2)


def test_a_world_reset_between_render_and_delivery_never_sees_the_old_frame():
    buf = DelayedFrameBuffer(2, (1,), update_interval=5, delay=1)
    frames = {k: torch.full((2, 1), 100.0 + k) for k in range(0, 20, 5)}
    seen, fresh = [], []
    for k in range(12):
        if k == 6:  # world 1 resets at a delivery step: frame 105 (its old episode) is in flight
            buf.reset(torch.tensor([False, True]))
        out = buf.step(k, frames.get(k))
        seen.append(out[:, 0].tolist())
        fresh.append(buf.fresh.tolist())
    assert seen[6] == [105.0, 0.0] and fresh[6] == [True, False]
    assert seen[10] == [105.0, 110.0] and fresh[10] == [False, True]  # its new episode's first frame, at once
    assert seen[11] == [110.0, 110.0] and fresh[11] == [True, False]  # the same frame is fresh only once
    assert fresh[0] == [True, True] and not any(any(f) for f in fresh[1:6])  # first frame: at once, once


@pytest.mark.parametrize("delay", [0, 1, 3, 5])
def test_an_arrival_slot_delivers_each_world_at_most_one_frame(delay):
    """arrival_slot (host int) is None exactly where max_fresh is 0; the steps that share one
    (a frame's render step and its delivery `delay` steps later) give each world at most one fresh
    frame between them, so a replay may encode them as one step."""
    gen = torch.Generator().manual_seed(5)
    buf = DelayedFrameBuffer(16, (1,), update_interval=5, delay=delay)
    fresh_per_slot, steps_per_slot = {}, {}
    for k in range(80):
        buf.reset(torch.rand(16, generator=gen) < 0.15)
        buf.step(k, torch.full((16, 1), float(k)) if buf.is_frame_step(k) else None)
        assert (buf.arrival_slot is None) == (buf.max_fresh == 0), k
        if buf.arrival_slot is not None:
            slot = buf.arrival_slot
            fresh_per_slot[slot] = fresh_per_slot.get(slot, 0) + buf.fresh.long()
            steps_per_slot.setdefault(slot, []).append(k)
    assert all(int(count.max()) <= 1 for count in fresh_per_slot.values())
    shared = 0 < delay < 5  # the render step and the delivery step are two steps of one slot
    assert all(len(steps) == (2 if shared else 1) for steps in list(steps_per_slot.values())[1:-1])


def test_max_fresh_bounds_the_fresh_worlds_and_is_zero_between_frames():
    """The host-side bound a consumer may skip its encoder on: never below the fresh worlds' count."""
    gen = torch.Generator().manual_seed(3)
    buf = DelayedFrameBuffer(4, (1,), update_interval=5, delay=1)
    hints = []
    for k in range(60):
        buf.reset(torch.rand(4, generator=gen) < 0.1)  # episode starts at random steps
        buf.step(k, torch.full((4, 1), float(k)) if buf.is_frame_step(k) else None)
        assert int(buf.fresh.sum()) <= buf.max_fresh, k
        hints.append(buf.max_fresh)
    assert hints == [4 if k % 5 in (0, 1) else 0 for k in range(60)]  # frame steps (first frames) and deliveries


def test_a_frame_reaches_at_most_max_first_frames_new_episodes_at_once():
    """Of the worlds a frame starts (their episode's first), the lowest-numbered max_first_frames get it at
    its render step and the rest one latency later with every world, each once; max_fresh says so."""
    buf = DelayedFrameBuffer(6, (1,), update_interval=5, delay=1, max_first_frames=2)
    fresh, bounds = [], []
    for k in range(8):
        if k == 4:
            buf.reset(torch.tensor([False, True, False, True, True, False]))
        delivered = buf.step(k, torch.full((6, 1), float(k)) if buf.is_frame_step(k) else None)
        fresh.append(buf.fresh.nonzero().flatten().tolist())
        bounds.append(buf.max_fresh)
        assert len(fresh[-1]) <= buf.max_fresh
    assert fresh == [[0, 1], [2, 3, 4, 5], [], [], [], [1, 3], [0, 2, 4, 5], []]
    assert bounds == [2, 6, 0, 0, 0, 2, 6, 0]
    assert delivered.flatten().tolist() == [5.0] * 6
    with pytest.raises(ValueError, match="max_first_frames"):
        DelayedFrameBuffer(6, (1,), max_first_frames=0)
