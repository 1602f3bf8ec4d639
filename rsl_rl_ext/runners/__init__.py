"""Runners: the teacher's on-policy runner, the student's distillation runner."""

from .student_runner import StudentRunner
from .teacher_runner import TeacherRunner

__all__ = ["StudentRunner", "TeacherRunner"]
