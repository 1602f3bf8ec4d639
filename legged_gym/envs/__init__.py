"""Registers the tasks (importing this module fills `task_registry`)."""

from legged_gym.envs.base.legged_robot import LeggedRobot
from legged_gym.envs.base.legged_robot_config import Go2ParkourCfg, Go2ParkourCfgPPO
from legged_gym.utils.task_registry import task_registry

task_registry.register("go2_parkour_teacher", LeggedRobot, Go2ParkourCfg(), Go2ParkourCfgPPO())

from legged_gym.envs.go2.go2_multiview_config import variant  # noqa: E402
from legged_gym.envs.go2.multiview import MultiViewParkour  # noqa: E402

for _name, _cameras, _dropout in (
    ("go2_multiview", "both", True),  # combined vision trained with remote dropout (the paper's model)
    ("go2_multiview_nord", "both", False),
    ("go2_multiview_ego", "ego", False),  # onboard-only baseline
    ("go2_multiview_exo", "exo", False),
    ("go2_multiview_exo_rd", "exo", True),
):
    task_registry.register(_name, MultiViewParkour, *variant(_cameras, _dropout))
