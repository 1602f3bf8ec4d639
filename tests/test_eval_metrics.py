"""Evaluation metrics, recorder and writers on scripted episodes with known answers (fast, CPU)."""

import csv
import json
import math
import os

import numpy as np
import pytest
import torch

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.eval import metrics
from legged_gym.eval.episodes import EpisodeRecorder
from legged_gym.eval.tables import (
    COMPARISON_COLUMNS, COMPARISON_ROWS, GRID_STATS, PAPER_COMPARISON, R_S_VALUES, comparison_markdown,
    merge_comparisons, merge_rs_grids, seed_spread, write_comparison, write_rs_grid, write_seed_spread,
)
from terrain import TerrainType

DT = 0.02
HEADER = {"card": "CPU (test)", "checkpoints": {"baseline": "model_10000.pt, 10k iterations"},
          "command": "pytest"}


def script(T, N, **overrides):
    """Per-step (T, N) arrays of the recorder's inputs: defaults are a connected robot on a hurdle
    tile, reward 0, no goal, no edge contact, never done."""
    s = dict(reward=np.zeros((T, N)), done=np.zeros((T, N), bool), failed=np.zeros((T, N), bool),
             goal_index=np.zeros((T, N), int), feet_on_edge_contact=np.zeros((T, N), int),
             feet_on_reference_edge=np.zeros((T, N), int), connected=np.ones((T, N), bool),
             terrain_type=np.full((T, N), int(TerrainType.HURDLE)), tile=np.zeros((T, N), int))
    s.update(overrides)
    return s


def record(s, capacity=None):
    T, N = s["done"].shape
    rec = EpisodeRecorder(N, DT, capacity=capacity)
    for t in range(T):
        rec.step(**{k: torch.as_tensor(v[t]) for k, v in s.items()})
    return rec.finish()


def test_fall_after_three_waypoints():
    T = 10
    s = script(T, 1)
    s["goal_index"][:, 0] = [0, 1, 1, 2, 2, 3, 3, 3, 3, 3]
    s["done"][9, 0] = s["failed"][9, 0] = True
    s["reward"][:, 0] = 0.5
    ep = record(s)
    assert ep.num_episodes == 1 and ep.length_steps[0] == T
    assert metrics.metric(ep, "MXD") == (pytest.approx(3 / 7), 0.0)
    assert metrics.metric(ep, "TSR")[0] == 0.0 and metrics.metric(ep, "TSR_goal")[0] == 0.0
    assert metrics.metric(ep, "AER")[0] == pytest.approx(5.0)
    # play.py and sim2sim.py print an episode's waypoints with the MXD they count for
    assert metrics.waypoints(3, ep.num_goals) == "3/8 waypoints (MXD 0.43)"
    assert metrics.waypoints(8, ep.num_goals) == "8/8 waypoints (MXD 1.00)" == metrics.waypoints(8, 8)
    assert metrics.waypoints(7, 8) == "7/8 waypoints (MXD 1.00)"


def test_a_diverged_episode_is_left_out_and_counted():
    """A NaN reset is no one's success or failure: the episode and its spells leave every metric."""
    T, N = 12, 2
    s = script(T, N, diverged=np.zeros((T, N), bool), distance=np.zeros((T, N)))
    s["connected"][2:4, 0] = False  # env 0: a spell, then its episode diverges at step 5
    s["done"][5, 0] = s["diverged"][5, 0] = True
    s["done"][11, 0] = True  # env 0's next episode times out: a success
    s["done"][7, 1] = s["failed"][7, 1] = True  # env 1 falls
    s["distance"][:, 1] = np.linspace(0.0, 1.1, T)
    ep = record(s)
    assert ep.num_diverged == 1 and ep.num_episodes == 2
    assert list(ep.env) == [1, 0] and list(ep.length_steps) == [8, 6]
    assert metrics.metric(ep, "TSR")[0] == 50.0
    assert ep.spell_duration.size == 0 and list(ep.spell_count) == [0, 0]
    assert ep.distance[0] == pytest.approx(0.7)  # env 1, read before its last step (7)
    assert ep.length_steps.sum() == 8 + 6  # the diverged episode's steps are left out too
    assert list(ep.diverged_tile) == [0] and metrics.metric(ep, "TSR_diverged_as_fall")[0] == pytest.approx(100 / 3)
    assert metrics.summarize(ep)["num_diverged"] == 1


def test_running_episodes_are_read_apart():
    T, N = 6, 3
    s = script(T, N, distance=np.tile([0.5, 1.0, 1.5], (T, 1)))
    s["goal_index"][:, 2] = 2
    s["done"][5, 0] = True  # env 0 ends at the last step: nothing of it runs
    s["done"][2, 1] = True  # env 1 ended, then ran three more steps
    rec = EpisodeRecorder(N, DT)
    for t in range(T):
        rec.step(**{k: torch.as_tensor(v[t]) for k, v in s.items()})
    running = rec.running()
    assert list(running["env"]) == [1, 2] and list(running["length_steps"]) == [3, 6]
    assert list(running["goal_index"]) == [0, 2] and list(running["distance"]) == [1.0, 1.5]
    assert rec.finish().num_unfinished == 2


def test_standing_still_to_time_out_is_a_tsr_success_not_a_goal_success():
    s = script(20, 1)
    s["done"][19, 0] = True  # time-out: done without failure, no goal reached
    ep = record(s)
    assert metrics.metric(ep, "TSR")[0] == 100.0
    assert metrics.metric(ep, "TSR_goal")[0] == 0.0
    assert metrics.metric(ep, "MXD")[0] == 0.0


def test_reaching_every_goal_and_clamped_mxd():
    s = script(6, 3)
    s["goal_index"][5] = [8, 7, 8]  # all 8 goals; goals 0..6 only; all 8 but fell in the same step
    s["done"][5] = True
    s["failed"][5, 2] = True
    ep = record(s)
    np.testing.assert_array_equal(ep.goal_index, [8, 7, 8])
    assert metrics.metric(ep, "MXD")[0] == 1.0  # 7 and 8 both clamp to 7/7
    assert metrics.metric(ep, "TSR_goal")[0] == pytest.approx(100 / 3)  # only env 0: env 1 missed goal 7, env 2 fell
    assert metrics.metric(ep, "TSR")[0] == pytest.approx(200 / 3)


def test_edge_contact_counts_once_per_step():
    # A foot held on an edge for 3 of 10 steps, then two feet for one step: (3 + 2) / 10 env-steps.
    s = script(10, 1)
    s["feet_on_edge_contact"][:, 0] = [0, 1, 1, 1, 0, 0, 2, 0, 0, 0]
    s["done"][9, 0] = True
    ep = record(s)
    mean, std = metrics.metric(ep, "MEV")
    assert mean == pytest.approx(0.5)
    assert std == pytest.approx(np.std([0, 1, 1, 1, 0, 0, 2, 0, 0, 0]))
    assert ep.length_steps.sum() == 10


def test_disconnection_spells_and_reference_quantity():
    # env 0: episode 1 = T F F F T T F F (done: the last spell is cut by the reset), episode 2 = T T F (unfinished)
    # env 1: no dropout, one episode of 5 steps.
    c = np.ones((11, 2), bool)
    c[:, 0] = [1, 0, 0, 0, 1, 1, 0, 0, 1, 1, 0]
    done = np.zeros((11, 2), bool)
    done[7, 0] = done[4, 1] = True
    ep = record(script(11, 2, connected=c, done=done))
    assert ep.num_episodes == 2 and ep.num_unfinished == 2
    np.testing.assert_allclose(np.sort(ep.spell_duration), [2 * DT, 3 * DT])  # the 1-step spell of the
    assert metrics.metric(ep, "ADT") == (pytest.approx(2.5 * DT), pytest.approx(0.5 * DT))  # unfinished episode is out
    # Reference: time since the last change at the episode's end: 2 steps (env 0), 5 steps = whole episode (env 1).
    order = np.argsort(ep.length_steps)
    np.testing.assert_allclose(ep.time_since_change[order], [5 * DT, 2 * DT])
    assert metrics.metric(ep, "ADT_reference")[0] == pytest.approx(3.5 * DT)


