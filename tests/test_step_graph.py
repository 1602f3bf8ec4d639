"""The post-physics step is graph-safe (checked on the CPU); the slot bookkeeping of GraphedStep.

A CUDA graph replays kernels, not Python: the step may rebind tensor attributes (GraphedStep gives
each a fixed home) but must not change plain Python state, and its rebindings must not depend on
anything but its key. benchmarks/check_env_graph.py compares replay and eager step on a GPU.
"""

import pytest
import torch

import legged_gym.envs  # noqa: F401
from legged_gym.utils.step_graph import StateSlots, adopt, rebound
from legged_gym.utils.task_registry import task_registry


def _env(task):
    env_cfg, _ = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 3
    env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 5
    env, _ = task_registry.make_env(task, env_cfg, device="cpu")
    return env


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_post_physics_step_changes_no_python_state_and_rebinds_by_key_alone(task):
    env = _env(task)
    slots = StateSlots(env)
    holders = slots.ids()
    moved = {}
    for k in range(12):
        env.sim.step()
        env.common_step_counter += 1
        push = k % 4 == 1
        plain, before = slots.plain_values(), slots.tensors()
        env._post_physics_step(push)
        after = slots.tensors()
        assert slots.plain_values() == plain
        assert StateSlots(env).ids() == holders  # the same objects: a captured graph stays valid
        assert all(after[s].shape == before[s].shape and after[s].dtype == before[s].dtype
                   for s in before.keys() & after.keys())
        # every call of a key rebinds the same attributes, from the first step on
        assert rebound(before, after) == moved.setdefault(push, rebound(before, after))
    names = {slots.name(s) for s in moved[False]}
    assert {"MultiViewParkour.obs_buf" if task == "go2_multiview" else "LeggedRobot.obs_buf"} <= names
    assert "DomainRandomizer.friction" in names  # holders below the env are walked too


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_observations_share_no_memory_with_the_env_state(task):
    """rsl-rl stores the observation an action was taken on after the next step; the graphed step
    writes its state in place, so a returned observation must be a copy, not a view of that state."""
    env = _env(task)
    obs = env.step(torch.zeros(3, 12))[0]
    state = {t.untyped_storage().data_ptr() for t in StateSlots(env).tensors().values()}
    shared = [k for k, v in obs.items() if v.untyped_storage().data_ptr() in state]
    assert not shared


def test_the_step_graph_walks_only_env_state():
    env = _env("go2_parkour_teacher")
    env.step(torch.zeros(3, 12))
    holders = {type(h).__name__ for h in StateSlots(env).holders}
    assert {"LeggedRobot", "Go2Scene", "WarpSim", "DomainRandomizer", "TerrainLayout", "ScandotSensor"} <= holders
    assert "GraphedStep" not in holders and "Generator" not in holders


class _Holder:
    def __init__(self):
        self.x = torch.zeros(3)
        self.table = {"y": torch.ones(2)}
        self.count = 0


def test_adopt_copies_outside_rebindings_into_the_graphs_tensors():
    h = _Holder()
    slots = StateSlots(h)
    bound = slots.tensors()
    home_x, home_y = h.x, h.table["y"]
    h.x = torch.arange(3.0)  # e.g. env.reset() or the runner's random episode lengths
    h.table["y"] = home_y[:]  # a fresh view of the same memory: rebound, nothing to copy
    assert rebound(bound, slots.tensors()) == {(id(h), "x")}
    adopt(slots, bound)
    assert h.x is home_x and torch.equal(home_x, torch.arange(3.0))
    assert h.table["y"] is home_y
    h.x = torch.zeros(4)
    with pytest.raises(RuntimeError, match=r"_Holder.x was rebound outside the graphed step"):
        adopt(slots, bound)
