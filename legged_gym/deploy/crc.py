"""The checksum of the Go2's LowCmd_ and LowState_: CRC-32 over the message's C memory layout.

The robot checks `crc` over the message as its C struct lies in memory (little-endian, natural
alignment): the struct is read as 32-bit words, all but the last (the crc field itself), and fed
most significant bit first to a CRC with polynomial 0x04C11DB7, initial value 0xFFFFFFFF, no
reflection and no final XOR (unitree_sdk2 `example/go2/go2_low_level.cpp`, `crc32_core`, and
`unitree_sdk2py/utils/crc.py`; docs/deploy.md has the lines). Fed word by word that way, it is the
byte-wise CRC-32/MPEG-2 of each word's bytes in big-endian order, which is computed here from zlib's
CRC-32 (tests/test_robot_interface.py checks it against the catalogue and the bit-by-bit description).

The C layouts are NumPy structured dtypes with C alignment (`align=True`), built from the IDL types of
go2_idl.py; their sizes, 812 and 1180 bytes, are those the SDK states.
"""

import zlib

import numpy as np

from legged_gym.deploy.go2_idl import NUM_MOTORS, LowCmd_, LowState_

POLYNOMIAL = 0x04C11DB7  # the generator of CRC-32/MPEG-2 (and of zlib's reflected CRC-32)
REFLECT_BYTE = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_mpeg2(data: bytes) -> int:
    """CRC-32/MPEG-2 (poly 0x04C11DB7, init 0xFFFFFFFF, not reflected, no final XOR) of `data`, from zlib's
    CRC-32, the same polynomial reflected: reflect each input byte and the result (that is CRC-32/BZIP2,
    init and final XOR 0xFFFFFFFF), then undo the final XOR."""
    reflected = zlib.crc32(bytes(data).translate(REFLECT_BYTE))
    return int(f"{reflected:032b}"[::-1], 2) ^ 0xFFFFFFFF


def crc32_words(words: np.ndarray) -> int:
    """Unitree's crc32_core over 32-bit words, each fed most significant bit first."""
    return crc32_mpeg2(np.asarray(words, dtype=np.uint32).astype(">u4").tobytes())


def _struct(fields) -> np.dtype:
    return np.dtype(fields, align=True)


MOTOR_CMD = _struct([("mode", "u1"), ("q", "<f4"), ("dq", "<f4"), ("tau", "<f4"), ("kp", "<f4"), ("kd", "<f4"),
                     ("reserve", "<u4", 3)])
BMS_CMD = _struct([("off", "u1"), ("reserve", "u1", 3)])
LOW_CMD = _struct([("head", "u1", 2), ("level_flag", "u1"), ("frame_reserve", "u1"), ("sn", "<u4", 2),
                   ("version", "<u4", 2), ("bandwidth", "<u2"), ("motor_cmd", MOTOR_CMD, NUM_MOTORS),
                   ("bms_cmd", BMS_CMD), ("wireless_remote", "u1", 40), ("led", "u1", 12), ("fan", "u1", 2),
                   ("gpio", "u1"), ("reserve", "<u4"), ("crc", "<u4")])
IMU_STATE = _struct([("quaternion", "<f4", 4), ("gyroscope", "<f4", 3), ("accelerometer", "<f4", 3),
                     ("rpy", "<f4", 3), ("temperature", "u1")])
MOTOR_STATE = _struct([("mode", "u1"), ("q", "<f4"), ("dq", "<f4"), ("ddq", "<f4"), ("tau_est", "<f4"),
                       ("q_raw", "<f4"), ("dq_raw", "<f4"), ("ddq_raw", "<f4"), ("temperature", "u1"),
                       ("lost", "<u4"), ("reserve", "<u4", 2)])
BMS_STATE = _struct([("version_high", "u1"), ("version_low", "u1"), ("status", "u1"), ("soc", "u1"),
                     ("current", "<i4"), ("cycle", "<u2"), ("bq_ntc", "u1", 2), ("mcu_ntc", "u1", 2),
                     ("cell_vol", "<u2", 15)])
LOW_STATE = _struct([("head", "u1", 2), ("level_flag", "u1"), ("frame_reserve", "u1"), ("sn", "<u4", 2),
                     ("version", "<u4", 2), ("bandwidth", "<u2"), ("imu_state", IMU_STATE),
                     ("motor_state", MOTOR_STATE, NUM_MOTORS), ("bms_state", BMS_STATE), ("foot_force", "<i2", 4),
                     ("foot_force_est", "<i2", 4), ("tick", "<u4"), ("wireless_remote", "u1", 40),
                     ("bit_flag", "u1"), ("adc_reel", "<f4"), ("temperature_ntc1", "u1"),
                     ("temperature_ntc2", "u1"), ("power_v", "<f4"), ("power_a", "<f4"),
                     ("fan_frequency", "<u2", 4), ("reserve", "<u4"), ("crc", "<u4")])


def _value(value):
    return np.frombuffer(value, np.uint8) if isinstance(value, bytes) else value  # uint8 arrays read back as bytes


def _fill(record, message):
    """Copy an IDL message (nested dataclasses, lists, bytes) into a structured NumPy record."""
    for name in record.dtype.names:
        value, kind = getattr(message, name), record.dtype[name]
        if kind.names is not None:  # a nested struct
            _fill(record[name], value)
        elif kind.subdtype is not None and kind.subdtype[0].names is not None:  # an array of flat structs
            for field_name in kind.subdtype[0].names:
                record[name][field_name] = [_value(getattr(item, field_name)) for item in value]
        else:
            record[name] = _value(value)


def c_layout(message) -> bytes:
    """The message's bytes as its C struct lies in memory on the robot."""
    dtype = {LowCmd_: LOW_CMD, LowState_: LOW_STATE}[type(message)]
    record = np.zeros((), dtype=dtype)
    _fill(record, message)
    return record.tobytes()


def crc(message) -> int:
    """The `crc` the robot expects in a LowCmd_ or LowState_ (whatever its crc field holds now)."""
    words = np.frombuffer(c_layout(message), dtype="<u4")
    return crc32_words(words[:-1])
