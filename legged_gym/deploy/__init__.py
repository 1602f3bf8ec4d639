"""A deploy runtime for the exported policies: the export loaded and checked, observations from raw robot
state and joint targets from actions, written against the export's metadata. NumPy (and onnxruntime for
the networks) only: it imports nothing of the training env, the simulator or torch, as code on the robot
would not."""

from legged_gym.deploy.depth import DepthProcessor
from legged_gym.deploy.export import Export, load_export
from legged_gym.deploy.networks import ExportError, OnnxModule
from legged_gym.deploy.observations import ActionMapper, Command, Observer, RobotState, euler_xyz, heading_error
from legged_gym.deploy.student import StudentRuntime

__all__ = ["ActionMapper", "Command", "DepthProcessor", "Export", "ExportError", "Observer", "OnnxModule", "RobotState",
           "StudentRuntime", "euler_xyz", "heading_error", "load_export"]
