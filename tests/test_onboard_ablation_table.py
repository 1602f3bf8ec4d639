"""experiments/onboard_ablation_table.py: issue 42's table is read from committed files only, and the
committed JSON is what the script makes of them."""

import importlib.util
import json
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMMITTED = os.path.join(ROOT, "results", "onboard_ablation", "gpu_runs", "ablation_table.json")


def _script():
    path = os.path.join(ROOT, "experiments", "onboard_ablation_table.py")
    spec = importlib.util.spec_from_file_location("onboard_ablation_table", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_committed_table_is_rebuilt_from_the_committed_cells_and_legs(tmp_path):
    out = tmp_path / "table.json"
    _script().main(["--out", str(out)])
    with open(out) as f:
        made = json.load(f)
    with open(COMMITTED) as f:
        committed = json.load(f)
    assert {**made, "command": None} == {**committed, "command": None}
    assert (tmp_path / "table.md").is_file()
    for name, row in made["variants"].items():
        for protocol in ("paper", "reference"):
            runs = row[protocol]["tsr"]["per_run"]
            assert len(runs) == 3 and min(runs) <= row[protocol]["tsr"]["mean"] <= max(runs)
        if name == "shipped":
            assert row["training"] is None and row["versus_shipped"] == {"paper": 0.0, "reference": 0.0}
        else:
            assert row["training"]["iterations"] == 235  # the shipped budget, summed over the legs
