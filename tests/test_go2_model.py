"""Checks of resources/robots/go2/go2.xml against the facts in docs/references.md (G1–G10).

Fast tests use C MuJoCo only; one small test runs the model through MuJoCo Warp on the CPU.
"""

from pathlib import Path

import mujoco
import numpy as np
import pytest

XML = Path(__file__).resolve().parents[1] / "resources" / "robots" / "go2" / "go2.xml"

LEGS = ("FL", "FR", "RL", "RR")
PARTS = ("hip", "thigh", "calf")
JOINTS = [f"{leg}_{p}_joint" for leg in LEGS for p in PARTS]
ACTUATORS = [f"{leg}_{p}" for leg in LEGS for p in PARTS]
DEFAULT_Q = np.array([0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5])

# docs/references.md, G1
HIP_RANGE = (-1.0472, 1.0472)
FRONT_THIGH_RANGE = (-1.5708, 3.4907)
REAR_THIGH_RANGE = (-0.5236, 4.5379)
KNEE_RANGE = (-2.7227, -0.83776)

# docs/references.md, G2, left-front link, (mass, com, (Ixx, Iyy, Izz, Ixy, Ixz, Iyz))
FL_INERTIALS = {
    "hip": (0.678, (-0.0054, 0.00194, -0.000105), (0.00048, 0.000884, 0.000596, -3.01e-6, 1.11e-6, -1.42e-6)),
    "thigh": (1.152, (-0.00374, -0.0223, -0.0327), (0.00584, 0.0058, 0.00103, 8.72e-5, -0.000289, 0.000808)),
    "calf": (0.154, (0.00548, -0.000975, -0.115), (0.00108, 0.0011, 3.29e-5, 3.4e-7, 1.72e-5, 8.28e-6)),
    "foot": (0.04, (0.0, 0.0, 0.0), (9.6e-6, 9.6e-6, 9.6e-6, 0.0, 0.0, 0.0)),
}
BASE_INERTIAL = (6.921, (0.021112, 0.0, -0.005366), (0.02448, 0.098077, 0.107, 0.00012166, 0.0014849, -3.12e-5))


def mirrored(part, leg):
    """Apply the mirroring rules (docs/references.md, G3) to the FL values."""
    mass, com, (ixx, iyy, izz, ixy, ixz, iyz) = FL_INERTIALS[part]
    cx, cy, cz = com
    if leg[1] == "R":  # left -> right: negate COM y, Ixy, Iyz
        cy, ixy, iyz = -cy, -ixy, -iyz
    if leg[0] == "R" and part == "hip":  # front -> rear (hip only): negate COM x, Ixy, Ixz
        cx, ixy, ixz = -cx, -ixy, -ixz
    return mass, (cx, cy, cz), (ixx, iyy, izz, ixy, ixz, iyz)


