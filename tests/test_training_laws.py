"""The training laws (train.py --laws paper|reference) against their sources: each setting against the
"Training laws" table of docs/protocols.md, the remote dropout's and the exo pose's statistics against
the laws of the paper's text and of the released code, the law set in a student env's steps and resets,
and the law set through config.json into play, evaluate, sim2sim and the export's metadata."""

import ast
import math
import os
import re
import shutil

import pytest
import torch

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.envs.export_metadata import depth_metadata
from legged_gym.eval import playback
from legged_gym.eval.protocols import eval_settings, get_protocol
from legged_gym.runs import Evaluation, RunSpec, compose
from legged_gym.eval.sim2sim_world import complete
from legged_gym.scripts import play, train
from legged_gym.sensors.dropout import RemoteDropout
from legged_gym.sensors.remote_camera import ExoCameraPose
from legged_gym.utils import cli
from legged_gym.utils.checkpoints import run_config
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import save_configs
from legged_gym.utils.training_laws import TRAINING_LAWS, apply_training_laws
from terrain import task_terrain_cfg

TASK = "go2_multiview"
ROW = re.compile(r"^\| (\w+) \| `(.+?)` \| `(.+?)` \|")
GRID_RADIUS = 0.3  # m, an R_s model's R_s^t


def student_cfgs(laws: str, sphere_radius: float | None = None):
    """(env_cfg, train_cfg) as train.py builds them for `--laws laws [--sphere_radius R]`."""
    argv = ["--task", TASK, "--laws", laws] + ([] if sphere_radius is None else ["--sphere_radius", str(sphere_radius)])
    env_cfg, train_cfg, _ = compose(RunSpec(task=TASK, args=cli.train_parser().parse_args(argv)))
    return env_cfg, train_cfg


# ---- the table ------------------------------------------------------------------------------------
def documented(laws: str) -> dict:
    """setting → value of the law set's column of the "Training laws" table (a backticked literal)."""
    with open(os.path.join(LEGGED_GYM_ROOT_DIR, "docs", "protocols.md")) as f:
        section = f.read().split("## Training laws\n", 1)[1].split("\n## ", 1)[0]
    column = 1 + TRAINING_LAWS.index(laws)
    rows = [m for m in map(ROW.match, section.splitlines()) if m and m.group(1) != "setting"]  # not the header
    return {m.group(1): ast.literal_eval(m.group(1 + column)) for m in rows}


def state_at_reset(dropout_cfg) -> str:
    """What a reset makes of disconnected worlds part-way through a spell."""
    process = RemoteDropout(4, dropout_cfg, torch.Generator().manual_seed(0))
    process.connected = torch.zeros(4, dtype=torch.bool)
    process.spell_len = torch.full((4,), 7)
    process.reset(torch.ones(4, dtype=torch.bool))
    return "connected" if bool(process.connected.all()) and not bool(process.spell_len.any()) else "unchanged"


