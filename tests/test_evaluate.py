"""evaluate.py and legged_gym/eval/{protocols,runner}.py on the CPU.

Module fixtures make tiny checkpoints in a tmp log root: a teacher trained for one iteration by
train.py, and one student per task saved by its StudentRunner right after the distillation's start
(teacher loaded, student seeded from it) with the config.json train.py writes. The CLI runs use
--quick (8 envs, 100 steps, 1 s episodes): the same code path as the GPU runs with smaller numbers.
"""

import csv
import dataclasses
import functools
import json
import os
import re
import shutil

import numpy as np
import pytest
import torch

from legged_gym.eval.episodes import EpisodeRecorder
from legged_gym.eval.protocols import PROTOCOLS, apply_protocol, get_protocol
from legged_gym.eval.runner import StepProbe, build, rollout
from legged_gym.runs import Condition, Evaluation, RunSpec, compose
from legged_gym.eval.tables import COMPARISON_ROWS, R_S_VALUES
from legged_gym.scripts import evaluate, train
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import make_runner, save_configs
from terrain import task_terrain_cfg

STUDENT_TASKS = ("go2_multiview_ego", "go2_multiview_exo", "go2_multiview_exo_rd", "go2_multiview_nord",
                 "go2_multiview")
UPSIDE_DOWN = torch.tensor([0.0, 1.0, 0.0, 0.0])  # base quaternion that terminates as a fall


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """{task: run folder} of tiny checkpoints under a tmp log root."""
    root = tmp_path_factory.mktemp("logs")
    args = cli.train_parser().parse_args(
        ["--num_envs", "2", "--max_iterations", "1", "--device", "cpu", "--headless", "--seed", "3"])
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(checkpoints, "new_run_dir", functools.partial(checkpoints.new_run_dir, root=str(root)))
        out = {"go2_parkour_teacher": train.train(args)}
    teacher = checkpoints.resolve_checkpoint("", out["go2_parkour_teacher"])
    for task in STUDENT_TASKS:
        out[task] = _student_run(str(root / "go2_multiview" / task), task, teacher)
    return out


def _student_run(run_dir: str, task: str, teacher: str) -> str:
    env_cfg, train_cfg = task_registry.get_cfgs(task)
    env_cfg.env.num_envs = 2
    env, _ = task_registry.make_env(task, env_cfg, device="cpu")
    runner = make_runner(env, train_cfg, log_dir=None, device="cpu")
    runner.load(teacher)
    save_configs(run_dir, env_cfg, train_cfg, {"task": task, "resumed_from": None, "teacher": teacher,
                                               "argv": ["tests/test_evaluate.py"]})
    runner.save(os.path.join(run_dir, "model_0.pt"))
    return run_dir


def _csv_rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


# ---- protocols ------------------------------------------------------------------------------------
def test_paper_protocol_is_the_training_randomisation():
    env_cfg, _ = task_registry.get_cfgs("go2_multiview")
    env_cfg.domain_rand.randomize_base_mass = False  # a run's own setting does not survive the protocol
    apply_protocol(env_cfg, PROTOCOLS["paper"])
    dr, t = env_cfg.domain_rand, env_cfg.terrain
    assert (dr.randomize_friction, dr.randomize_base_mass, dr.randomize_base_com, dr.randomize_motor,
            dr.push_robots) == (True,) * 5
    assert dr.push_interval_s == 8.0 and dr.max_push_vel_xy == 0.5
    assert (dr.friction_range, dr.added_mass_range, dr.com_displacement_range, dr.motor_strength_range) == (
        (0.6, 2.0), (0.0, 3.0), (-0.2, 0.2), (0.8, 1.2))
    assert env_cfg.env.num_envs == 256 and PROTOCOLS["paper"].steps == 1500
    assert (t.preset, t.curriculum) == ("eval", False)
    assert (env_cfg.ego_camera.pitch_range_deg, env_cfg.remote_dropout.law, env_cfg.exo_camera.sphere_law) == (
        (-5.0, 5.0), "paper", "paper")
    terrain = task_terrain_cfg(t, env_cfg.seed)
    assert (terrain.num_rows, terrain.num_cols, terrain.curriculum) == (5, 5, False)
    assert terrain.proportions == {"parkour": 0.25, "hurdle": 0.25, "step": 0.25, "gap": 0.25}