def test_full_disconnect_spell_is_the_episode():
    s = script(12, 1, connected=np.zeros((12, 1), bool))
    s["done"][[3, 11], 0] = True
    ep = record(s)
    np.testing.assert_allclose(ep.spell_duration, [4 * DT, 8 * DT])


def test_unfinished_episodes_are_left_out():
    s = script(8, 2)
    s["reward"][:] = 1.0
    s["feet_on_edge_contact"][:, 1] = 4  # only in the unfinished episode
    s["connected"][2:, 1] = False
    s["done"][3, 0] = True
    ep = record(s)
    assert ep.num_episodes == 1 and ep.num_unfinished == 2  # env 0's second episode and env 1's
    assert metrics.metric(ep, "AER")[0] == 4.0
    assert metrics.metric(ep, "MEV")[0] == 0.0 and ep.length_steps.sum() == 4
    assert math.isnan(metrics.metric(ep, "ADT")[0])


def test_no_finished_episode_gives_nan():
    ep = record(script(5, 3))
    for name in metrics.METRICS:
        if name != "MEV_reference":  # the released code's window of the run's last steps, finished or not
            assert all(math.isnan(v) for v in metrics.metric(ep, name)), name
    assert metrics.metric(ep, "MEV_reference") == (0.0, 0.0)
    out = metrics.summarize(ep)
    assert out["num_unfinished"] == 3 and out["overall"]["num_episodes"] == 0


def test_terrain_latched_at_episode_start_and_summarize_per_terrain():
    terrain = np.full((6, 2), int(TerrainType.GAP))
    terrain[:, 1] = int(TerrainType.PARKOUR)
    terrain[2:, 0] = int(TerrainType.STEP)  # env 0's next tile from step 2 on (a reset at step 1)
    tile = np.zeros((6, 2), int)
    tile[:, 1], tile[2:, 0] = 1, 2
    s = script(6, 2, terrain_type=terrain, tile=tile)
    s["done"][1, 0] = s["done"][5, 0] = s["done"][5, 1] = True
    s["failed"][1, 0] = True
    s["feet_on_edge_contact"][0, 0] = 2
    out = metrics.summarize(record(s))
    pt = out["per_terrain"]
    assert list(pt) == ["hurdle", "step", "gap", "parkour"]
    assert [pt[k]["num_episodes"] for k in pt] == [0, 1, 1, 1]
    assert pt["gap"]["TSR"]["mean"] == 0.0 and pt["step"]["TSR"]["mean"] == 100.0
    assert pt["gap"]["MEV"]["mean"] == 1.0 and pt["step"]["MEV"]["mean"] == 0.0
    assert math.isnan(pt["hurdle"]["AER"]["mean"])
    assert out["overall"]["num_env_steps"] == 12
    assert set(out["overall"]) >= set(metrics.METRICS)


def test_tsr_by_contact_friction_counts_each_episode_at_its_own_friction():
    """The friction fed at a step is the episode's (read before the env's reset), so an episode keeps
    the friction it ran on even at its done step; per_friction pools the runs' bins, and a run that did
    not record its friction leaves the reading out."""
    friction = np.full((4, 3), 0.7)
    friction[:, 1], friction[:, 2] = 1.1, 1.9
    friction[2:, 0] = 1.4  # env 0's second episode, drawn at the reset after step 1
    s = script(4, 3, friction=friction)
    s["done"][1, 0] = s["done"][3, :] = True
    s["failed"][1, 0] = s["failed"][3, 2] = True
    ep = record(s)
    assert sorted(np.round(ep.friction.astype(float), 3).tolist()) == [0.7, 1.1, 1.4, 1.9]
    run = metrics.run_stats(ep, env_seed=1, terrain_seed=1)
    assert run["friction_bins"] == {"episodes": [1, 0, 1, 1, 1], "successes": [0, 0, 1, 1, 0]}
    table = metrics.summarize_runs([run, {**run, "env_seed": 1001}])["per_friction"]
    assert list(table) == ["0.6-0.8", "0.8-1", "1-1.2", "1.2-1.5", "1.5-2"]
    assert [table[k]["episodes"] for k in table] == [2, 0, 2, 2, 2]
    assert table["0.6-0.8"]["TSR"] == 0.0 and table["1-1.2"]["TSR"] == 100.0 and math.isnan(table["0.8-1"]["TSR"])
    unrecorded = metrics.run_stats(record(script(4, 3, done=s["done"])), env_seed=2001, terrain_seed=1)
    assert unrecorded["friction_bins"] is None and metrics.summarize_runs([run, unrecorded])["per_friction"] is None


def test_tsr_by_difficulty_bins_each_tile_by_its_own_difficulty():
    """Each tile's episodes land in the bin of that tile's difficulty (1.0 in the last bin), per terrain, the
    runs pooled; a run that did not record its tiles' difficulty leaves the reading out."""
    ep = _episodes(tile=[0, 0, 1, 2, 2, 3], failed=[False, True, False, True, True, False])
    difficulty = np.array([0.1, 0.3, 0.8, 1.0])
    run = metrics.run_stats(ep, env_seed=1, terrain_seed=1, tile_difficulty=difficulty)
    assert run["tile_difficulties"] == [0.1, 0.3, 0.8, 1.0]
    table = metrics.summarize_runs([run, {**run, "env_seed": 1001}])["per_difficulty"]
    assert list(table) == ["hurdle", "step", "gap", "parkour"]
    hurdle = table["hurdle"]
    assert list(hurdle) == ["0-0.25", "0.25-0.5", "0.5-0.75", "0.75-1"]
    assert [hurdle[k]["episodes"] for k in hurdle] == [4, 2, 0, 6]
    assert hurdle["0-0.25"]["TSR"] == 50.0 and hurdle["0.25-0.5"]["TSR"] == 100.0
    assert hurdle["0.75-1"]["TSR"] == pytest.approx(100 / 3) and math.isnan(hurdle["0.5-0.75"]["TSR"])
    assert all(b["episodes"] == 0 for b in table["gap"].values())
    md = comparison_markdown({"baseline": metrics.summarize_runs([run, {**run, "env_seed": 1001}])}, HEADER)
    assert "| Baseline (Onboard-only vision) |  | hurdle | 50.0 (4) | 100.0 (2) | — | 33.3 (6) |" in md
    assert "tile difficulty" in md and "tile difficulty" not in comparison_markdown({}, HEADER)
    unrecorded = metrics.run_stats(ep, env_seed=2001, terrain_seed=1)
    assert unrecorded["tile_difficulties"] is None
    assert metrics.summarize_runs([run, unrecorded])["per_difficulty"] is None


def test_capacity_overflow_is_reported():
    s = script(4, 2, done=np.ones((4, 2), bool))
    with pytest.raises(OverflowError):
        record(s, capacity=5)
    assert record(s, capacity=8).num_episodes == 8


def _summary(seed: int):
    rng = np.random.default_rng(seed)
    T, N = 30, 4
    s = script(T, N, reward=rng.random((T, N)), done=rng.random((T, N)) < 0.1,
               failed=rng.random((T, N)) < 0.5, goal_index=rng.integers(0, 9, (T, N)),
               connected=rng.random((T, N)) < 0.7, tile=np.tile(np.arange(N), (T, 1)))
    s["done"][-1] = True
    return metrics.summarize(record(s))