def built(laws: str) -> dict:
    """The table's settings, read off the configs train.py builds (R_s^t = 0, and GRID_RADIUS for the grid)."""
    env_cfg, _ = student_cfgs(laws)
    grid_exo = student_cfgs(laws, GRID_RADIUS)[0].exo_camera
    rd, exo, dr, depth = env_cfg.remote_dropout, env_cfg.exo_camera, env_cfg.domain_rand, env_cfg.depth
    t = task_terrain_cfg(env_cfg.terrain, env_cfg.seed)
    return {
        "dropout_law": rd.law, "dropout_rate": (rd.p_drop, rd.p_reconnect),
        "dropout_min_s": (rd.min_duration_mean, rd.min_duration_std), "dropout_frame_s": rd.frame_dt,
        "dropout_at_reset": state_at_reset(rd),
        "exo_offset_m": tuple(exo.offset), "exo_angles_deg": tuple(exo.angle_range_deg), "exo_angle_law": exo.angle_law,
        "exo_pose_table": exo.resample, "exo_pose_grid": grid_exo.resample, "sphere_law": grid_exo.sphere_law,
        "ego_pitch_deg": tuple(env_cfg.ego_camera.pitch_range_deg),
        "depth_frame_steps": depth.update_interval, "depth_latency_steps": depth.latency_steps,
        "action_delay_steps": env_cfg.control.action_delay,
        "friction": tuple(dr.friction_range), "friction_law": dr.friction_law,
        "added_mass_kg": tuple(dr.added_mass_range),
        "com_offset_m": tuple(dr.com_displacement_range), "motor_strength": tuple(dr.motor_strength_range),
        "push": {"interval_s": dr.push_interval_s, "max_m_s": dr.max_push_vel_xy, "mode": dr.push_mode},
        "episode_length_s": env_cfg.env.episode_length_s, "command_speed_m_s": tuple(env_cfg.commands.lin_vel_x),
        "command_resample_s": env_cfg.commands.resampling_time, "terrain_grid": (t.num_rows, t.num_cols),
        "raster_m": t.horizontal_scale, "obstacle_band_m": tuple(t.y_range), "tile_types": t.proportions,
        "curriculum": t.curriculum,
    }


@pytest.mark.parametrize("laws", TRAINING_LAWS)
def test_each_law_set_builds_what_the_table_says(laws):
    table, actual = documented(laws), built(laws)
    assert set(table) == set(actual), "a setting is in the table but not checked, or the reverse"
    for setting in sorted(table):
        assert actual[setting] == table[setting], f"{laws}: {setting}"
    assert student_cfgs(laws)[0].env.training_laws == laws


def test_a_law_set_is_for_students_and_named():
    with pytest.raises(SystemExit, match="error: --laws is for student tasks; 'go2_parkour_teacher'"):
        train.main(["--task", "go2_parkour_teacher", "--laws", "reference", "--device", "cpu"])
    with pytest.raises(ValueError, match="unknown training laws 'released'"):
        apply_training_laws(task_registry.get_cfgs(TASK)[0], "released")
    with pytest.raises(SystemExit):  # argparse: not one of the choices
        cli.train_parser().parse_args(["--task", TASK, "--laws", "released"])