def test_get_protocol_takes_a_name_or_a_protocol():
    variant = dataclasses.replace(PROTOCOLS["paper"], name="paper+terrain", y_range=(-0.1, 0.1))
    assert get_protocol("reference") is PROTOCOLS["reference"] and get_protocol(variant) is variant
    with pytest.raises(ValueError, match="unknown protocol 'nope'"):
        get_protocol("nope")


def _evaluated(task: str, *conditions, num_envs=None, seed=None):
    """The env config an evaluation of `task`'s registered configs under the paper protocol builds."""
    evaluation = Evaluation(PROTOCOLS["paper"], conditions or (Condition(),), num_envs, seed)
    return compose(RunSpec(task=task, variant=evaluation))[0]


def test_eval_conditions():
    env_cfg = _evaluated("go2_multiview", Condition("random", 0.3))
    assert env_cfg.remote_dropout.mode == "random"
    assert (env_cfg.exo_camera.sphere_radius, env_cfg.exo_camera.resample) == (0.3, "frame")
    assert PROTOCOLS["paper"].exo_resample_at_radius == "frame"  # a radius given redraws the pose per frame
    trained = _evaluated("go2_multiview", Condition("full")).exo_camera
    assert (trained.sphere_radius, trained.resample) == (0.0, "frame")  # None keeps the run's radius and law
    assert _evaluated("go2_multiview_ego").remote_dropout.mode == "off"
    for task in ("go2_parkour_teacher", "go2_multiview_ego"):
        with pytest.raises(ValueError, match="remote camera"):
            _evaluated(task, Condition("random"))
        with pytest.raises(ValueError, match="remote camera"):
            _evaluated(task, Condition("off", 0.2))
    with pytest.raises(ValueError, match=r"unknown remote-dropout mode 'rd'; choose from \['random', 'full', 'off'\]"):
        Condition("rd")
    with pytest.raises(ValueError, match="R_s\\^e for every condition or for none"):
        _evaluated("go2_multiview", Condition("off", 0.1), Condition("off"))


# ---- what the recorder is fed ---------------------------------------------------------------------
def _env(task: str, rd_mode: str = "off", num_envs: int = 4):
    env, _ = task_registry.make_env(task, _evaluated(task, Condition(rd_mode), num_envs=num_envs, seed=0),
                                    device="cpu")
    return env


def test_probe_reads_goals_and_edges_before_the_reset():
    env = _env("go2_parkour_teacher")
    env.scene.edge_mask[:] = True  # every cell an edge: feet on edges = feet in contact, 0..4
    probe, zero, g = StepProbe(env), torch.zeros(4, 12), env.cfg.env.num_goals
    seen_edges = torch.zeros((), dtype=torch.long)
    for _ in range(15):
        probe.before()
        _, rewards, dones, extras = env.step(zero)
        fed = probe.after(rewards, dones, extras)
        live = ~fed["done"]  # a reset world's contacts are cleared after its step was counted
        torch.testing.assert_close(fed["feet_on_edge_contact"][live], env.contact_filt.sum(dim=1)[live])
        seen_edges += fed["feet_on_edge_contact"].sum()
    assert seen_edges > 0

    # env 0 reaches its last goal at this step, env 1 falls past goal 3, env 2 times out at goal 2.
    env.goal_idx[:3] = torch.tensor([g - 1, 3, 2])
    env.reach_timer[0] = env.goal_delay_steps
    env.sim.qpos[0, 0:2] = env.env_goals[0, g - 1, :2]
    env.sim.qpos[1, 3:7] = UPSIDE_DOWN
    env.episode_length_buf[2] = env.max_episode_length
    probe.before()
    _, rewards, dones, extras = env.step(zero)
    fed = probe.after(rewards, dones, extras)
    assert fed["done"].tolist() == [True, True, True, False]
    assert fed["goal_index"][:3].tolist() == [g, 3, 2]
    assert fed["failed"].tolist() == [False, True, False, False]
    assert env.goal_idx[:3].tolist() == [0, 0, 0]  # the env itself has moved on
    assert (env.contact_filt[:3] == 0).all()  # reset worlds start without stale contacts
    torch.testing.assert_close(fed["feet_on_edge_contact"][3:], env.contact_filt.sum(dim=1)[3:])


