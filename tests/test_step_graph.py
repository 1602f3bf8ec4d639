"""The post-physics step is graph-safe, and in-place state gives the eager results (on the CPU).

A CUDA graph replays kernels, not Python: the step may rebind tensor attributes (GraphedStep gives
each a fixed home) but must not change plain Python state, and its rebindings must not depend on
anything but its key. `GraphedStep(capture=False)` runs the step with the graph's state handling
(homes written in place), so the env and rsl-rl's use of it are checked here against what a replay
computes; benchmarks/check_env_graph.py compares a real replay with the eager step on a GPU.
"""

import pytest
import torch

import legged_gym.envs  # noqa: F401
from legged_gym.utils.step_graph import GraphedStep, StateSlots, adopt, rebound
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import make_runner


def _env(task):
    env_cfg, _ = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 3
    env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 5
    env, _ = task_registry.make_env(task, env_cfg, device="cpu")
    return env


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_post_physics_step_changes_no_python_state_and_rebinds_by_key_alone(task):
    env = _env(task)
    slots = StateSlots(env.state_holders())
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
        assert StateSlots(env.state_holders()).ids() == holders  # the same objects: a captured graph stays valid
        assert all(after[s].shape == before[s].shape and after[s].dtype == before[s].dtype
                   for s in before.keys() & after.keys())
        # every call of a key rebinds the same attributes, from the first step on
        assert rebound(before, after) == moved.setdefault(push, rebound(before, after))
    names = {slots.name(s) for s in moved[False]}
    assert {"MultiViewParkour.obs_buf" if task == "go2_multiview" else "LeggedRobot.obs_buf"} <= names
    assert "DomainRandomizer.friction" in names  # holders below the env are listed too


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_observations_share_no_memory_with_the_env_state(task):
    """rsl-rl stores the observation an action was taken on after the next step; the graphed step
    writes its state in place, so a returned observation must be a copy, not a view of that state."""
    env = _env(task)
    obs = env.step(torch.zeros(3, 12))[0]
    state = {t.untyped_storage().data_ptr() for t in StateSlots(env.state_holders()).tensors().values()}
    shared = [k for k, v in obs.items() if v.untyped_storage().data_ptr() in state]
    assert not shared


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_the_env_lists_every_holder_of_its_state(task):
    env = _env(task)
    env.step(torch.zeros(3, 12))
    slots = StateSlots(env.state_holders())
    slots.check_closed()  # no attribute of a holder holds tensors unlisted
    holders = {type(h).__name__ for h in slots.holders}
    assert {"LeggedRobot" if task == "go2_parkour_teacher" else "MultiViewParkour", "Go2Scene", "WarpSim",
            "DomainRandomizer", "TerrainLayout", "ScandotSensor"} <= holders
    env.scene.extra = _Holder()  # state added where the env does not list it
    with pytest.raises(RuntimeError, match=r"Go2Scene.extra \(_Holder\) holds state tensors but is not one of"):
        StateSlots(env.state_holders()).check_closed()


def test_a_replaced_holder_restarts_from_eager_and_an_unlisted_one_raises():
    h = _Holder()
    holders = [h, h.table]
    graphed = GraphedStep(lambda: setattr(h, "x", h.x + 1), lambda: holders, "cpu", capture=False)
    graphed()
    graphed()
    assert graphed.homes
    holders[1] = h.table = {"y": torch.ones(2)}  # swapped, and listed: the bookkeeping starts over
    graphed()
    assert not graphed.homes and torch.equal(h.x, torch.full((3,), 3.0))
    h.extra = _Holder()
    holders.append({})  # a changed list is checked again
    with pytest.raises(RuntimeError, match=r"_Holder.extra \(_Holder\) holds state tensors"):
        graphed()


class _Holder:
    def __init__(self):
        self.x = torch.zeros(3)
        self.table = {"y": torch.ones(2)}
        self.count = 0


def test_adopt_copies_outside_rebindings_into_the_graphs_tensors():
    h = _Holder()
    slots = StateSlots([h, h.table])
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


