"""Network modules of the teacher."""

from .teacher import DeployTeacher, ParkourTeacher, StateHistoryEncoder

__all__ = ["DeployTeacher", "ParkourTeacher", "StateHistoryEncoder"]