def test_full_disconnect_keeps_bt_zero_for_whole_episodes():
    env = _env("go2_multiview", "full", num_envs=3)
    probe = StepProbe(env)
    recorder = EpisodeRecorder(env.num_envs, env.dt)
    for step in range(30):
        if step in (8, 20):
            env.sim.qpos[0, 3:7] = UPSIDE_DOWN  # env 0 ends two episodes
        probe.before()
        assert not probe.connected().any()
        _, rewards, dones, extras = env.step(torch.zeros(3, 12))
        recorder.step(**probe.after(rewards, dones, extras))
        assert not env.remote_flag.any() and not env.dropout.connected.any()
    episodes = recorder.finish()
    assert episodes.num_episodes == 2
    # one spell per finished episode, as long as the episode
    torch.testing.assert_close(torch.as_tensor(episodes.spell_duration),
                               torch.as_tensor(episodes.length_steps * env.dt))


# ---- the CLI -------------------------------------------------------------------------------------
def test_quick_table_of_the_pretrained_models_writes_the_nine_rows(runs, tmp_path, capsys):
    """A user's first evaluation: --quick on the shipped students (and a tiny remote-only RD run, which
    does not ship) fills the nine rows; its episodes end (1 s), so every row shows a TSR and an MXD,
    each with its bootstrap interval."""
    out = tmp_path / "results"
    pretrained = os.path.join(os.path.dirname(__file__), "..", "pretrained")
    argv = ["--quick", "--table", "--device", "cpu", "--headless", "--out", str(out),
            "--remote_only_rd", runs["go2_multiview_exo_rd"]]
    for flag, model in {"baseline": "go2_multiview_ego", "remote_only": "go2_multiview_exo",
                        "combined": "go2_multiview_nord", "combined_rd": "go2_multiview"}.items():
        argv += [f"--{flag}", os.path.join(pretrained, model)]
    written = evaluate.main(argv)["table"]
    assert sorted(os.listdir(out)) == ["comparison.csv", "comparison.json", "comparison.md", "comparison_paired.csv"]
    assert written["csv"] == str(out / "comparison.csv")
    printed = capsys.readouterr().out
    lines = [line for line in printed.splitlines() if line.startswith("[evaluate] ")]
    progress = [line for line in lines if ": step " in line]
    assert len(lines) - len(progress) == 1 + 9 + 1  # the quick notice, a line per row, the files
    assert len(progress) == 5 * 9  # each model's one rollout, a line per tenth of its steps (not a terminal)
    assert "--quick: 8 envs, 100 steps, 1 s episodes" in printed
    assert re.search(r"over \d+ finished episodes \(\d+ more still running, left out\)", printed), printed

    rows = _csv_rows(out / "comparison.csv")
    assert [r["key"] for r in rows] == [r.key for r in COMPARISON_ROWS]
    assert list(rows[0])[:5] == ["key", "model", "rd_val", "AER_mean", "AER_std"]
    assert {"TSR_mean", "MXD_mean", "MEV_mean", "ADT_mean", "TSR_goal_mean"} <= set(rows[0])

    table = json.loads((out / "comparison.json").read_text())
    header = table["header"]
    assert header["card"] == "cpu" and header["command"].startswith("python legged_gym/scripts/evaluate.py --quick")
    budget = header["checkpoints"]["remote_only_rd"]["training_budget"]
    assert budget == {"iteration": 0, "iterations": 1, "num_steps_per_env": 120, "num_envs": 2, "env_steps": 240}
    assert header["checkpoints"]["baseline"]["task"] == "go2_multiview_ego"
    by_key = {r["key"]: r["summary"] for r in table["rows"]}
    modes = [by_key[k]["meta"]["rd_mode"] for k in ("combined", "combined_rd", "combined_full")]
    assert modes == ["off", "random", "full"]
    # a model's rows share one env, a block of worlds per row
    assert by_key["combined"]["meta"]["evaluated_with"] == [["off", 0.0], ["random", 0.0], ["full", 0.0]]
    assert by_key["combined_full"]["meta"]["settings"]["depth"]["dropout_mode"] == ["off", "random", "full"]
    assert by_key["remote_only_rd"]["meta"]["task"] == "go2_multiview_exo_rd"
    assert by_key["baseline"]["meta"]["steps"] == 100 and by_key["baseline"]["meta"]["settings"]["num_envs"] == 8
    assert by_key["baseline"]["meta"]["settings"]["episode_length_s"] == 1.0
    for key, summary in by_key.items():
        overall = summary["overall"]
        assert overall["num_episodes"] >= 8, key
        assert sum(b["episodes"] for b in summary["per_friction"].values()) == overall["num_episodes"], key
        assert sum(b["episodes"] for t in summary["per_difficulty"].values() for b in t.values()) == sum(
            summary["per_terrain"][t]["num_episodes"] for t in summary["per_difficulty"]), key
        for metric in ("TSR", "MXD"):
            low, high = overall[metric]["ci95"]
            assert np.isfinite(overall[metric]["mean"]) and low <= overall[metric]["mean"] <= high, (key, metric)
    md = (out / "comparison.md").read_text()
    # ours, the paper's, side by side, intervals, z-scores, runs; then each row's four terrains by difficulty
    assert md.count("| Combined vision (RD during learning) |") == 6 * 3 + 4 * 3
    assert "TSR (%) by terrain and tile difficulty" in md


