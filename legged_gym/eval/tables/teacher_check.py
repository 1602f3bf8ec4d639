"""The teacher check: is the teacher ready to distil (the reproduction issue's targets on gap and step tiles)."""

import os

from legged_gym.eval.tables.core import check_header, finite, md_cell, md_grid, md_header, write_json

# The teacher is ready to distil when, on gap and on step tiles at difficulty 0.5, MXD ≥ 0.8 and
# TSR ≥ 70% (the reproduction issue's target).
TEACHER_CHECK_TILES = (("gap", 0.5), ("step", 0.5))
TEACHER_TARGETS = {"MXD": 0.8, "TSR": 70.0}


def teacher_check_rows(results: dict) -> list[dict]:
    """results: terrain type → summarize() of the teacher on those tiles. One row per terrain with
    each target metric's mean and whether it meets its target (NaN, no finished episode, fails)."""
    rows = []
    for terrain, difficulty in TEACHER_CHECK_TILES:
        overall = results[terrain]["overall"]
        row = {"terrain": terrain, "difficulty": difficulty, "episodes": overall["num_episodes"]}
        for metric, target in TEACHER_TARGETS.items():
            mean = overall[metric]["mean"]
            row[metric] = mean
            row[f"{metric}_met"] = finite(mean) and mean >= target
        rows.append(row)
    return rows


def write_teacher_check(results: dict, out_dir: str, header: dict, stem: str = "teacher_check") -> dict:
    """`<stem>.md` and `.json` in out_dir; returns {"md", "json"} → path and "passed"."""
    check_header(header)
    os.makedirs(out_dir, exist_ok=True)
    rows = teacher_check_rows(results)
    passed = all(row[f"{m}_met"] for row in rows for m in TEACHER_TARGETS)
    targets = ", ".join(f"{m} ≥ {t:g}{' %' if m == 'TSR' else ''}" for m, t in TEACHER_TARGETS.items())
    lines = md_header("Teacher check", header)
    lines += md_grid(["terrain", "difficulty", "episodes", *TEACHER_TARGETS],
                      [[row["terrain"], str(row["difficulty"]), str(row["episodes"])]
                       + [f"{md_cell(m, row[m], None)}{'' if row[f'{m}_met'] else ' ✗'}" for m in TEACHER_TARGETS]
                       for row in rows])
    lines += ["", f"Targets: {targets} on each terrain: {'met' if passed else 'not met'} (✗ marks a miss)."]
    paths = {ext: os.path.join(out_dir, f"{stem}.{ext}") for ext in ("md", "json")}
    with open(paths["md"], "w") as f:
        f.write("\n".join(lines) + "\n")
    write_json(paths["json"], {"header": header, "targets": TEACHER_TARGETS, "rows": rows, "passed": passed,
                                "summaries": results})
    return {**paths, "passed": passed}
