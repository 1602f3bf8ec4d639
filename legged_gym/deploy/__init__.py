"""A deploy runtime for the exported policies: observations from raw robot state and joint targets
from actions, written against the export's metadata. NumPy only: it imports nothing of the training
env, the simulator or torch, as code on the robot would not."""

from legged_gym.deploy.depth import DepthProcessor
from legged_gym.deploy.observations import ActionMapper, Command, Observer, RobotState, euler_xyz, heading_error
from legged_gym.deploy.student import StudentRuntime

__all__ = ["ActionMapper", "Command", "DepthProcessor", "Observer", "RobotState", "StudentRuntime", "euler_xyz",
           "heading_error"]
