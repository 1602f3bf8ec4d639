"""The sim-to-sim world (being split: everything is in course.py for now)."""

from legged_gym.eval.sim2sim_world.course import *  # noqa: F401, F403
