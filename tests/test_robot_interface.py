"""The controller's robot interface without a robot or a second process: the Go2's messages and their
CRC (checked against values computed independently of crc.py), the joint mapping by name, the checks
that refuse an export, the safety clamps and stand-up, and the student's frame streams."""

import random
import subprocess
import sys

import numpy as np
import pytest

from legged_gym.deploy import crc
from legged_gym.deploy.frames import Frame, StudentFrames, frame_from_message, frame_message
from legged_gym.deploy.go2 import GO2, MOTOR_JOINTS, SIMULATED_GO2, JointMap, damping_cmd, low_cmd, robot_state
from legged_gym.deploy.go2_idl import LowCmd_, LowState_
from legged_gym.deploy.safety import ExportMismatch, StandUp, Watchdog, check_export, clamp_targets
from legged_gym.sim.scene import JOINTS

DEFAULT = [0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5]  # FL FR RL RR (training's order)
DEPTH = {"cameras": ["ego", "exo"], "resolution": {"width": 106, "height": 60}, "clip_m": [0.0, 3.0],
         "crop": {"top": 0, "bottom": 2, "left": 4, "right": 4}, "resize": [58, 87], "interpolation": "bicubic",
         "update_rate_hz": 10.0}


def export(**changes) -> dict:
    return {"joint_order": list(JOINTS), "default_joint_angles": DEFAULT, "kp": 30.0, "kd": 0.6,
            "control_dt": 0.02, **changes}


# ---- the CRC --------------------------------------------------------------------------------------
def crc_from_description(words) -> int:
    """Unitree's crc32_core as its description reads: per 32-bit word, per bit from the most significant,
    shift the register left, XOR the polynomial if the bit shifted out was set, and XOR it again if the
    data bit is set (init 0xFFFFFFFF, no final XOR)."""
    register = 0xFFFFFFFF
    for word in words:
        for bit in range(31, -1, -1):
            top = register & 0x80000000
            register = (register << 1) & 0xFFFFFFFF
            if top:
                register ^= 0x04C11DB7
            if (word >> bit) & 1:
                register ^= 0x04C11DB7
    return register


def test_crc_matches_the_catalogue_and_the_algorithms_description():
    assert crc.crc32_mpeg2(b"123456789") == 0x0376E6E7  # CRC-32/MPEG-2's check value (the CRC catalogue)
    for seed in range(3):
        words = np.random.default_rng(seed).integers(0, 2**32, 203, dtype=np.uint64).astype(np.uint32)
        assert crc.crc32_words(words) == crc_from_description(int(w) for w in words)


def test_the_c_layouts_have_the_sdks_sizes_and_natural_alignment():
    assert (crc.LOW_CMD.itemsize, crc.LOW_STATE.itemsize) == (812, 1180)
    # after 4 uint8, 2+2 uint32 and a uint16 (22 bytes), the motor array starts at the next 4-byte boundary
    assert crc.LOW_CMD.fields["motor_cmd"][1] == 24 and crc.MOTOR_CMD.itemsize == 36
    assert crc.LOW_CMD.fields["crc"][1] == 808  # the last word, left out of its own checksum


def test_a_lowcmd_survives_serialisation_and_passes_the_crc():
    joints = JointMap(JOINTS, GO2)
    targets = np.array(DEFAULT) + np.random.default_rng(1).uniform(-0.3, 0.3, 12)
    command = low_cmd(joints.to_motors(targets), 30.0, 0.6)
    wire = command.serialize()
    assert wire[:2] == b"\x00\x01"  # the XCDR1 little-endian encapsulation (plain CDR)
    received = LowCmd_.deserialize(wire)
    flat = lambda m: crc.c_layout(m)  # noqa: E731  (every field, as the robot lays it out)
    assert flat(received) == flat(command) and received.crc == command.crc == crc.crc(received)
    np.testing.assert_allclose([received.motor_cmd[m].q for m in range(12)], joints.to_motors(targets), atol=1e-6)
    assert [list(received.head), received.level_flag, received.motor_cmd[0].mode] == [[0xFE, 0xEF], 0xFF, 1]
    assert received.motor_cmd[12].mode == 0 and received.motor_cmd[5].kp == 30.0
    received.motor_cmd[3].q += 0.01
    assert crc.crc(received) != received.crc


def test_damping_has_no_stiffness():
    command = damping_cmd(5.0)
    assert all(c.kp == 0.0 and c.kd == 5.0 and c.tau == 0.0 for c in command.motor_cmd[:12])
    assert crc.crc(command) == command.crc


# ---- joints by name ---------------------------------------------------------------------------------
def test_the_joint_map_follows_the_names_whatever_the_export_order():
    order = list(JOINTS)
    random.Random(3).shuffle(order)
    joints = JointMap(order, GO2)
    values = np.arange(12.0)  # in the shuffled export order
    on_motors = joints.to_motors(values)
    for i, name in enumerate(order):
        assert on_motors[MOTOR_JOINTS.index(name)] == values[i]
    np.testing.assert_array_equal(joints.to_export(on_motors), values)
    state = LowState_(foot_force=[0, 30, 1, 40])  # FR FL RR RL, as the motors' legs
    for m in range(12):
        state.motor_state[m].q = float(m)
    robot = robot_state(state, joints, 2.0)
    assert [MOTOR_JOINTS[int(q)] for q in robot.joint_pos] == order
    assert robot.foot_contact.tolist() == [True, False, True, False]  # FL FR RL RR