def test_runs_made_apart_merge_into_the_numbers_of_one_runs_n(runs, tmp_path, capsys):
    """--runs 2 evaluates a cell twice on the same tiles with env seeds 1 and 1001; the same two runs made
    by two processes (--first_run 0 and 1) and merged give the same summary, run-to-run SD included."""
    base = ["--quick", "--table", "--device", "cpu", "--num_envs", "4", "--steps", "60", "--baseline",
            runs["go2_multiview_ego"]]
    both = evaluate.main(base + ["--runs", "2", "--out", str(tmp_path / "both")])["table"]
    parts = [evaluate.main(base + ["--first_run", str(k), "--out", str(tmp_path / f"part{k}")])["table"]["json"]
             for k in (0, 1)]
    merged = evaluate.main(["--merge", *parts, "--out", str(tmp_path / "merged")])["merged"]
    assert "2 runs" in capsys.readouterr().out
    one, pooled = (json.loads(open(p["json"]).read())["rows"][0]["summary"] for p in (both, merged))
    assert one["meta"]["env_seeds"] == pooled["meta"]["env_seeds"] == [1, 1001]
    assert json.dumps([one["overall"], one["per_terrain"]]) == json.dumps([pooled["overall"], pooled["per_terrain"]])
    tsr = one["overall"]["TSR"]
    assert len(tsr["per_run"]) == 2 and tsr["run_sd"] == pytest.approx(np.std(tsr["per_run"], ddof=1))
    first = json.loads(open(parts[0]).read())["rows"][0]["summary"]
    assert first["overall"]["TSR"]["mean"] == tsr["per_run"][0]  # run 0 alone is the first of the two
    shutil.copytree(tmp_path / "part0", tmp_path / "part0_copy")
    with pytest.raises(SystemExit, match="row baseline is in both .* distinct env seeds"):  # the same run twice
        evaluate.main(["--merge", parts[0], str(tmp_path / "part0_copy"), "--out", str(tmp_path / "twice")])
    # A run evaluated under another definition of the protocol does not pool: here an older result,
    # written before the friction law was a setting (its "contact"), against one under the released law.
    table = json.loads(open(parts[1]).read())
    table["rows"][0]["summary"]["meta"]["settings"]["domain_rand"]["friction_law"] = "average"
    (tmp_path / "part1" / "comparison.json").write_text(json.dumps(table))
    del first["meta"]["settings"]["domain_rand"]["friction_law"]
    table0 = json.loads(open(parts[0]).read())
    table0["rows"][0]["summary"] = first
    (tmp_path / "part0" / "comparison.json").write_text(json.dumps(table0))
    with pytest.raises(SystemExit, match=r"row baseline .* different settings \(domain_rand.friction_law\)"):
        evaluate.main(["--merge", parts[0], parts[1], "--out", str(tmp_path / "mixed")])