def tensor(i6):
    ixx, iyy, izz, ixy, ixz, iyz = i6
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def body_tensor(m, b):
    """Full inertia tensor about the COM in the body frame, rebuilt from MuJoCo's principal form."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, m.body_iquat[b])
    r = r.reshape(3, 3)
    return r @ np.diag(m.body_inertia[b]) @ r.T


def roll_pitch(quat):
    w, x, y, z = quat
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def with_floor(friction=1.0):
    """Robot plus a terrain-like plane (contype=1, conaffinity=2), compiled."""
    spec = mujoco.MjSpec.from_file(str(XML))
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        contype=1,
        conaffinity=2,
        friction=[friction, 0.005, 0.0001],
    )
    return spec.compile()


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(XML))


@pytest.fixture(scope="module")
def home(model):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    mujoco.mj_forward(model, d)
    return d


def to_base(d, p):
    """World point -> base frame."""
    return d.xmat[1].reshape(3, 3).T @ (p - d.xpos[1])


# --------------------------------------------------------------------------- structure


def test_compiles_and_sizes(model):
    assert model.nq == 19 and model.nv == 18 and model.nu == 12
    assert model.body(1).name == "base"
    assert model.joint(0).name == "root" and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    for leg in LEGS:
        for p in ("hip", "thigh", "calf", "foot"):
            model.body(f"{leg}_{p}")  # raises KeyError if missing
    model.body("Head_upper")
    model.body("Head_lower")


def test_options(model):
    o = model.opt
    assert o.timestep == pytest.approx(0.005)
    assert o.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert o.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert o.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert o.iterations == 4 and o.ls_iterations == 10
    np.testing.assert_allclose(o.gravity, [0, 0, -9.81])


def test_total_mass(model):
    assert model.body_subtreemass[0] == pytest.approx(16.087, rel=0.01)
    assert model.body_mass.sum() == pytest.approx(16.087, abs=1e-6)


def test_inertials_match_urdf(model):
    b = model.body("base").id
    mass, com, i6 = BASE_INERTIAL
    assert model.body_mass[b] == pytest.approx(mass)
    np.testing.assert_allclose(model.body_ipos[b], com, atol=1e-9)
    np.testing.assert_allclose(body_tensor(model, b), tensor(i6), atol=1e-9)
    for leg in LEGS:
        for part in FL_INERTIALS:
            b = model.body(f"{leg}_{part}").id
            mass, com, i6 = mirrored(part, leg)
            assert model.body_mass[b] == pytest.approx(mass), (leg, part)
            np.testing.assert_allclose(model.body_ipos[b], com, atol=1e-9, err_msg=f"{leg}_{part}")
            np.testing.assert_allclose(body_tensor(model, b), tensor(i6), atol=1e-9, err_msg=f"{leg}_{part}")
    for name in ("Head_upper", "Head_lower"):
        assert model.body_mass[model.body(name).id] == pytest.approx(0.001)


def test_rotors(model):
    spin, other = 0.000111842, 0.000059647
    for leg in LEGS:
        sx = 1 if leg[0] == "F" else -1
        sy = 1 if leg[1] == "L" else -1
        mounts = {
            "hip": ("base", (sx * 0.11215, sy * 0.04675, 0.0), (spin, other, other)),
            "thigh": (f"{leg}_hip", (0.0, -sy * 0.00015, 0.0), (other, spin, other)),
            "calf": (f"{leg}_thigh", (0.0, -sy * 0.03235, 0.0), (other, spin, other)),
        }
        for part, (parent, pos, diag) in mounts.items():
            r = model.body(f"{leg}_{part}_rotor")
            assert model.body(r.parentid[0]).name == parent
            assert model.body_jntnum[r.id] == 0
            assert model.body_mass[r.id] == pytest.approx(0.089)
            np.testing.assert_allclose(model.body_pos[r.id], pos, atol=1e-9)
            np.testing.assert_allclose(body_tensor(model, r.id), np.diag(diag), atol=1e-12)


def test_kinematic_tree(model):
    for leg in LEGS:
        sx = 1 if leg[0] == "F" else -1
        sy = 1 if leg[1] == "L" else -1
        np.testing.assert_allclose(model.body(f"{leg}_hip").pos, [sx * 0.1934, sy * 0.0465, 0])
        np.testing.assert_allclose(model.body(f"{leg}_thigh").pos, [0, sy * 0.0955, 0])
        np.testing.assert_allclose(model.body(f"{leg}_calf").pos, [0, 0, -0.213])
        np.testing.assert_allclose(model.body(f"{leg}_foot").pos, [0, 0, -0.213])
        assert model.body_jntnum[model.body(f"{leg}_foot").id] == 0


def test_joints(model):
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == 12
    assert [model.joint(j).name for j in hinges] == JOINTS
    # qpos order FL, FR, RL, RR x (hip, thigh, calf)
    assert [model.jnt_qposadr[model.joint(n).id] for n in JOINTS] == list(range(7, 19))
    for name in JOINTS:
        j = model.joint(name).id
        leg, part = name.split("_")[:2]
        if part == "hip":
            axis, rng = (1, 0, 0), HIP_RANGE
        elif part == "thigh":
            axis, rng = (0, 1, 0), FRONT_THIGH_RANGE if leg[0] == "F" else REAR_THIGH_RANGE
        else:
            axis, rng = (0, 1, 0), KNEE_RANGE
        np.testing.assert_allclose(model.jnt_axis[j], axis)
        assert model.jnt_limited[j]
        np.testing.assert_allclose(model.jnt_range[j], rng)
        d = model.jnt_dofadr[j]
        assert model.dof_armature[d] == pytest.approx(0.01)
        assert model.dof_damping[d] == 0.0
        assert model.dof_frictionloss[d] == 0.0


def test_actuators(model):
    assert [model.actuator(i).name for i in range(model.nu)] == ACTUATORS
    for i, jname in enumerate(JOINTS):
        assert model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
        assert model.actuator_trnid[i, 0] == model.joint(jname).id
        assert model.actuator_gainprm[i, 0] == pytest.approx(30.0)
        np.testing.assert_allclose(model.actuator_biasprm[i, :3], [0.0, -30.0, -0.6])
        assert not model.actuator_ctrllimited[i]
        assert model.actuator_forcelimited[i]
        lim = 45.43 if jname.endswith("calf_joint") else 23.7
        np.testing.assert_allclose(model.actuator_forcerange[i], [-lim, lim])


# --------------------------------------------------------------------------- collision


def test_collision_geoms(model):
    allowed = {int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CAPSULE)}
    for g in range(model.ngeom):
        assert model.geom(g).name, f"geom {g} has no name"
        assert int(model.geom_type[g]) in allowed, model.geom(g).name
        assert model.geom_contype[g] == 2 and model.geom_conaffinity[g] == 1
        assert model.geom_friction[g, 0] == pytest.approx(0.4)
        assert model.geom_condim[g] == 3
    for leg in LEGS:
        g = model.geom(f"{leg}_foot")
        assert g.bodyid[0] == model.body(f"{leg}_foot").id
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert g.size[0] == pytest.approx(0.022)
        np.testing.assert_allclose(g.pos, [-0.002, 0, 0])


def test_no_self_collision(model, home):
    ct, ca = model.geom_contype, model.geom_conaffinity
    for i in range(model.ngeom):
        for j in range(i + 1, model.ngeom):
            assert not ((ct[i] & ca[j]) or (ct[j] & ca[i]))
        # but collides with terrain (contype=1, conaffinity=2)
        assert (ct[i] & 2) or (1 & ca[i])
    assert model.npair == 0
    assert home.ncon == 0  # geoms overlap at the home pose, yet no contacts


# --------------------------------------------------------------------------- kinematics


def test_foot_fk_default_pose(model, home):
    """Default-pose foot-sphere centres (docs/references.md, G7) (base frame), mirrored to the right side."""
    expected = {"FL": (0.1763, 0.1727, -0.3015), "RL": (-0.2723, 0.1718, -0.2919)}
    expected["FR"] = (expected["FL"][0], -expected["FL"][1], expected["FL"][2])
    expected["RR"] = (expected["RL"][0], -expected["RL"][1], expected["RL"][2])
    np.testing.assert_allclose(home.qpos[7:], DEFAULT_Q)
    for leg, p in expected.items():
        got = to_base(home, home.geom_xpos[model.geom(f"{leg}_foot").id])
        np.testing.assert_allclose(got, p, atol=0.002, err_msg=leg)
    knee = {"FL": (0.0406, 0.1563, -0.1381), "RL": (-0.3726, 0.1530, -0.1050)}
    for leg, p in knee.items():
        got = to_base(home, home.xpos[model.body(f"{leg}_calf").id])
        np.testing.assert_allclose(got, p, atol=0.002, err_msg=leg)


def test_home_keyframe(model, home):
    k = model.key("home")
    np.testing.assert_allclose(k.qpos[3:7], [1, 0, 0, 0])
    np.testing.assert_allclose(k.ctrl, DEFAULT_Q)
    bottoms = [home.geom_xpos[model.geom(f"{leg}_foot").id][2] - 0.022 for leg in LEGS]
    assert min(bottoms) == pytest.approx(0.005, abs=5e-4)  # lowest foot 5 mm above z = 0
    assert max(bottoms) < 0.02


def test_cameras_and_imu(model, home):
    fovy = np.degrees(2 * np.arctan(np.tan(np.radians(43.5)) * 60 / 106))
    for name in ("ego_camera", "exo_camera"):
        c = model.camera(name)
        assert c.bodyid[0] == model.body("base").id
        assert c.fovy[0] == pytest.approx(fovy, abs=1e-4)
        np.testing.assert_array_equal(model.cam_resolution[c.id], [106, 60])
    ego, exo = model.camera("ego_camera"), model.camera("exo_camera")
    assert ego.mode[0] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    assert exo.mode[0] == mujoco.mjtCamLight.mjCAMLIGHT_TRACK
    np.testing.assert_allclose(ego.pos, [0.32715, -0.00003, 0.04297])
    np.testing.assert_allclose(exo.pos, [0.27, 0, 1.03])
    # camera frame columns: x = image right, y = image up, view direction = -z (base is level at home)
    r_ego = home.cam_xmat[ego.id].reshape(3, 3)
    np.testing.assert_allclose(-r_ego[:, 2], [1, 0, 0], atol=1e-9)  # looks forward
    np.testing.assert_allclose(r_ego[:, 1], [0, 0, 1], atol=1e-9)  # image up = +z
    r_exo = home.cam_xmat[exo.id].reshape(3, 3)
    np.testing.assert_allclose(-r_exo[:, 2], [0, 0, -1], atol=1e-9)  # looks down
    np.testing.assert_allclose(r_exo[:, 1], [1, 0, 0], atol=1e-9)  # image up = +x
    np.testing.assert_allclose(model.site("imu").pos, [-0.02557, 0, 0.04232])


# --------------------------------------------------------------------------- physics


def test_stands_on_plane():
    m = with_floor(friction=1.0)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    d.ctrl[:] = DEFAULT_Q
    steps = int(round(2.0 / m.opt.timestep))
    h = np.empty(steps)
    for i in range(steps):
        mujoco.mj_step(m, d)
        h[i] = d.qpos[2]
        roll, pitch = roll_pitch(d.qpos[3:7])
        assert abs(roll) < 0.1 and abs(pitch) < 0.1, (i, roll, pitch)
    assert np.isfinite(d.qpos).all()
    settled = h[-50:].mean()  # last 0.25 s
    assert 0.22 < settled < 0.33
    t = np.arange(1, steps + 1) * m.opt.timestep
    assert np.abs(h[t >= 0.5] - settled).max() < 0.02
    # only the feet touch the floor
    floor = m.geom("floor").id
    feet = {m.geom(f"{leg}_foot").id for leg in LEGS}
    touching = {c.geom2 if c.geom1 == floor else c.geom1 for c in d.contact[: d.ncon]}
    assert touching == feet


def test_mujoco_warp_steps():
    """Small MuJoCo Warp smoke test on the CPU (first kernel compile is slow; cached afterwards)."""
    wp = pytest.importorskip("warp")
    mjw = pytest.importorskip("mujoco_warp")
    wp.set_device("cpu")
    mjm = with_floor()
    mjd = mujoco.MjData(mjm)
    mujoco.mj_resetDataKeyframe(mjm, mjd, mjm.key("home").id)
    m = mjw.put_model(mjm)
    d = mjw.put_data(mjm, mjd, nworld=2)
    for _ in range(20):
        mjw.step(m, d)
    wp.synchronize()
    qpos = d.qpos.numpy()
    assert qpos.shape == (2, 19)
    assert np.isfinite(qpos).all() and np.isfinite(d.qvel.numpy()).all()
    assert (qpos[:, 2] > 0.25).all()  # fell onto its feet, not through the floor
    # same trajectory as C MuJoCo
    for _ in range(20):
        mujoco.mj_step(mjm, mjd)
    np.testing.assert_allclose(qpos[0], mjd.qpos, atol=1e-3)
    # also from make_data (qpos0: legs straight, base at body pos)
    d2 = mjw.make_data(mjm, nworld=2)
    for _ in range(5):
        mjw.step(m, d2)
    wp.synchronize()
    assert np.isfinite(d2.qpos.numpy()).all()
