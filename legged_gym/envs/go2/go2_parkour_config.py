"""The Go2 scandot teacher task (phase 1)."""

from legged_gym.envs.base.legged_robot_config import LeggedRobotCfg, LeggedRobotCfgPPO


class Go2ParkourCfg(LeggedRobotCfg):
    pass


class Go2ParkourCfgPPO(LeggedRobotCfgPPO):
    class runner(LeggedRobotCfgPPO.runner):
        experiment_name = "go2_parkour_teacher"