def test_set_changes_the_evaluated_policy_and_is_recorded(runs, tmp_path):
    """--set (issue 42's true-velocity probe): the evaluated student's head reads the true base velocity,
    the table's header and every cell record the assignment as typed, a table made with it does not merge
    with one made without, and a key the run's config lacks stops with one line before any rollout."""
    ego = runs["go2_multiview_ego"]
    model = checkpoints.resolve_checkpoint("", ego)
    probe = (("student.head_velocity", True),)  # as cli.assignment parses "true"
    _, policy, _, provenance = build(model, Evaluation(get_protocol("paper"), num_envs=1, assignments=probe))
    assert policy.model.head_velocity == "true" and provenance["assignments"] == ["student.head_velocity=true"]
    _, plain, _, _ = build(model, Evaluation(get_protocol("paper"), num_envs=1))
    assert plain.model.head_velocity == "estimated"

    base = ["--quick", "--table", "--device", "cpu", "--num_envs", "2", "--steps", "20", "--baseline", ego]
    with_set = evaluate.main(base + ["--set", "student.head_velocity=true", "--out", str(tmp_path / "probe")])
    table = json.loads(open(with_set["table"]["json"]).read())
    assert table["header"]["assignments"] == ["student.head_velocity=true"]
    assert table["rows"][0]["summary"]["meta"]["assignments"] == ["student.head_velocity=true"]
    without = evaluate.main(base + ["--out", str(tmp_path / "plain")])
    assert "assignments" not in json.loads(open(without["table"]["json"]).read())["header"]
    with pytest.raises(SystemExit, match="assignments"):
        evaluate.main(["--merge", with_set["table"]["json"], without["table"]["json"], "--out", str(tmp_path / "m")])
    with pytest.raises(SystemExit, match=r"^error: student.nokey: the config has no such key$"):
        evaluate.main(base + ["--set", "student.nokey=1", "--out", str(tmp_path / "bad")])


def test_table_groups_one_env_per_checkpoint():
    groups = evaluate.table_groups({"remote_only": "exo.pt", "remote_only_rd": "exo.pt", "combined": "nord.pt"})
    assert {path: (flag, [r.key for r in rows]) for path, (flag, rows) in groups.items()} == {
        "exo.pt": ("remote_only", ["remote_only", "remote_only_rd"]),
        "nord.pt": ("combined", ["combined", "combined_rd", "combined_full"])}
    apart = evaluate.table_groups({"remote_only": "exo.pt", "remote_only_rd": "exo_rd.pt"})
    assert [(flag, [r.key for r in rows]) for flag, rows in apart.values()] == [
        ("remote_only", ["remote_only"]), ("remote_only_rd", ["remote_only_rd"])]


@pytest.mark.parametrize("protocol", sorted(PROTOCOLS))
def test_every_condition_block_runs_on_the_tiles_of_a_standalone_run(protocol):
    """Conditions side by side (a table's RD rows, the grid's R_s^e) are compared on the same tiles: each
    block of worlds gets what a run of the block's size alone would get (with types by column, the
    released assignment over the whole env would give each block other tile types)."""
    def tiles(blocks):
        evaluation = Evaluation(PROTOCOLS[protocol], (Condition(),) * blocks, 12, 0)
        env_cfg, _, provenance = compose(RunSpec(task="go2_parkour_teacher", variant=evaluation))
        assert (provenance["block_envs"], env_cfg.env.num_envs) == (12, 12 * blocks)
        env, _ = task_registry.make_env("go2_parkour_teacher", env_cfg, device="cpu")
        return env.tile_ids.view(-1, 12), env.scene.tile_types[env.tile_ids].view(-1, 12)

    (alone, alone_types), (blocks, block_types) = tiles(1), tiles(3)
    assert blocks.shape == (3, 12) and (blocks == alone).all() and (block_types == alone_types).all()
    assert len(set(alone_types.flatten().tolist())) > 1  # a mix of types within each block