def _grid_results():
    cells = [(t, e) for t in R_S_VALUES for e in R_S_VALUES]
    return {cell: _summary(i) for i, cell in enumerate(cells)}


def test_comparison_table_matches_paper_layout(tmp_path):
    assert [(r.model, r.rd_val) for r in COMPARISON_ROWS] == [
        ("Baseline (Onboard-only vision)", ""),
        ("Remote-only vision", ""), ("Remote-only vision", "✓"),
        ("Combined vision", ""), ("Combined vision", "✓"), ("Combined vision", "✓*"),
        ("Combined vision (RD during learning)", ""), ("Combined vision (RD during learning)", "✓"),
        ("Combined vision (RD during learning)", "✓*"),
    ]
    labels = [label for _, label in COMPARISON_COLUMNS]
    assert labels == ["AER (↑)", "TSR (% ↑)", "MXD (↑)", "MEV (↓)", "ADT (s)"]
    assert set(PAPER_COMPARISON) == {r.key for r in COMPARISON_ROWS}
    assert PAPER_COMPARISON["combined_rdtrain_rd"]["TSR"][0] == 78.77

    results = {r.key: _summary(i) for i, r in enumerate(COMPARISON_ROWS) if r.key != "combined_full"}
    paths = write_comparison(results, str(tmp_path), HEADER)

    md = open(paths["md"]).read().splitlines()
    table = [line for line in md if line.startswith("| ")]
    assert table[0] == "| Model | RD (val.) | AER (↑) | TSR (% ↑) | MXD (↑) | MEV (↓) | ADT (s) |"
    # ours, the paper's, side by side, with intervals, the z-scores; the 8 pairs of evaluated rows; the runs
    assert len(table) == 5 * (1 + 9) + (1 + 8) + (1 + 9)
    ours, paper, versus, intervals, zs = (table[10 * k + 1:10 * k + 10] for k in range(5))
    paired, runs = table[51:59], table[60:]
    assert [line.split(" | ")[0][2:] for line in ours] == [r.model for r in COMPARISON_ROWS]
    assert ours[5].count("—") == 5  # not evaluated
    assert ours[0].endswith("| N/A |") and not ours[2].endswith("| N/A |")  # ADT only under random dropout
    assert paper[0] == ("| Baseline (Onboard-only vision) |  | 13.66 ± 6.24 | 61.02 % | 0.73 ± 0.31 | 0.03 ± 0.16 "
                        "| N/A |")
    assert any(line == "- card: CPU (test)" for line in md)
    tsr = results["baseline"]["overall"]["TSR"]["mean"]
    assert versus[0].split(" | ")[3] == f"{tsr:.1f} / 61.0"
    assert versus[0].endswith(f"| N/A | {results['baseline']['overall']['num_episodes']} |")
    assert versus[5].count("—") == 6  # not evaluated: the five metrics and the episodes
    low, high = results["baseline"]["overall"]["TSR"]["ci95"]
    paper_tsr = "**61.0**" if not low <= 61.02 <= high else "61.0"
    assert intervals[0].split(" | ")[3] == f"{tsr:.1f} [{low:.1f}, {high:.1f}] / {paper_tsr}"
    assert intervals[0].endswith("| N/A |") and intervals[5].count("—") == 5
    # z against the paper, bold where |z| >= 2; ADT only where the paper has one (the RD rows)
    o = results["baseline"]["overall"]["TSR"]
    z = (tsr - 61.02) / math.hypot(o["se"], o["se_paper"])
    assert zs[0].split(" | ")[3] == (f"{z:+.1f}" if abs(z) < 2 else f"**{z:+.1f}**")
    assert zs[0].endswith("| N/A |") and not zs[2].endswith("| N/A |") and zs[5].count("—") == 4
    # within the table: combined − baseline, paired over tiles, beside the paper's 90.24 − 61.02
    delta = results["combined"]["overall"]["TSR"]["mean"] - tsr
    assert paired[1].startswith("| combined against onboard-only vision | combined | baseline | "
                                f"{delta:+.1f} [") and paired[1].split(" | ")[3].endswith(" / +29.2")
    assert not any("combined_full" in line for line in paired)  # a pair with a row not evaluated is left out
    assert runs[0].split(" | ")[2:6] == ["1", str(results["baseline"]["overall"]["num_episodes"]), "0", "0"]

    with open(paths["csv"]) as f:
        lines = [line for line in f if not line.startswith("#")]
    rows = list(csv.reader(lines))
    assert rows[0][:5] == ["key", "model", "rd_val", "AER_mean", "AER_std"]
    assert [r[0] for r in rows[1:]] == [r.key for r in COMPARISON_ROWS]

    assert {"TSR_diverged_as_fall_mean", "TSR_se", "TSR_se_paper", "TSR_run_sd", "z_TSR", "z_ADT",
            "num_diverged"} <= set(rows[0])
    assert float(rows[1][rows[0].index("z_TSR")]) == pytest.approx(z)
    paired_csv = list(csv.reader(line for line in open(paths["paired_csv"]) if not line.startswith("#")))
    assert paired_csv[0][:5] == ["a", "b", "what", "TSR_delta", "TSR_ci95_low"] and len(paired_csv) == 1 + 8
    assert float(paired_csv[2][3]) == pytest.approx(delta)

    data = json.load(open(paths["json"]))
    assert data["header"] == HEADER
    assert [r["key"] for r in data["rows"]] == [r.key for r in COMPARISON_ROWS]
    assert data["rows"][5]["summary"] is None
    assert data["rows"][0]["versus_paper"]["TSR"]["z"] == pytest.approx(z)
    assert data["rows"][0]["versus_paper"]["ADT"] is None and len(data["paired"]) == 8

    with pytest.raises(ValueError):
        write_comparison(results, str(tmp_path), {"card": "x"})
    assert "Paper" in comparison_markdown({}, HEADER)


def _table_run(tmp_path, name, flag, rows, **settings):
    """The parsed comparison.json of a `--table` run that evaluated `rows` with checkpoint `flag`."""
    header = {"card": "cpu", "command": f"evaluate.py --table --{flag} {name}", "protocol": "paper",
              "num_envs": 256, "steps": 1500, "seed": 1, "quick": False, **settings,
              "checkpoints": {flag: {"path": f"/runs/{name}/model_9.pt", "task": name}}}
    results = {key: _summary(i) for i, key in enumerate(rows)}
    return json.load(open(write_comparison(results, str(tmp_path / name), header)["json"]))