# ---- the remote dropout's statistics --------------------------------------------------------------
def _phi(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def paper_spells(c) -> tuple:
    """Mean (disconnected, connected) spells in frames of the paper's law (Sec. 3.2.3): at least
    ⌈T_d/Δ⌉ frames, T_d ~ N(mean, std), then Geometric(P_reconnect) on {0, 1, ...}; connected spells
    Geometric(P_drop) on {1, 2, ...}."""
    frames = range(1, int((c.min_duration_mean + 10 * c.min_duration_std) / c.frame_dt) + 2)
    minimum = sum(k * (_phi((k * c.frame_dt - c.min_duration_mean) / c.min_duration_std)
                       - _phi(((k - 1) * c.frame_dt - c.min_duration_mean) / c.min_duration_std)) for k in frames)
    return minimum + (1 - c.p_reconnect) / c.p_reconnect, 1 / c.p_drop


def reference_spells(c, frames: int = 2000) -> tuple:
    """Mean (disconnected, connected) spells in frames of the released code's rule (OPR lines 289–292): at
    the k-th frame of a spell the state toggles with U ≤ p and a fresh N(mean, std) draw ≤ k·Δ, a hazard
    p·Φ((k·Δ − mean)/std); the same rule both ways."""
    survival, mean = 1.0, 0.0
    for k in range(1, frames):
        mean += survival  # P(spell ≥ k)
        survival *= 1.0 - c.p_drop * _phi((k * c.frame_dt - c.min_duration_mean) / c.min_duration_std)
    return mean, mean


@pytest.mark.parametrize("laws", TRAINING_LAWS)
def test_remote_dropout_share_and_spells_match_the_law_sets_source(laws):
    """Long run of the dropout process a student of each law set trains with: the share of time the remote
    camera is disconnected (paper 74.7%, reference 50%) and the mean completed spells, against the values
    the source's law gives for these parameters."""
    c = student_cfgs(laws)[0].remote_dropout
    expected_off, expected_on = (paper_spells if laws == "paper" else reference_spells)(c)
    worlds, frames, warmup = 500, 6000, 600
    process = RemoteDropout(worlds, c, torch.Generator().manual_seed(0))
    disconnected = torch.zeros((), dtype=torch.long)
    for frame in range(frames):
        connected = process.step()
        if frame >= warmup:  # from the first frame's all-connected start to the stationary share
            disconnected += (~connected).sum()
    share = float(disconnected) / (worlds * (frames - warmup))
    assert share == pytest.approx(expected_off / (expected_off + expected_on), abs=0.01)
    assert float(process.mean_completed_spell_s(False)) / c.frame_dt == pytest.approx(expected_off, abs=0.15)
    assert float(process.mean_completed_spell_s(True)) / c.frame_dt == pytest.approx(expected_on, abs=0.15)


def test_the_sources_spell_laws():
    """The expected values the dropout test checks against, as docs/protocols.md states them."""
    c = student_cfgs("paper")[0].remote_dropout
    off, on = paper_spells(c)
    assert (off, on) == pytest.approx((29.5, 10.0), abs=1e-3) and off / (off + on) == pytest.approx(0.747, abs=5e-4)
    assert reference_spells(c)[0] == pytest.approx(29.47, abs=5e-3)


# ---- a student env under each law set ------------------------------------------------------------
@pytest.fixture(scope="module", params=TRAINING_LAWS)
def env(request):
    env_cfg, _ = student_cfgs(request.param)
    env_cfg.env.num_envs, env_cfg.terrain.num_rows, env_cfg.terrain.num_cols = 2, 2, 5
    env, _ = task_registry.make_env(TASK, env_cfg, device="cpu")
    return env


def exo_pose(env) -> torch.Tensor:
    """(N, 12): each world's exo camera offset and orientation, as the renderer reads them."""
    cam = env.scene.exo_camera
    return torch.cat([env.sim.cam_pos0[:, cam], env.sim.cam_mat0[:, cam].flatten(1)], dim=1).clone()


def test_steps_and_resets_follow_the_law_set(env):
    """Over 12 control steps (depth frames at steps 5 and 10): under `reference` the exo pose drawn at
    creation holds across frames and a reset, one per world; under `paper` it is redrawn at every frame.
    Frames reach the policy 1 (paper) or 5 (reference) steps after rendering. A reset reconnects."""
    laws = env.cfg.env.training_laws
    latency = {"paper": 1, "reference": 5}[laws]
    first = exo_pose(env)
    torch.testing.assert_close(first[:, :3], torch.tensor(env.cfg.exo_camera.offset).expand(2, 3))  # R_s^t = 0
    env.dropout.connected = torch.zeros(2, dtype=torch.bool)  # both disconnected, 0.3 s into their spell
    env.dropout.spell_len = torch.full((2,), 3)
    poses, fresh = [], []
    for _ in range(12):
        step = env.common_step_counter + 1
        if step == 9:
            env.episode_length_buf[0] = env.max_episode_length  # world 0 times out at step 9
        _, _, dones, _ = env.step(torch.zeros(2, 12))
        assert bool(dones[0]) == (step == 9) and not bool(dones[1])
        poses.append(exo_pose(env))
        if env.depth.images.fresh[1]:
            fresh.append(step)
    frame_steps = [k for k in range(1, 13) if k % 5 == 0]
    assert fresh == [k + latency for k in frame_steps if k + latency <= 12]
    if laws == "reference":
        assert all(torch.equal(pose, first) for pose in poses)
        assert not torch.equal(first[0, 3:], first[1, 3:])  # one draw per world
    else:
        changed = [step for step, (a, b) in enumerate(zip([first] + poses, poses), start=1) if not torch.equal(a, b)]
        assert changed == frame_steps
    assert env.dropout.connected.tolist() == [True, False]  # world 0 reconnected at its reset; world 1 still out


def test_the_export_metadata_names_the_law_set(env):
    meta = depth_metadata(env, env.cfg, ["ego", "exo"], True)
    assert meta["training_laws"] == env.cfg.env.training_laws
    assert meta["latency_s"] == pytest.approx({"paper": 0.02, "reference": 0.1}[env.cfg.env.training_laws])


def test_an_r_s_model_draws_its_exo_position_at_every_frame_under_its_sphere_law(env):
    """R_s^t = 0.3 m: a new pose at every frame, |offset| uniform in a ball of radius R_s (paper) or
    R_s^(1/3) = 0.67 m (reference), CDF (r/r_max)³, so the q-quantile of |offset| is r_max·q^(1/3)."""
    laws = env.cfg.env.training_laws
    cfg = student_cfgs(laws, GRID_RADIUS)[0].exo_camera
    pose = ExoCameraPose(env.sim, env.scene.exo_camera, cfg, torch.Generator().manual_seed(5))
    offsets = []
    for _ in range(3000):
        pose.on_frame()
        offsets.append(exo_pose(env))
    drawn = torch.stack(offsets)  # (frames, worlds, 12)
    assert (drawn.diff(dim=0).abs().amax(dim=2) > 0).all(), "a pose held from one frame to the next"
    r = (drawn[..., :3] - torch.tensor(cfg.offset)).norm(dim=2).flatten().double()
    r_max = GRID_RADIUS if laws == "paper" else GRID_RADIUS ** (1 / 3)
    assert float(r.max()) <= r_max + 1e-5 and float(r.max()) > 0.97 * r_max
    for q in (0.1, 0.5, 0.9):
        assert float(r.quantile(q)) == pytest.approx(r_max * q ** (1 / 3), abs=0.01), q


# ---- the law set through config.json ---------------------------------------------------------------
def test_play_evaluate_and_sim2sim_take_the_law_set_from_the_run(tmp_path):
    env_cfg, train_cfg = student_cfgs("reference")
    save_configs(str(tmp_path), env_cfg, train_cfg, {"task": TASK})  # as train.py writes config.json
    shutil.copy(os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", TASK, "model_234.pt"), tmp_path)
    assert run_config(str(tmp_path))["env_cfg"]["env"]["training_laws"] == "reference"
    laws = lambda c: (c.env.training_laws, c.remote_dropout.law, c.exo_camera.angle_law, c.exo_camera.sphere_law,
                      c.exo_camera.resample, c.depth.latency_steps)
    trained = ("reference", "reference", "reference", "reference", "run", 5)
    assert laws(env_cfg) == trained

    played, _, _ = playback.play_cfgs(play.play_parser().parse_args(
        ["--task", TASK, "--load_run", str(tmp_path), "--device", "cpu", "--headless"]))
    assert laws(played) == trained
    # The paper protocol sets its own dropout, angle and sphere laws, and keeps the run's pose law and latency.
    evaluated, _, _ = compose(RunSpec(checkpoint=str(tmp_path), variant=Evaluation(get_protocol("paper"))))
    assert laws(evaluated) == ("reference", "paper", "paper", "paper", "run", 5)
    assert eval_settings(evaluated)["depth"]["training_laws"] == "reference"
    # sim2sim builds the student's vision pipeline from the completed run config (sim2sim_world.CameraRig).
    run = complete(str(tmp_path))["env_cfg"]
    assert run["env"]["training_laws"] == "reference" and run["exo_camera"]["resample"] == "run"
    assert (run["remote_dropout"]["law"], run["exo_camera"]["angle_law"]) == ("reference", "reference")