def test_radii_in_blocks_split_one_rollout_by_world(runs):
    """evaluate_radii's env: one block of worlds per R_s^e, each with its radius; recorded per block, the
    rollout's episodes are exactly those of the same rollout recorded as one block."""
    path = checkpoints.resolve_checkpoint("", runs["go2_multiview"])
    evaluation = Evaluation(PROTOCOLS["paper"], (Condition("off", 0.0), Condition("off", 0.4)), 4, 2)
    env, policy, env_cfg, _ = build(path, evaluation)
    assert env.num_envs == 8 and env_cfg.exo_camera.sphere_radius == (0.0, 0.4)
    assert env.depth.exo_pose.radius.view(-1).tolist() == pytest.approx([0.0] * 4 + [0.4] * 4)
    blocks = rollout(env, policy, 150, progress=False, blocks=2)
    env, policy, _, _ = build(path, evaluation)
    (whole,) = rollout(env, policy, 150, progress=False)
    assert whole.num_episodes > 0
    assert sum(b.num_episodes for b in blocks) == whole.num_episodes
    assert sum(b.num_unfinished for b in blocks) == whole.num_unfinished
    np.testing.assert_allclose(np.sort(np.concatenate([b.reward_sum for b in blocks])), np.sort(whole.reward_sum))
    assert sum(b.edge_contacts.sum() for b in blocks) == whole.edge_contacts.sum()
    assert sum(b.length_steps.sum() for b in blocks) == whole.length_steps.sum()


def test_quick_rs_grid_writes_tables_and_plots(runs, tmp_path, capsys):
    out = tmp_path / "grid"
    run = runs["go2_multiview"]
    evaluate.main(["--quick", "--rs_grid", "--rs_models", f"0.0={run}", f"0.3={run}", "--device", "cpu",
                   "--num_envs", "2", "--steps", "60", "--out", str(out)])
    assert {"rs_grid.md", "rs_grid.csv", "rs_grid.json", "rs_tsr.png", "rs_mxd.png", "rs_displacement.png"} <= set(
        os.listdir(out))
    assert all((out / f).stat().st_size > 1000 for f in ("rs_tsr.png", "rs_mxd.png"))
    printed = capsys.readouterr().out.splitlines()
    lines = [line for line in printed if "R_s^e" in line]
    assert len(lines) == 2 * len(R_S_VALUES)
    assert all("RD off" in line for line in lines)
    # stderr is not a terminal here: each model's one rollout prints its progress at every tenth of its 60 steps
    progress = [line.split(",")[0] for line in printed if ": step " in line]
    assert progress == [f"[evaluate] R_s^t {rs:.1f}: step {k}/60" for rs in (0.0, 0.3) for k in range(6, 60, 6)]
    cells = _csv_rows(out / "rs_grid.csv")
    assert len(cells) == 36 and list(cells[0])[:2] == ["rs_train", "rs_eval"]
    grid = json.loads((out / "rs_grid.json").read_text())
    assert len(grid["TSR"]["mean"]) == 6 and all(len(r) == 6 for r in grid["MXD"]["std"])
    assert set(grid["header"]["checkpoints"]) == {"R_s^t=0.0", "R_s^t=0.3"}
    assert "## TSR (%)" in (out / "rs_grid.md").read_text()


def test_curves_plot_and_csv(runs, tmp_path):
    from torch.utils.tensorboard import SummaryWriter

    run_a, run_b = tmp_path / "a", tmp_path / "b"
    for i, run in enumerate((run_a, run_b)):
        writer = SummaryWriter(str(run))
        for it in range(150):
            writer.add_scalar("Train/mean_reward", float(it + i), it)
            writer.add_scalar("Episode/terrain_level", it / 150, it)
        writer.close()
    shutil.copy(os.path.join(runs["go2_multiview"], "config.json"), run_a / "config.json")
    out = tmp_path / "curves"
    evaluate.main(["--curves", str(run_a), f"other={run_b}", "--out", str(out)])
    rows = _csv_rows(out / "training_reward.csv")
    assert {r["run"] for r in rows} == {"go2_multiview", "other"}
    last = [r for r in rows if r["run"] == "other"][-1]
    assert float(last["moving_average_100"]) == pytest.approx(sum(range(50, 150)) / 100 + 1)
    assert (out / "training_reward.png").stat().st_size > 1000
    # each run's own curves: the tags it logged, not those it did not (adaptation loss here)
    assert sorted(os.listdir(out / "curves" / "other")) == [
        "Episode_terrain_level.csv", "Episode_terrain_level.png", "Train_mean_reward.csv", "Train_mean_reward.png"]
    with pytest.raises(SystemExit, match="Train/mean_reward"):
        evaluate.main(["--curves", runs["go2_multiview"], str(tmp_path / "a"), "--out", str(out)])


