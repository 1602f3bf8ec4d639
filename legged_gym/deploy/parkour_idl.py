"""This project's own DDS messages beside the Go2's: the depth streams and the teacher's extra inputs.

Not Unitree types: a camera publishes `DepthFrame_` on its own topic (the onboard camera from the
simulated Go2, the drone's camera from the drone or the simulated Go2), and whatever localises the
robot and maps the terrain publishes `TeacherInputs_` for the scandot teacher, which no robot sensor
gives. Stamps are capture times on the robot's clock (see controller.py), in nanoseconds.
"""

from dataclasses import field

import cyclonedds.idl as idl
import cyclonedds.idl.types as types

from legged_gym.deploy.go2_idl import idl_message

EGO_DEPTH_TOPIC = "rt/parkour/ego_depth"
EXO_DEPTH_TOPIC = "rt/parkour/exo_depth"
TEACHER_INPUTS_TOPIC = "rt/parkour/teacher_inputs"


@idl_message
class DepthFrame_(idl.IdlStruct, typename="multiview_parkour.msg.dds_.DepthFrame_"):
    """One depth image: planar (camera-z) metres, row-major from the top-left pixel; 0 is no return."""

    stamp_ns: types.uint64 = 0  # capture time
    frame_id: types.uint32 = 0  # counts the camera's frames
    width: types.uint16 = 0
    height: types.uint16 = 0
    depth_m: types.sequence[types.float32] = field(default_factory=list)


@idl_message
class TeacherInputs_(idl.IdlStruct, typename="multiview_parkour.msg.dds_.TeacherInputs_"):
    """The scandot teacher's inputs beyond proprioception, in the export's scan-point order."""

    stamp_ns: types.uint64 = 0
    delta_yaw: types.float64 = 0.0  # rad, heading error to the current waypoint
    delta_next_yaw: types.float64 = 0.0  # rad, to the one after
    base_height_m: types.float64 = 0.0  # base z in the map's frame
    terrain_height_m: types.sequence[types.float64] = field(default_factory=list)  # z under each scan point