@pytest.mark.parametrize("changes, message", [
    ({"joint_order": [j.replace("RR", "RX") for j in JOINTS]}, r"not the Go2's 12 \(missing \['RR_calf_joint'"),
    ({"default_joint_angles": [0.1, 0.8, 0.5] + DEFAULT[3:]}, r"outside the Go2's joint ranges at \['FL_calf_joint'\]"),
    ({"kp": -1.0}, "PD gains must be finite, kp > 0"),
    ({"kd": [0.6, 0.6]}, "kp and kd must be one number or 12"),
    ({"control_dt": 0.017}, r"control step 0.017 s is not a whole number of the Go2's state periods \(0.002 s\)"),
])
def test_an_export_that_does_not_fit_the_robot_is_refused(changes, message):
    with pytest.raises(ExportMismatch, match=message):
        check_export(export(**changes), GO2)
    assert check_export(export(), SIMULATED_GO2) is not None


# ---- safety -----------------------------------------------------------------------------------------
def test_targets_are_clamped_to_the_joint_ranges_and_the_torque_limits():
    joints = JointMap(JOINTS, GO2)
    low, high = GO2.joint_range[joints.motor].T
    limit = GO2.torque_limit[joints.motor]
    q, dq = np.array(DEFAULT), np.random.default_rng(2).uniform(-3, 3, 12)
    kp, kd = np.full(12, 30.0), np.full(12, 0.6)
    wild = q + np.random.default_rng(3).uniform(-4, 4, 12)
    clamped = clamp_targets(wild, q, dq, kp, kd, np.stack([low, high], 1), limit)
    torque = kp * (clamped - q) - kd * dq
    assert (clamped >= low - 1e-12).all() and (clamped <= high + 1e-12).all()
    assert (np.abs(torque) <= limit + 1e-9).all()
    gentle = q + 0.05
    np.testing.assert_array_equal(clamp_targets(gentle, q, np.zeros(12), kp, kd, np.stack([low, high], 1), limit),
                                  gentle)


def test_the_stand_up_moves_from_the_measured_pose_to_the_default_pose():
    start = np.zeros(12)
    stand = StandUp(start, np.array(DEFAULT), seconds=2.0, t0=10.0)
    np.testing.assert_array_equal(stand.targets(10.0), start)
    np.testing.assert_allclose(stand.targets(11.0), 0.5 * np.array(DEFAULT))
    assert not stand.done(11.9) and stand.done(12.0)
    np.testing.assert_array_equal(stand.targets(13.0), DEFAULT)
    assert StandUp(start, np.array(DEFAULT), 0.0, 0.0).done(0.0)


def test_the_watchdog_expires_after_its_deadline():
    dog = Watchdog(0.1, now=5.0)
    assert not dog.expired(5.09) and dog.expired(5.11)
    dog.feed(5.11)
    assert not dog.expired(5.2) and dog.remaining(5.2) == pytest.approx(0.01)


# ---- the student's frames ---------------------------------------------------------------------------
def frame(stamp: float, value: float, frame_id: int = 0) -> Frame:
    return Frame(stamp, frame_id, np.full((60, 106), value, dtype=np.float32))


def test_a_depth_frame_travels_as_a_message():
    sent = Frame(1.25, 7, np.random.default_rng(4).uniform(0, 4, (60, 106)).astype(np.float32))
    received = frame_from_message(type(frame_message(sent)).deserialize(frame_message(sent).serialize()))
    assert received.stamp_s == pytest.approx(1.25) and received.frame_id == 7
    np.testing.assert_array_equal(received.depth_m, sent.depth_m)
    assert frame_from_message(frame_message(sent), stamp_s=9.0).stamp_s == 9.0


def test_the_remote_frame_goes_with_the_onboard_frame_of_its_capture_or_b_t_is_zero():
    frames = StudentFrames(DEPTH)
    assert frames.select() is None  # no onboard frame yet
    frames.add(ego=[frame(0.0, 1.0)], exo=[frame(0.0, 2.0)])
    ego, exo, flag, fresh = frames.select()
    assert flag == 1.0 and fresh and exo.any() and ego.shape == (58, 87)
    assert frames.select()[3] is False  # the same frame again: not fresh
    frames.add(ego=[frame(0.1, 1.0)])  # the remote frame of 0.1 s never came: the stream is stale
    ego, exo, flag, fresh = frames.select()
    assert fresh and flag == 0.0 and not exo.any()
    frames.add(ego=[frame(0.2, 1.0)], exo=[frame(0.23, 2.5)])  # within half a frame period: the same capture
    assert frames.select()[2] == 1.0
    frames.add(ego=[frame(0.15, 9.0)])  # an older frame arriving late does not replace the newest
    assert frames.ego.stamp_s == 0.2


def test_the_controller_side_needs_neither_torch_nor_the_envs():
    """deploy.py included: its parser checks numbers with legged_gym.utils.number_flags, not cli's torch side."""
    code = ("import sys, legged_gym.scripts.deploy; "
            "print(sorted(m for m in sys.modules if m == 'torch' or m.startswith(('legged_gym.envs', 'warp'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
