"""Evaluation: per-episode recording (`episodes`), the paper's metrics (`metrics`), result tables
(`tables`) and figures (`plots`, imported on its own: it loads matplotlib and TensorBoard)."""

from legged_gym.eval.episodes import EpisodeRecorder, EpisodeSet
from legged_gym.eval.metrics import summarize
from legged_gym.eval.tables import write_comparison, write_rs_grid

__all__ = ["EpisodeRecorder", "EpisodeSet", "summarize", "write_comparison", "write_rs_grid"]
