"""Network modules: the scandot teacher and the multi-view depth student."""

from .student import DeployStudent, DeployStudentActor, DeployStudentEncoder, MultiViewDepthEncoder, MultiViewStudent
from .teacher import DeployTeacher, ParkourTeacher, StateHistoryEncoder

__all__ = [
    "DeployStudent",
    "DeployStudentActor",
    "DeployStudentEncoder",
    "DeployTeacher",
    "MultiViewDepthEncoder",
    "MultiViewStudent",
    "ParkourTeacher",
    "StateHistoryEncoder",
]