def test_quick_teacher_check_evaluates_gap_and_step_tiles(runs, tmp_path):
    """--teacher_check runs the teacher once per terrain of the check, every tile of that type at
    difficulty 0.5, and writes the Markdown and JSON; a student checkpoint is refused."""
    out = tmp_path / "check"
    written = evaluate.main(["--quick", "--teacher_check", runs["go2_parkour_teacher"], "--device", "cpu",
                             "--out", str(out)])["teacher_check"]
    data = json.loads((out / "teacher_check.json").read_text())
    assert [r["terrain"] for r in data["rows"]] == ["gap", "step"] and data["passed"] == written["passed"]
    for terrain in ("gap", "step"):
        settings = data["summaries"][terrain]["meta"]["settings"]
        assert (settings["only_type"], settings["difficulty"], settings["num_envs"]) == (terrain, 0.5, 8)
        assert data["summaries"][terrain]["meta"]["steps"] == 100
    assert "| gap | 0.5 |" in (out / "teacher_check.md").read_text()
    with pytest.raises(SystemExit, match="go2_parkour_teacher"):
        evaluate.main(["--quick", "--teacher_check", runs["go2_multiview"], "--device", "cpu", "--out", str(out)])


def test_incompatible_or_missing_checkpoints_are_clear_errors(runs, tmp_path):
    base = ["--quick", "--table", "--device", "cpu", "--out", str(tmp_path)]
    teacher = runs["go2_parkour_teacher"]
    with pytest.raises(SystemExit) as err:
        evaluate.main(base + ["--combined", teacher])
    assert "go2_parkour_teacher" in str(err.value) and "go2_multiview_nord" in str(err.value)
    assert teacher in str(err.value)

    with pytest.raises(SystemExit, match="model_7.pt does not exist"):
        evaluate.main(base + ["--baseline", str(tmp_path / "model_7.pt")])

    orphan = tmp_path / "orphan"
    orphan.mkdir()
    shutil.copy(os.path.join(runs["go2_multiview"], "model_0.pt"), orphan / "model_0.pt")
    with pytest.raises(SystemExit, match="(?s)orphan.*config.json"):
        evaluate.main(base + ["--combined_rd", str(orphan)])

    # Weights of the onboard-only student under a combined-vision run's config: they do not fit.
    mislabeled = tmp_path / "mislabeled"
    mislabeled.mkdir()
    shutil.copy(os.path.join(runs["go2_multiview_ego"], "model_0.pt"), mislabeled / "model_0.pt")
    shutil.copy(os.path.join(runs["go2_multiview_nord"], "config.json"), mislabeled / "config.json")
    with pytest.raises(SystemExit, match="mislabeled"):
        evaluate.main(base + ["--combined", str(mislabeled)])
    assert not os.path.exists(tmp_path / "comparison.md")


def test_bad_flags_are_clear_errors(runs):
    with pytest.raises(SystemExit, match="nothing to do"):
        evaluate.main(["--quick"])
    with pytest.raises(SystemExit, match="belong to --table"):
        evaluate.main(["--baseline", runs["go2_multiview_ego"]])
    with pytest.raises(SystemExit, match="not one of the grid"):
        evaluate.main(["--rs_grid", "--rs_models", f"0.25={runs['go2_multiview']}"])
    with pytest.raises(SystemExit, match="RS=RUN_OR_PT"):
        evaluate.main(["--rs_grid", "--rs_models", runs["go2_multiview"]])


