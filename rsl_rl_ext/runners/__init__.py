"""Runners of the teacher."""

from .teacher_runner import TeacherRunner

__all__ = ["TeacherRunner"]
