"""benchmarks/compare_throughput.py: the ratios of one commit's rounds against the baseline's, and a
folder whose rounds of one tree come from two commits, or whose trees ran on two cards, or whose round
is no benchmark's result, refused in one line instead of pooled or a traceback."""

import importlib.util
import json
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _module():
    spec = importlib.util.spec_from_file_location("compare_throughput",
                                                  os.path.join(ROOT, "benchmarks", "compare_throughput.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _round(folder, tree, k, commit, teacher_fps, device="card"):
    os.makedirs(folder / f"{tree}_{k}", exist_ok=True)
    result = {"benchmark": "train_teacher_ppo", "commit": commit, "device": device, "env_steps_per_s": teacher_fps,
              "collection_env_steps_per_s": 2 * teacher_fps}
    (folder / f"{tree}_{k}" / "train.json").write_text(json.dumps(result))


def test_the_ratio_is_the_mean_of_the_rounds_and_the_spread_the_widest_gap(tmp_path):
    _round(tmp_path, "base", 1, "aaa", 400.0)
    _round(tmp_path, "base", 2, "aaa", 440.0)
    _round(tmp_path, "head", 1, "bbb", 420.0)
    result = _module().compare(str(tmp_path), 0.03)
    row = next(r for r in result["rows"] if r["figure"] == "env_steps_per_s")
    assert (result["commit"], result["baseline_commit"]) == ("bbb", "aaa")
    assert row["ratio"] == pytest.approx(420 / 420) and row["round_spread"] == pytest.approx(40 / 420)
    assert result["all_within"]


def test_rounds_of_two_commits_in_one_tree_are_refused(tmp_path):
    _round(tmp_path, "base", 1, "aaa", 400.0)
    _round(tmp_path, "head", 1, "bbb", 400.0)
    _round(tmp_path, "head", 2, "ccc", 300.0)
    with pytest.raises(SystemExit, match="head rounds .* name several commits or cards: bbb on card, ccc on card"):
        _module().compare(str(tmp_path), 0.03)


def test_trees_of_two_cards_a_foreign_round_and_a_zero_rate_are_refused(tmp_path):
    _round(tmp_path / "cards", "base", 1, "aaa", 400.0, device="NVIDIA H100")
    _round(tmp_path / "cards", "head", 1, "bbb", 600.0, device="NVIDIA H200")
    with pytest.raises(SystemExit, match="baseline ran on NVIDIA H100 and this tree on NVIDIA H200"):
        _module().compare(str(tmp_path / "cards"), 0.03)
    _round(tmp_path / "cut", "base", 1, "aaa", 400.0)
    _round(tmp_path / "cut", "head", 1, "bbb", 400.0)
    (tmp_path / "cut" / "head_1" / "stray.json").write_text('{"commit": "bbb"')
    with pytest.raises(SystemExit, match="stray.json is not a benchmark's result"):
        _module().compare(str(tmp_path / "cut"), 0.03)
    (tmp_path / "cut" / "head_1" / "stray.json").write_text('{"commit": "bbb"}')
    with pytest.raises(SystemExit, match="stray.json is not a benchmark's result .KeyError"):
        _module().compare(str(tmp_path / "cut"), 0.03)
    _round(tmp_path / "zero", "base", 1, "aaa", 0.0)
    _round(tmp_path / "zero", "head", 1, "bbb", 400.0)
    with pytest.raises(SystemExit, match="not a positive rate in every round"):
        _module().compare(str(tmp_path / "zero"), 0.03)
    for bad in ("nan", "-1", "1"):
        with pytest.raises(Exception, match="a shortfall in"):
            _module().tolerance_arg(bad)