def test_merged_tables_are_one_comparison(tmp_path):
    combined = _table_run(tmp_path, "nord", "combined", ["combined", "combined_rd", "combined_full"])
    baseline = _table_run(tmp_path, "ego", "baseline", ["baseline"])
    results, header = merge_comparisons({"a.json": combined, "b.json": baseline}, "evaluate.py --merge a b")
    assert sorted(results) == ["baseline", "combined", "combined_full", "combined_rd"]
    assert results["baseline"] == baseline["rows"][0]["summary"]
    assert header["command"] == "evaluate.py --merge a b" and header["num_envs"] == 256
    assert [s["command"] for s in header["merged_from"]] == ["evaluate.py --table --combined nord",
                                                            "evaluate.py --table --baseline ego"]
    assert sorted(header["checkpoints"]) == ["baseline", "combined"]
    written = write_comparison(results, str(tmp_path / "merged"), header)
    md = open(written["md"]).read()
    assert f"| {results['baseline']['overall']['TSR']['mean']:.1f} / 61.0 |" in md and "merged_from" in md
    # a merged table grows by merging new rows into it, and keeps the commands that evaluated them
    merged = json.load(open(written["json"]))
    remote = _table_run(tmp_path, "exo", "remote_only", ["remote_only", "remote_only_rd"])
    grown, grown_header = merge_comparisons({"merged.json": merged, "f.json": remote}, "evaluate.py --merge m f")
    assert sorted(grown) == ["baseline", "combined", "combined_full", "combined_rd", "remote_only", "remote_only_rd"]
    assert [s["command"] for s in grown_header["merged_from"]] == [
        "evaluate.py --table --combined nord", "evaluate.py --table --baseline ego",
        "evaluate.py --table --remote_only exo"]

    with pytest.raises(ValueError, match="row combined is in both a.json and c.json"):
        merge_comparisons({"a.json": combined, "c.json": combined}, "")
    other_seed = _table_run(tmp_path, "ego2", "baseline", ["baseline"], seed=2)
    with pytest.raises(ValueError, match="seed = 2 but a.json has 1"):
        merge_comparisons({"a.json": combined, "d.json": other_seed}, "")
    other_rows = _table_run(tmp_path, "nord2", "combined", [])
    with pytest.raises(ValueError, match="combined is /runs/nord/model_9.pt in one comparison and /runs/nord2"):
        merge_comparisons({"a.json": combined, "e.json": other_rows}, "")


def test_seed_spread_reads_each_row_across_the_seeds(tmp_path):
    tables = {}
    for seed, tsr in ((2, 50.0), (1, 40.0), (3, 60.0)):
        table = _table_run(tmp_path, f"ego_s{seed}", "baseline", ["baseline"], seed=seed)
        table["rows"][0]["summary"]["overall"]["TSR"]["mean"] = tsr
        table["header"]["checkpoints"]["baseline"]["path"] = "/runs/ego/model_9.pt"  # one model, three seeds
        tables[f"s{seed}.json"] = table
    spread, header = seed_spread(tables, "evaluate.py --seed_spread s1 s2 s3")
    tsr = spread["baseline"]["TSR"]
    assert header["seeds"] == tsr["seeds"] == [1, 2, 3] and tsr["per_seed"] == [40.0, 50.0, 60.0]
    assert tsr["mean"] == pytest.approx(50.0) and tsr["std"] == pytest.approx(10.0)  # sample std
    assert (tsr["min"], tsr["max"], tsr["paper"]) == (40.0, 60.0, 61.02)
    assert sorted(spread) == ["baseline"]  # rows no seed evaluated are left out
    assert [s["seed"] for s in header["sources"]] == [1, 2, 3]
    md = open(write_seed_spread(spread, str(tmp_path / "spread"), header)["md"]).read()
    assert "| Baseline (Onboard-only vision) |  | 40.0 | 50.0 | 60.0 | 50.0 ± 10.0 | 20.0 | **61.0** |" in md

    with pytest.raises(ValueError, match="at least two"):
        seed_spread({"s1.json": tables["s1.json"]}, "")
    with pytest.raises(ValueError, match="seed 1 is in both"):
        seed_spread({"a.json": tables["s1.json"], "b.json": tables["s1.json"]}, "")
    reference = _table_run(tmp_path, "ego_ref", "baseline", ["baseline"], seed=4, protocol="reference")
    with pytest.raises(ValueError, match="protocol = 'reference' but s1.json has 'paper'"):
        seed_spread({"s1.json": tables["s1.json"], "r.json": reference}, "")
    other = _table_run(tmp_path, "ego_other", "baseline", ["baseline"], seed=5)
    other["header"]["checkpoints"]["baseline"]["path"] = "/runs/other/model_9.pt"
    with pytest.raises(ValueError, match="different checkpoints"):
        seed_spread({"s1.json": tables["s1.json"], "o.json": other}, "")


def test_seed_spread_shows_a_seed_without_a_rows_value_as_missing(tmp_path):
    """Tables of some rows each, as --merge takes them: a row a seed did not evaluate, or whose mean is null
    there (no finished episode), reads "—" in that seed's column and in the row's spread, as the merged
    table shows a missing value; a row no seed evaluated stays out. evaluate.py writes it, no TypeError."""
    from legged_gym.scripts import evaluate

    folders = []
    for seed, rows in ((1, ["combined", "combined_rd"]), (2, ["combined"]), (3, ["combined", "combined_rd"])):
        name = f"nord_s{seed}"
        table = _table_run(tmp_path, name, "combined", rows, seed=seed)
        table["header"]["checkpoints"]["combined"]["path"] = "/runs/nord/model_9.pt"  # one model, three seeds
        if seed == 3:
            next(r for r in table["rows"] if r["key"] == "combined")["summary"]["overall"]["MXD"]["mean"] = None
        (tmp_path / name / "comparison.json").write_text(json.dumps(table))
        folders.append(str(tmp_path / name))
    written = evaluate.main(["--seed_spread", *folders, "--out", str(tmp_path / "spread")])["seed_spread"]
    spread = json.load(open(written["json"]))["rows"]
    assert sorted(spread) == ["combined", "combined_rd"]
    tsr, mxd, rd = spread["combined"]["TSR"], spread["combined"]["MXD"], spread["combined_rd"]["TSR"]
    assert None not in tsr["per_seed"] and tsr["std"] == pytest.approx(0.0)  # the same summary under each seed
    assert mxd["per_seed"][2] is None and rd["per_seed"][1] is None
    assert all(m[k] is None for m in (mxd, rd) for k in ("mean", "std", "min", "max"))
    md = open(written["md"]).read()
    first, second = mxd["per_seed"][:2]
    assert f"| Combined vision |  | {first:.2f} | {second:.2f} | — | — | — | 0.93 |" in md
    assert f"| Combined vision | ✓ | {rd['per_seed'][0]:.1f} | — | {rd['per_seed'][2]:.1f} | — | — | 28.2 |" in md


def test_rs_grid_shape(tmp_path):
    results = _grid_results()
    del results[(0.5, 0.5)]
    paths = write_rs_grid(results, str(tmp_path), HEADER)
    data = json.load(open(paths["json"]))
    for metric in ("TSR", "MXD"):
        for stat in GRID_STATS:
            grid = np.array(data[metric][stat], dtype=float)  # None → nan
            assert grid.shape == (6, 6)
            if stat == "run_sd":  # single runs: no run-to-run SD
                assert np.isnan(grid).all()
            else:
                assert np.isnan(grid[5, 5]) and np.isfinite(grid[:5]).all()
        # each cell against its model's R_s^e = 0 cell, paired over the tiles; none for the R_s^e = 0 column
        delta = np.array(data["vs_e0"][metric]["delta"], dtype=float)
        assert np.isnan(delta[:, 0]).all() and np.isnan(delta[5, 5]) and np.isfinite(delta[:5, 1:]).all()
        expected = results[(0.2, 0.3)]["overall"][metric]["mean"] - results[(0.2, 0.0)]["overall"][metric]["mean"]
        assert delta[2, 3] == pytest.approx(expected)
        low, mean, high = (np.array(data[metric][s], dtype=float)[:5] for s in ("ci_low", "mean", "ci_high"))
        assert (low <= mean + 1e-9).all() and (mean <= high + 1e-9).all()
        assert data[metric]["ci_low"][1][2] == results[(0.1, 0.2)]["overall"][metric]["ci95"][0]
    assert data["rs_train"] == list(R_S_VALUES)
    assert len(data["cells"]) == 35 and data["cells"][0]["summary"]["overall"]["TSR"] == \
        results[(0.0, 0.0)]["overall"]["TSR"]
    with open(paths["csv"]) as f:
        lines = [line for line in f if not line.startswith("#")]
    assert len(lines) == 1 + 36 and "TSR_ci_low" in lines[0].split(",")
    md = open(paths["md"]).read().splitlines()
    assert [line.startswith("## ") and "mean [95% interval]" in line for line in md].count(True) == 2
    assert [line.startswith("## ") and "minus its model's R_s^e = 0 cell" in line for line in md].count(True) == 2
    body = [line for line in md if line[:3] == "| 0"]  # one line per R_s^t, in each of the four tables
    assert [line[2:5] for line in body] == [f"{t:.1f}" for t in R_S_VALUES] * 4
    assert body[12].split(" | ")[1] == "—" and body[12 + 2].split(" | ")[4].startswith(f"{delta_tsr(results):+.1f} [")
    body = body[:12]
    assert all(line.count(" | ") == 6 for line in body) and body[-1].endswith("| — |")
    tsr = results[(0.0, 0.1)]["overall"]["TSR"]
    assert f"| {tsr['mean']:.1f} [{tsr['ci95'][0]:.1f}, {tsr['ci95'][1]:.1f}] |" in body[0]


