"""Registers the tasks (importing this module fills `task_registry`)."""

from legged_gym.envs.base.legged_robot import LeggedRobot
from legged_gym.envs.go2.go2_parkour_config import Go2ParkourCfg, Go2ParkourCfgPPO
from legged_gym.utils.task_registry import task_registry

task_registry.register("go2_parkour_teacher", LeggedRobot, Go2ParkourCfg(), Go2ParkourCfgPPO())
