"""experiments/paired_cells.py: issue 43's cross-result readings are made from committed files only, the
committed JSON is what the script makes of them, and a cell or a file that is not there is a one-line
error."""

import json
import os
import runpy

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMMITTED = os.path.join(ROOT, "results", "released_laws", "paired_cells.json")
SCRIPT = runpy.run_path(os.path.join(ROOT, "experiments", "paired_cells.py"))


def test_the_committed_readings_are_rebuilt_from_the_committed_results(tmp_path):
    out = tmp_path / "paired.json"
    SCRIPT["main"](["--out", str(out)])
    with open(out) as f:
        made = json.load(f)
    with open(COMMITTED) as f:
        committed = json.load(f)
    assert made["pairs"] == committed["pairs"]
    assert (tmp_path / "paired.md").is_file()
    for pair in made["pairs"]:
        tsr = pair["TSR"]
        assert tsr["delta"] == pytest.approx(tsr["a"] - tsr["b"])
        low, high = tsr["ci95"]
        assert low <= tsr["delta"] <= high
        assert tsr["verdict"] == ("above" if low > 0 else "below" if high < 0 else "open")
        assert len(tsr["per_run"]) == 3  # runs 0-2 of each cell, paired by env seeds


def test_a_cell_or_a_result_that_is_not_there_is_named():
    with pytest.raises(SystemExit, match="holds no cell '0.7/0.1'"):
        SCRIPT["cell_summary"](SCRIPT["GRID"], "0.7/0.1")
    with pytest.raises(SystemExit, match="holds no cell 'combined_rd'"):
        SCRIPT["cell_summary"](SCRIPT["_draw"]("ego20ms_s2", "reference"), "combined_rd")
    with pytest.raises(SystemExit, match="cannot read the result results/none.json"):
        SCRIPT["cell_summary"]("results/none.json", "baseline")


@pytest.mark.parametrize("out, message", [("readings.md", "--out: a .json path"), ("folder.json", "cannot write")])
def test_an_output_that_is_no_json_file_is_a_one_line_error(tmp_path, out, message, capsys):
    (tmp_path / "folder.json").mkdir()
    with pytest.raises(SystemExit) as stop:
        SCRIPT["main"](["--out", str(tmp_path / out)])
    said = f"{stop.value.code} {capsys.readouterr().err}"
    assert message in said and "Traceback" not in said