def delta_tsr(results) -> float:
    """TSR of cell (0.2, 0.3) minus that of (0.2, 0.0)."""
    return results[(0.2, 0.3)]["overall"]["TSR"]["mean"] - results[(0.2, 0.0)]["overall"]["TSR"]["mean"]


def _grid_run(tmp_path, name, rows, **settings):
    """The parsed rs_grid.json of an `--rs_grid` run of the models at the R_s^t of `rows`."""
    header = {"card": "cpu", "command": f"evaluate.py --rs_grid {name}", "protocol": "reference", "num_envs": 96,
              "steps": 1500, "seed": 1, "quick": False, "sphere_law": "reference", **settings,
              "checkpoints": {f"R_s^t={t:.1f}": {"path": f"/runs/{name}{t}/model_9.pt"} for t in rows}}
    results = {cell: summary for cell, summary in _grid_results().items() if cell[0] in rows}
    return json.load(open(write_rs_grid(results, str(tmp_path / name), header)["json"]))


def test_merged_grids_are_one_grid(tmp_path):
    first, second = _grid_run(tmp_path, "a", [0.0, 0.3]), _grid_run(tmp_path, "b", [0.1])
    results, header = merge_rs_grids({"a.json": first, "b.json": second}, "evaluate.py --merge a b")
    assert sorted(results) == [(t, e) for t in (0.0, 0.1, 0.3) for e in R_S_VALUES]
    assert results[(0.1, 0.2)] == second["cells"][2]["summary"]
    assert results[(0.1, 0.2)]["overall"]["TSR"] == _grid_results()[(0.1, 0.2)]["overall"]["TSR"]
    assert sorted(header["checkpoints"]) == ["R_s^t=0.0", "R_s^t=0.1", "R_s^t=0.3"]
    assert header["protocol"] == "reference" and len(header["merged_from"]) == 2
    with pytest.raises(ValueError, match=r"cell R_s\^t = 0.1, R_s\^e = 0.0 is in both b.json and c.json"):
        merge_rs_grids({"b.json": second, "c.json": second}, "")
    with pytest.raises(ValueError, match="protocol = 'paper' but a.json has 'reference': not one grid"):
        merge_rs_grids({"a.json": first, "d.json": _grid_run(tmp_path, "d", [0.2], protocol="paper")}, "")
    old = {k: v for k, v in second.items() if k != "cells"}
    with pytest.raises(ValueError, match="old.json keeps no per-cell summaries"):
        merge_rs_grids({"a.json": first, "old.json": old}, "")


def test_cli_merges_grids_and_plots_them_against_the_displacement(tmp_path, capsys):
    from legged_gym.scripts import evaluate

    _grid_run(tmp_path, "a", [0.0, 0.3]), _grid_run(tmp_path, "b", [0.1])
    written = evaluate.main(["--merge", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "ab")])
    merged = json.load(open(written["merged"]["json"]))
    assert len(merged["cells"]) == 18 and merged["header"]["protocol"] == "reference"
    assert os.path.getsize(written["merged"]["png_displacement"]) > 1000
    _grid_run(tmp_path, "p", [0.0], protocol="paper", sphere_law="paper")
    path = evaluate.main(["--rs_displacement", str(tmp_path / "ab"), str(tmp_path / "p" / "rs_grid.json"),
                          "--out", str(tmp_path / "both")])["rs_displacement"]
    assert os.path.getsize(path) > 1000 and "against the mean displacement" in capsys.readouterr().out
    _table_run(tmp_path, "nord", "combined", ["combined"])
    with pytest.raises(SystemExit, match="tables and grids given together"):
        evaluate.main(["--merge", str(tmp_path / "ab"), str(tmp_path / "nord")])
    with pytest.raises(SystemExit, match="nord/comparison.json is not an R_s grid"):
        evaluate.main(["--rs_displacement", str(tmp_path / "nord" / "comparison.json")])


def test_plots_write_png(tmp_path):
    from torch.utils.tensorboard import SummaryWriter

    from legged_gym.eval import plots

    results = _grid_results()
    for path in plots.plot_rs(results, str(tmp_path / "rs")).values():
        assert path.endswith(".png") and (tmp_path / "rs" / path.split("/")[-1]).stat().st_size > 1000
    both_laws = {"paper": (results, "paper"), "reference": (results, "reference")}
    path = plots.plot_rs_displacement(both_laws, str(tmp_path / "rs" / "rs_displacement.png"))
    assert os.path.getsize(path) > 1000

    runs = {}
    for name in ("a", "b"):
        run_dir = tmp_path / "runs" / name
        with SummaryWriter(str(run_dir)) as w:
            for it in range(150):
                w.add_scalar("Train/mean_reward", it * 0.1, it)
                w.add_scalar("Episode/terrain_level", it % 10, it)
        runs[name] = str(run_dir)
    png, out_csv = tmp_path / "curve.png", tmp_path / "curve.csv"
    scalars = {name: plots.read_scalars(run_dir) for name, run_dir in runs.items()}
    plots.plot_training_curves(scalars, str(png), str(out_csv))
    assert png.stat().st_size > 1000
    rows = list(csv.reader(open(out_csv)))
    assert rows[0] == ["run", "step", "value", "moving_average_100"] and len(rows) == 1 + 2 * 150
    assert float(rows[150][3]) == pytest.approx(np.mean(np.arange(50, 150) * 0.1), rel=1e-5)  # run a, step 149

    written = plots.export_scalars(scalars["a"], "a", str(tmp_path / "export"))
    assert set(written) == {"Train/mean_reward", "Episode/terrain_level"}  # tags not logged are skipped
    for csv_path, png_path in written.values():
        assert (tmp_path / "export" / png_path.split("/")[-1]).stat().st_size > 1000
        assert len(open(csv_path).read().splitlines()) == 151
    with pytest.raises(KeyError):
        plots.plot_training_curves(scalars, str(png), str(out_csv), tag="Loss/adaptation")


def test_moving_average_partial_window():
    from legged_gym.eval.plots import moving_average

    np.testing.assert_allclose(moving_average([1.0, 3.0, 5.0, 7.0], window=2), [1.0, 2.0, 4.0, 6.0])


