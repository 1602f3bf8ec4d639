"""Result tables (being split by table kind: everything is in comparison.py for now)."""

from legged_gym.eval.tables.comparison import *  # noqa: F401, F403
