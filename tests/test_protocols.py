"""The evaluation protocols against their specification, docs/protocols.md: every setting of every
protocol's table, applied over the runs of a student with both cameras, one with one camera (trained
under the paper's laws) and the shipped teacher; and the tile layouts of the two that follow the
released code, built."""

import ast
import dataclasses
import os
import re

import pytest
import torch

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.eval.protocols import PROTOCOLS, get_protocol
from legged_gym.runs import Condition, Evaluation, RunSpec, compose
from legged_gym.utils.task_registry import task_registry
from terrain import TerrainType, task_terrain_cfg

# A run of each kind as the tables' "trained" values describe it: the students as their tasks train under the
# paper's laws (the registered configs; the shipped students are released-law models), the shipped teacher.
MODEL_KINDS = {"both": RunSpec(task="go2_multiview_nord"), "one": RunSpec(task="go2_multiview_exo"),
               "none": RunSpec(checkpoint=os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_parkour_teacher"))}
CAMERA_SETTINGS = ("depth_latency_steps", "ego_pitch_deg", "exo_angles_deg", "exo_pose_table", "exo_pose_grid",
                   "dropout_law", "sphere_law")
ROW = re.compile(r"^\| (\w+) \| `(.+?)` \|")


def documented(protocol: str) -> dict:
    """setting → value of the protocol's table in docs/protocols.md (the backticked literal)."""
    with open(os.path.join(LEGGED_GYM_ROOT_DIR, "docs", "protocols.md")) as f:
        text = f.read()
    section = text.split(f"## `{protocol}`\n", 1)[1].split("\n## ", 1)[0]
    return {m.group(1): ast.literal_eval(m.group(2)) for m in map(ROW.match, section.splitlines()) if m}


def built(protocol: str, run: RunSpec) -> dict:
    """The same settings, read off the env config the protocol builds for a run."""
    proto = get_protocol(protocol)
    env_cfg, _, _ = compose(dataclasses.replace(run, variant=Evaluation(proto)))
    t, dr = task_terrain_cfg(env_cfg.terrain, env_cfg.seed), env_cfg.domain_rand
    out = {
        "env_count": env_cfg.env.num_envs, "steps": proto.steps, "seed": env_cfg.seed,
        "episode_length_s": env_cfg.env.episode_length_s, "command_resampling_s": env_cfg.commands.resampling_time,
        "grid": (t.num_rows, t.num_cols),
        "tile_types": t.proportions, "type_assignment": "per column" if t.type_by_column else "per tile",
        "env_assignment": env_cfg.terrain.env_assignment.replace("_", " "), "difficulty": tuple(t.difficulty_range),
        "raster_m": t.horizontal_scale, "obstacle_band_m": tuple(t.y_range),
        "friction": tuple(dr.friction_range) if dr.randomize_friction else None, "friction_law": dr.friction_law,
        "added_mass_kg": tuple(dr.added_mass_range) if dr.randomize_base_mass else None,
        "com_offset_m": tuple(dr.com_displacement_range) if dr.randomize_base_com else None,
        "motor_strength": tuple(dr.motor_strength_range) if dr.randomize_motor else None,
        "randomization_draw": dr.resample,
        "push": {"interval_s": dr.push_interval_s, "max_m_s": dr.max_push_vel_xy, "mode": dr.push_mode}
        if dr.push_robots else None,
        "observation_noise": "none" if not hasattr(env_cfg, "noise") else "on",
        "action_delay_steps": env_cfg.control.action_delay,
    }
    depth = getattr(env_cfg, "depth", None)
    if depth is not None:
        exo = env_cfg.exo_camera
        out.update(depth_latency_steps=depth.latency_steps, ego_pitch_deg=tuple(env_cfg.ego_camera.pitch_range_deg),
                   exo_angles_deg=exo.angle_range_deg[0], exo_pose_table=exo.resample,
                   dropout_law=env_cfg.remote_dropout.law, sphere_law=exo.sphere_law,
                   exo_pose_grid=compose(dataclasses.replace(run, variant=Evaluation(proto, (Condition("off", 0.1),))))[
                       0].exo_camera.resample)
    return out


@pytest.mark.parametrize("protocol", sorted(PROTOCOLS))
@pytest.mark.parametrize("kind", sorted(MODEL_KINDS))
def test_protocol_builds_what_its_table_says(protocol, kind):
    table, actual = documented(protocol), built(protocol, MODEL_KINDS[kind])
    expected_keys = set(table) - (set(CAMERA_SETTINGS) if kind == "none" else set())
    assert set(actual) == expected_keys, "a setting is in the table but not checked, or the reverse"
    for setting in sorted(expected_keys):
        value = table[setting]
        if isinstance(value, dict) and set(value) <= set(MODEL_KINDS):
            value = value[kind]
        assert actual[setting] == value, f"{protocol} / {kind}: {setting}"


def _evaluated(task: str, protocol: str, num_envs: int, seed: int, run: int = 0):
    """The env config an evaluation of `task`'s registered configs builds under `protocol`."""
    evaluation = Evaluation(PROTOCOLS[protocol], num_envs=num_envs, seed=seed, run=run)
    return compose(RunSpec(task=task, variant=evaluation))[0]


def test_reference_terrain_and_envs_go_by_column():
    """The released evaluation's layout: tile types by column (5 parkour, 4 hurdle, 1 flat, 4 step,
    4 gap, 2 demo of 20), envs in column ⌊i·20/N⌋ on a drawn row, pushes that set the velocity."""
    env_cfg = _evaluated("go2_multiview_ego", "reference", 40, 3)
    env, _ = task_registry.make_env("go2_multiview_ego", env_cfg, device="cpu")
    types = env.scene.tile_types.view(10, 20)
    assert (types == types[0]).all(), "every row repeats the column types"
    names = [int(v) for v in types[0]]
    counts = {n: names.count(n) for n in set(names)}
    assert sorted(counts.values()) == [1, 2, 4, 4, 4, 5]
    torch.testing.assert_close(env.column, torch.arange(40) // 2)
    assert env.level.min() >= 0 and env.level.max() < 10 and len(set(env.level.tolist())) > 1
    assert env.cfg.domain_rand.push_mode == "set" and env.push_interval == 300


def _layout(protocol: str, num_envs: int, seed: int = 3):
    env_cfg = _evaluated("go2_parkour_teacher", protocol, num_envs, seed)
    return task_registry.make_env("go2_parkour_teacher", env_cfg, device="cpu")[0]


@pytest.mark.parametrize("protocol", ["released", "paper"])
def test_five_columns_of_four_types_give_parkour_two(protocol):
    """The paper's "25 terrains of 4 types" as the released evaluate.py builds them (docs/protocols.md,
    type_assignment): every row repeats the column types parkour, parkour, hurdle, step, gap; under
    `released` env i runs in column ⌊i·5/N⌋ on a drawn row, under `paper` on tile i mod 25."""
    env = _layout(protocol, 50)
    names = [TerrainType(int(v)).name.lower() for v in env.scene.tile_types.view(5, 5)[0]]
    assert names == ["parkour", "parkour", "hurdle", "step", "gap"]
    assert (env.scene.tile_types.view(5, 5) == env.scene.tile_types.view(5, 5)[0]).all()
    if protocol == "released":
        torch.testing.assert_close(env.column, torch.arange(50) * 5 // 50)
        assert len(set(env.level.tolist())) > 1
    else:
        torch.testing.assert_close(env.tile_ids, torch.arange(50) % 25)
    assert env.cfg.commands.resampling_time == 60.0 and env.command_interval > env.max_episode_length


def test_runs_step_the_same_tiles_with_their_own_env_seed():
    """Run k keeps the tiles of the protocol's seed and takes env seed seed + 1000·k (protocols.env_seed)."""
    first, second = (_evaluated("go2_parkour_teacher", "released", 8, 3, run=k)
                     for k in (0, 1))
    assert (first.seed, second.seed) == (3, 1003) and first.terrain.seed == second.terrain.seed == 3
    tiles = [task_terrain_cfg(cfg.terrain, cfg.seed) for cfg in (first, second)]
    assert tiles[0] == tiles[1] and tiles[0].seed == 3


def test_released_randomisation_is_drawn_once_per_env():
    """`randomization_draw: "run"`: a reset keeps each env's friction and motor strengths; "episode" redraws them."""
    env = _layout("released", 4)
    r = env.scene.randomizer
    before = (r.friction.clone(), r.kp_scale.clone())
    env._reset(torch.tensor([True, True, False, False]))
    assert torch.equal(r.friction, before[0]) and torch.equal(r.kp_scale, before[1])
    paper = _layout("paper", 4)
    r = paper.scene.randomizer
    before = r.friction.clone()
    paper._reset(torch.tensor([True, True, False, False]))
    assert (r.friction[:2] != before[:2]).all() and torch.equal(r.friction[2:], before[2:])


@pytest.mark.parametrize("protocol", sorted(PROTOCOLS))
def test_a_released_law_run_keeps_its_depth_latency(protocol):
    """What a protocol leaves to training stays the run's: a run trained under the released code's laws
    (pretrained/go2_multiview, `--laws reference`) is evaluated with its frame before the newest, 100 ms,
    and its exo pose drawn once per run."""
    actual = built(protocol, RunSpec(checkpoint=os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_multiview")))
    assert (actual["depth_latency_steps"], actual["exo_pose_table"]) == (5, "run")


def test_a_probe_protocol_may_set_the_depth_latency():
    """`depth_latency_steps` left to training (the default) keeps a released-law run's 100 ms; a probe that sets
    it (experiments/protocol_ablation.py's reference_latency_20ms and _100ms) delivers each frame that many
    steps after its render, and the results record it."""
    from legged_gym.eval.protocols import eval_settings

    run = RunSpec(checkpoint=os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_multiview_ego"))
    reference = get_protocol("reference")
    probe = dataclasses.replace(reference, depth_latency_steps=1)
    kept, probed = (compose(dataclasses.replace(run, variant=Evaluation(p)))[0] for p in (reference, probe))
    assert (kept.depth.latency_steps, probed.depth.latency_steps) == (5, 1)
    assert eval_settings(probed)["depth"]["latency_steps"] == 1