def test_curves_read_xz_compressed_event_files_as_the_plain_ones(tmp_path):
    """The training legs under results/curves/ are committed with their event files xz-compressed: a folder
    of compressed files, alone or in a chain beside a plain one, reads as its plain original."""
    import lzma

    from torch.utils.tensorboard import SummaryWriter

    from legged_gym.eval import plots

    for name, (lo, hi) in {"plain": (0, 12), "leg2": (12, 20)}.items():
        with SummaryWriter(str(tmp_path / name)) as w:
            for it in range(lo, hi):
                w.add_scalar("Loss/action", 1.0 / (it + 1), it)
                w.add_scalar("Episode/terrain_level", it % 3, it)
    packed = tmp_path / "packed"
    packed.mkdir()
    for event_file in (tmp_path / "plain").iterdir():
        (packed / (event_file.name + ".xz")).write_bytes(lzma.compress(event_file.read_bytes()))
    plain, compressed = plots.read_scalars(str(tmp_path / "plain")), plots.read_scalars(str(packed))
    assert set(plain) == set(compressed) == {"Loss/action", "Episode/terrain_level"}
    for tag in plain:
        for a, b in zip(plain[tag], compressed[tag]):
            np.testing.assert_array_equal(a, b)
    steps, values = plots.read_scalars([str(packed), str(tmp_path / "leg2")])["Loss/action"]
    np.testing.assert_array_equal(steps, np.arange(20))
    np.testing.assert_allclose(values, 1.0 / (np.arange(20) + 1), rtol=1e-6)
    name = next(packed.iterdir()).name
    (packed / name).write_bytes((packed / name).read_bytes()[:40])  # cut short, as by an interrupted copy
    with pytest.raises(ValueError, match="not a whole xz-compressed event file"):
        plots.read_scalars(str(packed))


def test_curves_of_a_cut_event_file_warn_and_read_its_whole_records(tmp_path, capsys):
    """A plain event file cut inside a record (a run still writing, a copy cut short) read silently as a
    shorter run: now a warning names it and the scalars before the cut are read."""
    from torch.utils.tensorboard import SummaryWriter

    from legged_gym.eval import plots

    with SummaryWriter(str(tmp_path / "run")) as w:
        for it in range(10):
            w.add_scalar("Loss/action", float(it), it)
    event_file = next((tmp_path / "run").iterdir())
    assert plots.cut_record_bytes(str(event_file)) == 0
    whole = event_file.read_bytes()
    event_file.write_bytes(whole[:-7])  # inside the last record
    steps, values = plots.read_scalars(str(tmp_path / "run"))["Loss/action"]
    np.testing.assert_array_equal(steps, np.arange(9))
    warning = capsys.readouterr().err
    assert f"warning: {event_file} ends in a cut record" in warning and "read up to the last whole one" in warning
    event_file.write_bytes(whole)
    plots.read_scalars(str(tmp_path / "run"))
    assert "warning" not in capsys.readouterr().err


def test_last_readings_leave_out_the_episodes_after_a_resume():
    """Every env restarts its episode at a resume, so goals reached drops to ~1% and climbs back over about
    an episode and a half (the released-law legs). The last-10 readings leave out two episode lengths after
    each later leg's start, read from the legs' config.json files, and say which iterations they averaged."""
    from legged_gym.eval import plots
    from legged_gym.runs.checkpoints import episode_iterations, leg_starts, resume_chain

    steps = np.arange(60)
    goals = np.where(steps < 40, 0.8, np.minimum(0.8, 0.01 + 0.1 * (steps - 40)))
    ones = (steps, np.ones(60))
    scalars = {"Perf/collection_time": ones, "Perf/learning_time": ones, "Perf/total_fps": ones,
               "Episode/goals_reached": (steps, goals)}
    assert plots.training_cost(scalars)["last_10"]["Episode/goals_reached"] == pytest.approx(0.8)
    settled = plots.training_cost(scalars, [40], 5.0)  # 10 iterations left out: 40-49
    assert settled["last_10_iterations"] == [50, 59] and settled["last_10"]["Episode/goals_reached"] == 0.8
    short_leg = plots.training_cost(scalars, [55], 5.0)  # a last leg too short to settle: the 10 before it
    assert short_leg["last_10_iterations"] == [45, 54]
    assert plots.training_cost({**scalars, "Episode/goals_reached": (steps, steps)}, [55], 5.0)[
        "last_10"]["Episode/goals_reached"] == pytest.approx(49.5)

    legs = os.path.join(LEGGED_GYM_ROOT_DIR, "results", "curves", "released_legs")
    chain = resume_chain(os.path.join(legs, "Dec25_00-54-14_released_exob"))
    assert [os.path.basename(leg) for leg in chain] == ["Dec25_00-48-58_released_exo", "Dec25_00-54-14_released_exob"]
    assert leg_starts(chain) == [135]  # resumed from model_134.pt
    assert episode_iterations(chain[-1]) == pytest.approx(20.0 / 0.02 / 120)  # 20 s episodes, 120 steps of 20 ms

def test_curves_follow_a_resumed_run(tmp_path):
    """A run resumed twice (each in its own folder, its config.json naming the checkpoint it resumed
    from, as written on another machine) reads as one curve; an overlapping step keeps the later run."""
    from torch.utils.tensorboard import SummaryWriter

    from legged_gym.eval import plots
    from legged_gym.runs.checkpoints import resume_chain

    exp = tmp_path / "logs" / "teacher"
    spans = {"Dec13_a": (0, 10, None), "Dec13_b": (9, 20, "/elsewhere/teacher/Dec13_a/model_9.pt"),
             "Dec13_c": (20, 30, str(exp / "Dec13_b" / "model_19.pt"))}
    for name, (lo, hi, parent) in spans.items():
        with SummaryWriter(str(exp / name)) as w:
            for it in range(lo, hi):
                w.add_scalar("Train/mean_reward", it + (0.5 if name == "Dec13_b" else 0.0), it)
        (exp / name / "config.json").write_text(json.dumps({"task": "t", "resumed_from": parent}))
    chain = resume_chain(str(exp / "Dec13_c"))
    assert chain == [str(exp / n) for n in ("Dec13_a", "Dec13_b", "Dec13_c")]
    steps, values = plots.read_scalars(chain)["Train/mean_reward"]
    np.testing.assert_array_equal(steps, np.arange(30))
    assert values[9] == 9.5 and values[8] == 8.0 and values[25] == 25.0
    assert resume_chain(str(exp / "Dec13_a")) == [str(exp / "Dec13_a")]

    # Resumed from a copy in pretrained/ (checkpoint and config, no events): traced to the run that wrote it.
    copy = tmp_path / "pretrained" / "teacher"
    copy.mkdir(parents=True)
    (copy / "config.json").write_text((exp / "Dec13_c" / "config.json").read_text())
    (copy / "model_29.pt").write_bytes(b"")
    (exp / "Dec13_c" / "model_29.pt").write_bytes(b"")
    with SummaryWriter(str(exp / "Dec13_d")) as w:
        w.add_scalar("Train/mean_reward", 30.0, 30)
    (exp / "Dec13_d" / "config.json").write_text(json.dumps({"task": "t", "resumed_from": str(copy / "model_29.pt")}))
    assert resume_chain(str(exp / "Dec13_d")) == [str(exp / n) for n in ("Dec13_a", "Dec13_b", "Dec13_c", "Dec13_d")]


