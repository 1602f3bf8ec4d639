"""rsl-rl 5.5.1 extensions for the Extreme-Parkour teacher: model, PPO+ROA algorithm, runner, export."""

from .algorithms import PPOROA, latent_distance, priv_reg_coef
from .export import export_teacher
from .modules import DeployTeacher, ParkourTeacher, StateHistoryEncoder
from .runners import TeacherRunner

__all__ = [
    "PPOROA",
    "DeployTeacher",
    "ParkourTeacher",
    "StateHistoryEncoder",
    "TeacherRunner",
    "export_teacher",
    "latent_distance",
    "priv_reg_coef",
]
