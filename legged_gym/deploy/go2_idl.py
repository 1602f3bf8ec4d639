"""The Go2's low-level DDS messages (Unitree SDK 2's `unitree_go` IDL) as Cyclone DDS types.

Field order, types and array sizes follow the IDL as unitree_sdk2_python ships it
(`unitree_sdk2py/idl/unitree_go/msg/dds_/_LowCmd_.py`, `_LowState_.py`, `_MotorCmd_.py`,
`_MotorState_.py`, `_IMUState_.py`, `_BmsCmd_.py`, `_BmsState_.py`; docs/deploy.md lists the lines),
so that the type names and the wire layout are those the robot's own DDS participants use. Written
here from that description; the SDK itself is not a dependency. `crc.py` holds the checksum.
"""

from dataclasses import dataclass, field

import cyclonedds.idl as idl
import cyclonedds.idl.annotations as annotate
import cyclonedds.idl.types as types

LOW_STATE_TOPIC = "rt/lowstate"
LOW_CMD_TOPIC = "rt/lowcmd"
NUM_MOTORS = 20  # motor slots in the messages; the Go2 uses the first 12
HEAD = (0xFE, 0xEF)  # LowCmd_.head of Unitree's Go2 examples
LEVEL_LOW = 0xFF  # level_flag: low-level control
MOTOR_SERVO = 0x01  # MotorCmd_.mode: the motor's PD servo (FOC) mode


def idl_message(cls):
    """A final struct with sequential member ids, as Cyclone DDS's IDL compiler declares one."""
    return dataclass(annotate.final(annotate.autoid("sequential")(cls)))


def _zeros(n: int):
    return field(default_factory=lambda: [0] * n)


@idl_message
class MotorCmd_(idl.IdlStruct, typename="unitree_go.msg.dds_.MotorCmd_"):
    """One motor's command: the driver applies tau + kp (q − q_meas) + kd (dq − dq_meas)."""

    mode: types.uint8 = 0
    q: types.float32 = 0.0
    dq: types.float32 = 0.0
    tau: types.float32 = 0.0
    kp: types.float32 = 0.0
    kd: types.float32 = 0.0
    reserve: types.array[types.uint32, 3] = _zeros(3)


@idl_message
class BmsCmd_(idl.IdlStruct, typename="unitree_go.msg.dds_.BmsCmd_"):
    off: types.uint8 = 0
    reserve: types.array[types.uint8, 3] = _zeros(3)


@idl_message
class LowCmd_(idl.IdlStruct, typename="unitree_go.msg.dds_.LowCmd_"):
    head: types.array[types.uint8, 2] = _zeros(2)
    level_flag: types.uint8 = 0
    frame_reserve: types.uint8 = 0
    sn: types.array[types.uint32, 2] = _zeros(2)
    version: types.array[types.uint32, 2] = _zeros(2)
    bandwidth: types.uint16 = 0
    motor_cmd: types.array[MotorCmd_, NUM_MOTORS] = field(default_factory=lambda: [MotorCmd_()
                                                                                  for _ in range(NUM_MOTORS)])
    bms_cmd: BmsCmd_ = field(default_factory=BmsCmd_)
    wireless_remote: types.array[types.uint8, 40] = _zeros(40)
    led: types.array[types.uint8, 12] = _zeros(12)
    fan: types.array[types.uint8, 2] = _zeros(2)
    gpio: types.uint8 = 0
    reserve: types.uint32 = 0
    crc: types.uint32 = 0


@idl_message
class IMUState_(idl.IdlStruct, typename="unitree_go.msg.dds_.IMUState_"):
    quaternion: types.array[types.float32, 4] = _zeros(4)  # w, x, y, z
    gyroscope: types.array[types.float32, 3] = _zeros(3)  # rad/s, body frame
    accelerometer: types.array[types.float32, 3] = _zeros(3)
    rpy: types.array[types.float32, 3] = _zeros(3)
    temperature: types.uint8 = 0


@idl_message
class MotorState_(idl.IdlStruct, typename="unitree_go.msg.dds_.MotorState_"):
    mode: types.uint8 = 0
    q: types.float32 = 0.0
    dq: types.float32 = 0.0
    ddq: types.float32 = 0.0
    tau_est: types.float32 = 0.0
    q_raw: types.float32 = 0.0
    dq_raw: types.float32 = 0.0
    ddq_raw: types.float32 = 0.0
    temperature: types.uint8 = 0
    lost: types.uint32 = 0
    reserve: types.array[types.uint32, 2] = _zeros(2)


@idl_message
class BmsState_(idl.IdlStruct, typename="unitree_go.msg.dds_.BmsState_"):
    version_high: types.uint8 = 0
    version_low: types.uint8 = 0
    status: types.uint8 = 0
    soc: types.uint8 = 0
    current: types.int32 = 0
    cycle: types.uint16 = 0
    bq_ntc: types.array[types.uint8, 2] = _zeros(2)
    mcu_ntc: types.array[types.uint8, 2] = _zeros(2)
    cell_vol: types.array[types.uint16, 15] = _zeros(15)


@idl_message
class LowState_(idl.IdlStruct, typename="unitree_go.msg.dds_.LowState_"):
    head: types.array[types.uint8, 2] = _zeros(2)
    level_flag: types.uint8 = 0
    frame_reserve: types.uint8 = 0
    sn: types.array[types.uint32, 2] = _zeros(2)
    version: types.array[types.uint32, 2] = _zeros(2)
    bandwidth: types.uint16 = 0
    imu_state: IMUState_ = field(default_factory=IMUState_)
    motor_state: types.array[MotorState_, NUM_MOTORS] = field(default_factory=lambda: [MotorState_()
                                                                                      for _ in range(NUM_MOTORS)])
    bms_state: BmsState_ = field(default_factory=BmsState_)
    foot_force: types.array[types.int16, 4] = _zeros(4)
    foot_force_est: types.array[types.int16, 4] = _zeros(4)
    tick: types.uint32 = 0
    wireless_remote: types.array[types.uint8, 40] = _zeros(40)
    bit_flag: types.uint8 = 0
    adc_reel: types.float32 = 0.0
    temperature_ntc1: types.uint8 = 0
    temperature_ntc2: types.uint8 = 0
    power_v: types.float32 = 0.0
    power_a: types.float32 = 0.0
    fan_frequency: types.array[types.uint16, 4] = _zeros(4)
    reserve: types.uint32 = 0
    crc: types.uint32 = 0