def test_teacher_check_marks_each_target():
    """MXD ≥ 0.8 and TSR ≥ 70 % on gap and on step; a NaN (no finished episode) is a miss."""
    from legged_gym.eval.tables import teacher_check_rows, write_teacher_check

    def summary(mxd, tsr):
        return {"overall": {"MXD": {"mean": mxd, "std": 0.1}, "TSR": {"mean": tsr, "std": 40.0}, "num_episodes": 9}}

    rows = teacher_check_rows({"gap": summary(0.8, 70.0), "step": summary(0.79, float("nan"))})
    assert [(r["terrain"], r["difficulty"], r["MXD_met"], r["TSR_met"]) for r in rows] == [
        ("gap", 0.5, True, True), ("step", 0.5, False, False)]
    header = {"card": "cpu", "checkpoints": {}, "command": "test"}
    import tempfile
    with tempfile.TemporaryDirectory() as out:
        written = write_teacher_check({"gap": summary(0.9, 80.0), "step": summary(0.85, 75.0)}, out, header)
        assert written["passed"]
        written = write_teacher_check({"gap": summary(0.9, 80.0), "step": summary(0.85, 65.0)}, out, header)
        md = open(written["md"]).read()
        assert not written["passed"] and "65.00 % ✗" in md and "not met" in md


# ---- the released code's quantities and the intervals ---------------------------------------------
def test_reference_mev_is_the_last_thousand_env_steps_of_the_run():
    """Its deque keeps the last 1000 per-env values appended every step: with 300 envs the last 3⅓ steps,
    finished episode or not."""
    T, N = 10, 300
    s = script(T, N)
    s["feet_on_reference_edge"][:, :] = np.arange(T)[:, None]  # step t: every env has t feet on an x-edge
    s["feet_on_reference_edge"][9, :150] = 4  # the last step's first half of the envs: 4 feet
    s["done"][T - 1, :] = True
    ep = record(s)
    window = ep.reference_edge_window
    assert window.shape == (1000,)
    # oldest first: the last 100 envs of step 6, then steps 7, 8 and 9 in env order
    expected = np.concatenate([np.full(100, 6), np.full(300, 7), np.full(300, 8), np.full(150, 4), np.full(150, 9)])
    np.testing.assert_array_equal(window, expected)
    assert metrics.metric(ep, "MEV_reference")[0] == pytest.approx(expected.mean())
    assert math.isnan(metrics.summarize(ep)["per_terrain"]["gap"]["MEV_reference"]["mean"])  # a whole-run quantity
    short = record(script(3, 4))  # fewer values than the window: all of them
    assert short.reference_edge_window.shape == (12,)


def test_reference_tsr_equals_ours_up_to_a_thousand_episodes():
    s = script(2, 600)
    s["done"][:, :] = True
    s["failed"][:, :200] = True  # 400 of 1200 episodes fail
    ep = record(s)
    assert metrics.metric(ep, "TSR")[0] == pytest.approx(200 / 3)
    small = record(script(2, 600) | {"done": np.array([[True] * 600, [False] * 600]),
                                     "failed": np.array([[True] * 200 + [False] * 400, [False] * 600])})
    assert metrics.metric(small, "TSR_reference")[0] == pytest.approx(metrics.metric(small, "TSR")[0])  # 600 episodes
    # 1200 ended: the deques keep 1000 ended and all 400 falls → 60 %, not 66.7 %
    assert metrics.metric(ep, "TSR_reference")[0] == pytest.approx(60.0)


