"""rsl-rl 5.5.1 extensions for Extreme Parkour: teacher (PPO + ROA) and multi-view student (DAgger), export."""

from .algorithms import DAgger, PPOROA, dagger_loss, latent_distance, priv_reg_coef, storage_bytes_per_env
from .export import export_teacher
from .export_student import export_student
from .modules import (
    ExportedStudent,
    ExportedStudentActor,
    ExportedStudentEncoder,
    ExportedTeacher,
    MultiViewDepthEncoder,
    MultiViewStudent,
    ParkourTeacher,
    StateHistoryEncoder,
)
from .runners import StudentRunner, TeacherRunner

__all__ = [
    "DAgger",
    "PPOROA",
    "ExportedStudent",
    "ExportedStudentActor",
    "ExportedStudentEncoder",
    "ExportedTeacher",
    "MultiViewDepthEncoder",
    "MultiViewStudent",
    "ParkourTeacher",
    "StateHistoryEncoder",
    "StudentRunner",
    "TeacherRunner",
    "dagger_loss",
    "export_student",
    "export_teacher",
    "latent_distance",
    "priv_reg_coef",
    "storage_bytes_per_env",
]
