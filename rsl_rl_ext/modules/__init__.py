"""Network modules: the scandot teacher and the multi-view depth student."""

from .depth_encoder import MultiViewDepthEncoder
from .student import MultiViewStudent
from .student_export import ExportedStudent, ExportedStudentActor, ExportedStudentEncoder
from .teacher import ExportedTeacher, ParkourTeacher, StateHistoryEncoder

__all__ = [
    "ExportedStudent",
    "ExportedStudentActor",
    "ExportedStudentEncoder",
    "ExportedTeacher",
    "MultiViewDepthEncoder",
    "MultiViewStudent",
    "ParkourTeacher",
    "StateHistoryEncoder",
]