def _homed(env):
    """The env with its post-physics step run under the graph's state handling (homes written in
    place, outside bindings adopted), eagerly: what a CUDA-graph replay computes."""
    env._post_physics = GraphedStep(env._post_physics_step, env.state_holders, "cpu", [env.gen], capture=False)
    return env


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_in_place_state_gives_the_eager_rollout(task):
    plain, homed = _env(task), _homed(_env(task))
    for env in (plain, homed):
        env.push_interval = 5  # both code paths (push / none) within the rollout
    gen = torch.Generator().manual_seed(0)
    resets = 0
    for k in range(80):
        actions = 3.0 * torch.randn(3, 12, generator=gen)  # falls, so resets happen
        (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = plain.step(actions), homed.step(actions)
        for name in obs_a.keys():
            assert torch.equal(obs_a[name], obs_b[name]), (k, name)
        assert torch.equal(rew_a, rew_b) and torch.equal(done_a, done_b)
        resets += int(done_a.sum())
    assert resets > 0 and len(homed._post_physics.homes) > 20


def test_compiled_phases_give_the_eager_rollout_to_float32_rounding():
    """sim.compile_env_step (issue 44): torch.compile fuses the phases that draw no random numbers; under the
    graph's state handling the rollout is the plain one to rounding, resets included."""
    from legged_gym.envs.base.legged_robot import COMPILED_PHASES

    env_cfg, _ = task_registry.get_cfgs("go2_parkour_teacher")
    env_cfg.env.num_envs = 3
    env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 5
    env_cfg.sim.compile_env_step = True
    compiled, plain = _homed(task_registry.make_env("go2_parkour_teacher", env_cfg, device="cpu")[0]), _env(
        "go2_parkour_teacher")
    assert all(name in vars(compiled) and name not in vars(plain) for name in COMPILED_PHASES)
    gen = torch.Generator().manual_seed(0)
    resets = 0
    for k in range(40):
        actions = 3.0 * torch.randn(3, 12, generator=gen)
        (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = plain.step(actions), compiled.step(actions)
        torch.testing.assert_close(obs_b["policy"], obs_a["policy"], rtol=1e-5, atol=1e-5,
                                   msg=lambda m, k=k: f"step {k}: {m}")
        torch.testing.assert_close(rew_b, rew_a, rtol=1e-5, atol=1e-6)
        assert torch.equal(done_a, done_b), k
        resets += int(done_a.sum())
    assert resets > 0


def test_rsl_rl_stores_the_observation_each_action_was_taken_on(tmp_path):
    """PPO stores (o_t, a_t) after the step that produced o_{t+1}: with state written in place, the
    env must hand out observations that the next step does not overwrite. Two logged iterations:
    rsl-rl's logger edits the episode dict it is handed, which must not reach the env's state."""
    stored = []
    for name, env in (("plain", _env("go2_parkour_teacher")), ("homed", _homed(_env("go2_parkour_teacher")))):
        _, train_cfg = task_registry.get_cfgs("go2_parkour_teacher")
        train_cfg.runner.num_steps_per_env = 6
        torch.manual_seed(0)  # the same initial weights and action noise for both
        runner = make_runner(env, train_cfg, str(tmp_path / name), "cpu")
        alg, update = runner.alg, runner.alg.update
        alg.update = lambda alg=alg, update=update: (stored.append(alg.storage.observations["policy"].clone()),
                                                     update())[1]
        runner.learn(2)
    plain, homed = stored[:2], stored[2:]
    assert not torch.equal(plain[0][0], plain[0][1])
    torch.testing.assert_close(homed, plain, rtol=0, atol=0)


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_a_step_outside_inference_mode_after_steps_inside_it(task):
    """rsl-rl collects under inference mode; evaluation and play may step without it afterwards."""
    env = _homed(_env(task))
    with torch.inference_mode():
        for _ in range(7):
            env.step(torch.zeros(3, 12))
    for _ in range(6):
        env.step(torch.zeros(3, 12))
    assert torch.isfinite(env.get_observations()["policy"]).all()


def test_keys_that_rebind_different_attributes_are_refused():
    """A graph reads an attribute it does not rebind where it is; if another key's step rebinds it,
    that graph would go stale, so GraphedStep refuses the second key."""
    h = _Holder()

    def step(push: bool):
        h.x = h.x + 1
        if push:
            h.table["y"] = h.table["y"] * 2

    graphed = GraphedStep(step, lambda: [h, h.table], "cpu", capture=False)
    graphed(False)
    graphed(False)
    graphed(True)  # the key's first call runs eagerly
    with pytest.raises(RuntimeError, match=r"rebinds \['dict.y'\], which another captured key's step only reads"):
        graphed(True)