def _coverage_benchmark():
    """experiments/bootstrap_coverage.py, which builds the synthetic evaluations."""
    import importlib.util
    import os

    path = os.path.join(os.path.dirname(__file__), "..", "experiments", "bootstrap_coverage.py")
    spec = importlib.util.spec_from_file_location("bootstrap_coverage", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("tile_sd", [0.0, 0.15])
def test_tile_bootstrap_covers_a_known_success_rate(tile_sd):
    """Coverage of the 95% TSR interval over 200 synthetic evaluations of 25 tiles × 10 episodes with a
    known success rate p = 0.7 (with and without a tile effect): near the nominal 95%."""
    synthetic = _coverage_benchmark().synthetic
    rng = np.random.default_rng(7)
    hits = 0
    for trial in range(200):
        ep = synthetic(rng, 25, 10, 0.7, tile_sd)
        low, high = metrics.bootstrap_intervals(ep, resamples=500, seed=trial)["TSR"]
        hits += low <= 70.0 <= high
    assert 0.89 <= hits / 200 <= 0.98


def test_rs_claims_judge_each_cell_by_its_interval():
    from legged_gym.eval.tables import rs_claims

    def cell(mean, low, high):
        return {"overall": {"TSR": {"mean": mean, "ci95": [low, high]}}}

    results = {(0.0, 0.0): cell(90.0, 86.0, 94.0), (0.0, 0.1): cell(28.0, 20.0, 35.0),
               (0.3, 0.0): cell(70.0, 60.0, 78.0), (0.3, 0.5): cell(85.0, 81.0, 89.0)}
    verdicts = {(c["rs_train"], c["rs_eval"]): c["verdict"] for c in rs_claims(results)}
    assert verdicts == {(0.0, 0.0): "holds", (0.0, 0.1): "open", (0.3, 0.0): "fails", (0.3, 0.5): "holds"}
    results[(0.0, 0.1)] = cell(12.0, 5.0, 19.0)
    assert [c["verdict"] for c in rs_claims(results) if c["rs_eval"] == 0.1] == ["holds"]


# ---- repeated runs and the statistics against the paper and within a table ---------------------------
def _episodes(tile, failed, reward=None) -> "metrics.EpisodeSet":
    """An EpisodeSet of finished episodes on `tile` (hurdle tiles), failed or not, with no goal or spell."""
    from legged_gym.eval.episodes import EpisodeSet

    n = len(tile)
    zeros = np.zeros(n)
    return EpisodeSet(reward_sum=zeros if reward is None else np.asarray(reward, float),
                      failed=np.asarray(failed, bool), goal_index=np.zeros(n, int),
                      terrain_type=np.full(n, int(TerrainType.HURDLE)), length_steps=np.ones(n, int),
                      time_since_change=zeros, tile=np.asarray(tile), edge_contacts=np.zeros(n, int),
                      edge_contacts_sq=np.zeros(n, int), spell_sum=zeros, spell_sq=zeros,
                      spell_count=np.zeros(n, int), spell_duration=zeros[:0], num_unfinished=0, dt=DT)


def test_z_score_against_the_paper():
    assert metrics.z_score(60.0, 3.0, 52.0, 4.0) == pytest.approx(1.6)  # 8 / √(9 + 16)
    assert metrics.z_score(40.0, 6.0, 48.0, 8.0) == pytest.approx(-0.8)
    assert math.isnan(metrics.z_score(60.0, None, 52.0, 4.0)) and math.isnan(metrics.z_score(60.0, 0.0, 52.0, 0.0))


def test_runs_pool_their_episodes_and_give_a_run_to_run_sd():
    """Three runs on tiles 0–3 succeed in 2, 3 and 4 of their 4 episodes: pooled TSR 75 %, runs 50 / 75 / 100,
    run-to-run SD 25; the pooled std is the 0/100 indicator's over the 12 episodes; the order of the runs is
    immaterial; runs of other tiles or of one env seed do not pool."""
    outcomes = ([True, False, True, False], [False, False, True, False], [False] * 4)
    runs = [metrics.run_stats(_episodes([0, 1, 2, 3], failed, reward=[k] * 4), env_seed=1 + 1000 * k, terrain_seed=1)
            for k, failed in enumerate(outcomes)]
    summary = metrics.summarize_runs(runs)
    tsr = summary["overall"]["TSR"]
    assert tsr["mean"] == 75.0 and tsr["per_run"] == [50.0, 75.0, 100.0] and tsr["run_sd"] == pytest.approx(25.0)
    assert tsr["std"] == pytest.approx(100 * math.sqrt(0.75 * 0.25))
    assert summary["overall"]["AER"]["mean"] == pytest.approx(1.0) and summary["overall"]["AER"]["run_sd"] == 1.0
    assert summary["num_runs"] == 3
    assert (summary["overall"]["num_episodes"], summary["overall"]["num_tiles"]) == (12, 4)
    assert json.dumps(metrics.summarize_runs(runs[::-1])) == json.dumps(summary)  # NaN ≠ NaN in a dict compare
    with pytest.raises(ValueError, match="different tiles"):
        metrics.summarize_runs([runs[0], {**runs[1], "terrain_seed": 2}])
    with pytest.raises(ValueError, match="distinct env seeds"):
        metrics.summarize_runs([runs[0], runs[0]])


def test_se_at_the_papers_design_is_a_runs_own_se_over_25_tiles():
    """se_paper draws 25 of each run's tiles: for one run of 25 tiles it is the run's own SE; for two runs the
    root mean square of their SEs, while the pooled SE shrinks only with the within-tile noise."""
    rng = np.random.default_rng(0)
    tile = np.repeat(np.arange(25), 10)
    rate = np.repeat(rng.uniform(0.2, 0.9, 25), 10)
    runs = [metrics.run_stats(_episodes(tile, rng.random(tile.size) > rate), env_seed=s, terrain_seed=1)
            for s in (1, 1001)]
    alone = [metrics.summarize_runs([run])["overall"]["TSR"] for run in runs]
    assert all(a["se_paper"] == a["se"] for a in alone)
    both = metrics.summarize_runs(runs)["overall"]["TSR"]
    assert both["se_paper"] == pytest.approx(math.sqrt((alone[0]["se"] ** 2 + alone[1]["se"] ** 2) / 2))


def test_paired_difference_of_rows_on_the_same_tiles():
    """Row b is row a with one more fall on each tile of 10 episodes: every tile's TSR drops by exactly 10
    points, so the paired interval is the point [−10, −10], while each row's own interval spans the tiles'
    spread (failures 0–8 of 10 by tile)."""
    tile = np.repeat(np.arange(25), 10)
    fails_a = np.concatenate([np.arange(10) < t % 9 for t in range(25)])
    fails_b = np.concatenate([np.arange(10) < t % 9 + 1 for t in range(25)])
    a, b = (metrics.summarize(_episodes(tile, f), env_seed=1, terrain_seed=1) for f in (fails_a, fails_b))
    paired = metrics.paired_difference(b, a, ("TSR", "MXD"))["TSR"]
    assert paired["delta"] == pytest.approx(-10.0) and paired["ci95"] == pytest.approx([-10.0, -10.0])
    assert paired["se"] == pytest.approx(0.0, abs=1e-9)
    low, high = a["overall"]["TSR"]["ci95"]
    assert high - low > 10.0  # the unpaired interval: the tiles' spread
    assert metrics.paired_difference(b, {**a, "runs": [{**a["runs"][0], "terrain_seed": 2}]}) is None
    assert metrics.paired_difference(b, {k: v for k, v in a.items() if k != "runs"}) is None  # an old result


def test_paired_difference_is_unbiased_on_noisy_rows():
    """Two rows of the same success rate on the same 25 tiles (tile rates 0.2–0.9): the paired interval of
    their difference holds 0 in most of 100 trials and is narrower than the difference of their own intervals."""
    rng = np.random.default_rng(1)
    tile = np.repeat(np.arange(25), 10)
    hits, narrower = 0, 0
    for trial in range(100):
        rate = np.repeat(rng.uniform(0.2, 0.9, 25), 10)
        a, b = (metrics.summarize(_episodes(tile, rng.random(tile.size) > rate), env_seed=1, terrain_seed=1)
                for _ in range(2))
        low, high = metrics.paired_difference(a, b, ("TSR",), resamples=300, seed=trial)["TSR"]["ci95"]
        hits += low <= 0.0 <= high
        own = [s["overall"]["TSR"]["ci95"] for s in (a, b)]
        narrower += high - low < (own[0][1] - own[0][0]) + (own[1][1] - own[1][0])
    assert hits >= 88 and narrower == 100


def test_merging_single_runs_of_a_cell_equals_pooling_them(tmp_path):
    """Three single-run tables of the same row (as three --first_run processes write them) merge into the
    summary of the three runs pooled: means, SDs, intervals and SEs, through the JSON files."""
    summaries = []
    for k in range(3):
        rng = np.random.default_rng(k)
        ep = _episodes(np.repeat(np.arange(25), 6), rng.random(150) < 0.4, reward=rng.random(150))
        summaries.append(metrics.summarize(ep, env_seed=1 + 1000 * k, terrain_seed=1) | {"meta": {"wall_s": 1.0}})
    tables = {}
    for k, summary in enumerate(summaries):
        header = {"card": "cpu", "command": f"evaluate.py --table --baseline ego --first_run {k}", "protocol": "paper",
                  "num_envs": 256, "steps": 1500, "seed": 1, "quick": False,
                  "checkpoints": {"baseline": {"path": "/runs/ego/model_9.pt"}}}
        path = write_comparison({"baseline": summary}, str(tmp_path / f"run{k}"), header)["json"]
        tables[path] = json.load(open(path))
    results, header = merge_comparisons(tables, "evaluate.py --merge")
    expected = json.loads(json.dumps(metrics.summarize_runs([run for s in summaries for run in s["runs"]]),
                                     allow_nan=True))
    for block in ("overall", "per_terrain"):
        assert json.dumps(results["baseline"][block]) == json.dumps(expected[block])
    assert results["baseline"]["meta"] == {"wall_s": 3.0, "env_seeds": [1, 1001, 2001]}
    assert len(header["merged_from"]) == 3
    md = open(write_comparison(results, str(tmp_path / "merged"), header)["md"]).read()
    sd = results["baseline"]["overall"]["TSR"]["run_sd"]
    assert "| Baseline (Onboard-only vision) |  | 3 | 450 | 0 | 0 | " in md and f"| {sd:.1f} |" in md


@pytest.mark.parametrize("folder", ["table_gpu_paper", "rs_grid_gpu_paper"])
def test_committed_results_still_merge(folder, tmp_path):
    """A result written before the runs' tile sums were kept merges as before: its numbers unchanged, and
    "—" where a z-score or a paired difference would need the sums."""
    from legged_gym.scripts import evaluate

    source = os.path.join(os.path.dirname(__file__), "..", "results", folder)
    written = evaluate.main(["--merge", source, "--out", str(tmp_path)])["merged"]
    old, new = (json.load(open(p)) for p in (os.path.join(source, os.path.basename(written["json"])), written["json"]))
    if folder.startswith("table"):
        assert [r["summary"]["overall"]["TSR"] for r in new["rows"]] == [r["summary"]["overall"]["TSR"]
                                                                      for r in old["rows"]]
        assert all(v is None or v["z"] is None for r in new["rows"] for v in r["versus_paper"].values())  # null: NaN
        assert all(p["TSR"] is None for p in new["paired"]) and len(new["paired"]) == 10
    else:
        assert new["TSR"]["mean"] == old["TSR"]["mean"] and np.isnan(np.array(new["vs_e0"]["TSR"]["delta"],
                                                                              dtype=float)).all()


def test_committed_tables_still_give_their_seed_spread(tmp_path):
    """--seed_spread of the three committed seed tables reproduces the committed spread, number for number."""
    from legged_gym.scripts import evaluate

    results = os.path.join(os.path.dirname(__file__), "..", "results")
    tables = [os.path.join(results, f"table_gpu_paper{s}") for s in ("", "_seed2", "_seed3")]
    written = evaluate.main(["--seed_spread", *tables, "--out", str(tmp_path)])["seed_spread"]
    committed = json.load(open(os.path.join(results, "table_gpu_paper_seeds", "seed_spread.json")))
    assert json.load(open(written["json"]))["rows"] == committed["rows"]