def test_merge_inputs_are_clear_errors(tmp_path):
    with pytest.raises(SystemExit, match="--merge runs alone"):
        evaluate.main(["--merge", "results/x", "--table", "--baseline", "pretrained/go2_multiview_ego"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit, match="cannot read .*empty/comparison.json"):
        evaluate.main(["--merge", str(tmp_path / "empty")])
    (tmp_path / "other.json").write_text('{"header": {}, "columns": []}')
    with pytest.raises(SystemExit, match="neither a comparison table .* nor an R_s grid"):
        evaluate.main(["--merge", str(tmp_path / "other.json")])
    (tmp_path / "list.json").write_text('[1]')
    with pytest.raises(SystemExit, match="list.json is not a result file of evaluate.py"):
        evaluate.main(["--merge", str(tmp_path / "list.json")])
    with pytest.raises(SystemExit, match="--rs_displacement runs alone"):
        evaluate.main(["--rs_displacement", "results/x", "--rs_grid", "--rs_models", "0.1=pretrained/go2_multiview"])
    with pytest.raises(SystemExit, match="--seed_spread runs alone"):
        evaluate.main(["--seed_spread", "results/x", "results/y", "--table",
                       "--baseline", "pretrained/go2_multiview_ego"])
    for name in ("grid.json", "grid2.json"):
        (tmp_path / name).write_text('{"header": {}, "rs_train": []}')
    with pytest.raises(SystemExit, match="grid.json is not a comparison table"):
        evaluate.main(["--seed_spread", str(tmp_path / "grid.json"), str(tmp_path / "grid2.json")])
    (tmp_path / "cut.json").write_text('{"header": {')
    with pytest.raises(SystemExit, match="cut.json is not valid JSON"):
        evaluate.main(["--merge", str(tmp_path / "cut.json")])
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "comparison.json").write_text("{}")
    twice = r"t/\./comparison.json is given twice \(also as .*t/comparison.json\): give each"
    with pytest.raises(SystemExit, match=twice):
        evaluate.main(["--merge", str(tmp_path / "t"), f"{tmp_path / 't'}/./comparison.json"])
    # A repeated flag of many values adds its values to the earlier ones (argparse would keep the last only).
    with pytest.raises(SystemExit, match="cut.json is not valid JSON"):
        evaluate.main(["--merge", str(tmp_path / "cut.json"), "--merge", str(tmp_path / "empty"),
                       "--out", str(tmp_path / "m")])
    args = evaluate.evaluate_parser().parse_args(["--rs_models", "0.1=a", "--rs_models", "0.2=b", "--curves", "x",
                                                  "--curves", "y"])
    assert args.rs_models == ["0.1=a", "0.2=b"] and args.curves == ["x", "y"]


def test_grids_of_one_protocol_and_law_are_plotted_apart(tmp_path, monkeypatch):
    """Two model sets evaluated under one protocol and sphere law (the paper-law and the released-law
    models under `reference`) are two curves told apart by their folders, not one overwriting the other."""
    plotted = {}
    monkeypatch.setattr(evaluate, "plot_rs_displacement", lambda grids, path: plotted.update(grids) or path)
    evaluate.main(["--rs_displacement", "results/rs_grid_gpu_reference", "results/released_laws/rs_grid_reference",
                   "--out", str(tmp_path)])
    assert len(plotted) == 2 and all(label.endswith((", rs_grid_gpu_reference", ", rs_grid_reference"))
                                     for label in plotted)


@pytest.mark.parametrize("task", ["go2_parkour_teacher", "go2_multiview"])
def test_slim_checkpoint_keeps_the_deployable_weights_in_float16(runs, tmp_path, task):
    """The finished model holds only the played network (float16: its actions match float32 within
    --atol on a short rollout); it loads for play and evaluation; train.py refuses to resume it."""
    from legged_gym.scripts import slim_checkpoint
    from legged_gym.eval.policy_io import KINDS

    out = slim_checkpoint.main([runs[task], str(tmp_path / "slim"), "--steps", "10"])
    saved = torch.load(out, weights_only=False)
    key = KINDS["teacher" if task == "go2_parkour_teacher" else "student"][1]
    assert set(saved) == {key, "iter", "infos", "weights_only"} and saved["weights_only"]
    assert all(v.dtype == torch.float16 for v in saved[key].values() if v.is_floating_point())
    source = checkpoints.resolve_checkpoint("", runs[task])
    assert os.path.getsize(out) < os.path.getsize(source) / 2
    assert slim_checkpoint.action_gap(source, out, steps=3) <= 0.01  # what play and evaluate load
    with pytest.raises(checkpoints.CheckpointError, match="weights only"):
        train.setup(cli.train_parser().parse_args(
            ["--task", task, "--num_envs", "2", "--device", "cpu", "--resume", "--load_run", str(tmp_path / "slim")]))
