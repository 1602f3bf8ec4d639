"""Evaluate trained policies as in the paper's Results section.

    # the comparison table (9 rows): one checkpoint (run folder or model_N.pt) per trained model
    python legged_gym/scripts/evaluate.py --table --baseline RUN --remote_only RUN --combined RUN \\
        --combined_rd RUN [--remote_only_rd RUN]
    # the R_s cross-evaluation: each model at R_s^e = 0.0 … 0.5 m without RD
    python legged_gym/scripts/evaluate.py --rs_grid --rs_models 0.0=RUN 0.1=RUN 0.2=RUN 0.3=RUN 0.4=RUN 0.5=RUN
    # the training-reward figure (moving average over 100 iterations), and per run the curves of
    # reward, terrain level, goals reached and adaptation loss (curves/<label>/<tag>.csv and .png), and
    # each run's GPU-minutes and env-steps/s over its legs (training_cost.json)
    python legged_gym/scripts/evaluate.py --curves RUN [RUN ...]   (or LABEL=RUN)
    # is the teacher ready to distil? gap and step tiles at difficulty 0.5: MXD >= 0.8, TSR >= 70%
    python legged_gym/scripts/evaluate.py --teacher_check TEACHER_RUN
    # one table (or one grid) from --table (--rs_grid) runs made apart, e.g. a model per CPU core,
    # or rows added to a merged one
    python legged_gym/scripts/evaluate.py --merge OUT_A OUT_B [...] --out DIR
    # grids made under different sphere laws against the remote camera's mean actual displacement (m)
    python legged_gym/scripts/evaluate.py --rs_displacement GRID_A GRID_B --out DIR
    # how a table moves with the terrain seed: tables of one protocol run with --seed 1, 2, 3
    python legged_gym/scripts/evaluate.py --seed_spread TABLE_S1 TABLE_S2 TABLE_S3 --out DIR
    # repeated runs: every cell 3 times on the same tiles, or the same made apart and merged
    python legged_gym/scripts/evaluate.py --table --baseline RUN --runs 3
    python legged_gym/scripts/evaluate.py --table --baseline RUN --first_run K --out PART_K   (K = 0, 1, 2)
    python legged_gym/scripts/evaluate.py --merge PART_0 PART_1 PART_2 --out DIR
    # a probe: the models with a training-config value changed, e.g. the head fed the true base
    # velocity as the released student's is (recorded in every result; such a table merges only with
    # tables of the same --set)
    python legged_gym/scripts/evaluate.py --table --baseline RUN --set student.head_velocity=true

Each evaluation builds the checkpoint's own task (read from the run's config.json) under the protocol
(`--protocol paper`: the paper's text, 256 envs, 1500 steps, training randomisation; `released`: the
released evaluate.py as it runs without --headless, the paper's "256 runs across 25 terrains";
`reference`: the released README's headless command; see legged_gym/eval/protocols.py and
docs/protocols.md), drives it with the deployable policy and writes Markdown, CSV and JSON (with the
card, the checkpoints' training budgets and this command) to --out (default results/, results/quick/
with --quick). `--runs N` evaluates every cell N times on the same tiles (--seed) with the env seeds of
runs --first_run … --first_run + N − 1 and reports the pooled episodes' means and tile-bootstrap
intervals, the run-to-run SD, z-scores against the paper and paired differences within a table; runs
made apart (one --first_run each) merge into the same numbers. `--quick` keeps the code path with 8
envs, 100 steps and 1 s episodes (so that episodes end and every metric has a value) for CPU smoke runs.
The row models: --baseline (onboard-only), --remote_only (its RD row uses --remote_only_rd if given,
e.g. a remote-only policy trained with RD), --combined (trained without RD; evaluated without RD, with
RD and fully disconnected), --combined_rd (trained with RD; same three).
"""

import argparse
import json
import os
import shlex
import sys

import warp as wp

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.eval.plots import (REWARD_TAG, export_scalars, plot_rs, plot_rs_displacement, plot_training_curves,
                                   chain_cost, read_scalars)
from legged_gym.eval.protocols import PROTOCOLS, QUICK, get_protocol, quick
from legged_gym.eval.runner import Rollouts, check_loads, device_card, evaluate, one_line
from legged_gym.eval.tables import (COMPARISON_ROWS, R_S_VALUES, TEACHER_CHECK_TILES, check_grid, check_source_header,
                                   check_table, merge_comparisons, grid_results, merge_rs_grids, seed_spread,
                                   write_comparison, write_rs_grid, write_seed_spread, write_teacher_check)
from legged_gym.runs import Condition, Evaluation
from legged_gym.runs.checkpoints import resume_chain, trained_sphere_radius
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.config import assignment_text
from legged_gym.utils.outputs import check_folder, is_folder_name

SCRIPT = "legged_gym/scripts/evaluate.py"
# Row model flag → (help, tasks whose checkpoints fit it).
ROW_MODELS = {
    "baseline": ("onboard-only baseline", ("go2_multiview_ego",)),
    "remote_only": ("remote-only vision", ("go2_multiview_exo", "go2_multiview_exo_rd")),
    "remote_only_rd": ("remote-only vision for its RD row (default: --remote_only)",
                       ("go2_multiview_exo", "go2_multiview_exo_rd")),
    "combined": ("combined vision trained without RD", ("go2_multiview_nord",)),
    "combined_rd": ("combined vision trained with RD", ("go2_multiview",)),
}
RS_TASKS = ("go2_multiview", "go2_multiview_nord")  # the R_s models are combined-vision policies
TEACHER_TASKS = ("go2_parkour_teacher",)


def evaluate_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__,
                                allow_abbrev=False)
    p.add_argument("--device", type=cli._device, default=cli.default_device(), help="cpu or cuda[:N]")
    p.add_argument("--seed", type=cli._seed,
                   help="the tiles' seed, and the first run's env seed (default: the protocol's)")
    p.add_argument("--runs", type=cli._positive_int, default=1,
                   help="runs of every cell on the same tiles, each with its own env seed (default 1)")
    p.add_argument("--first_run", type=cli._non_negative_int, default=0,
                   help="index of the first run (its env seed): runs made apart, merged with --merge")
    p.add_argument("--num_envs", type=cli._positive_int,
                   help="parallel runs (default: the protocol's, 8 with --quick)")
    p.add_argument("--steps", type=cli._positive_int,
                   help=f"control steps (default: 1500, {QUICK['steps']} with --quick)")
    p.add_argument("--headless", action="store_true", help="accepted; evaluation never opens a viewer")
    p.add_argument("--protocol", choices=sorted(PROTOCOLS), default="paper")
    p.add_argument("--quick", action="store_true",
                   help=f"CPU smoke run: {QUICK['num_envs']} envs, {QUICK['steps']} steps, "
                        f"{QUICK['episode_length_s']:g} s episodes, results/quick/")
    p.add_argument("--out", help="output folder (default: results/)")
    p.add_argument("--set", dest="assignments", type=cli.assignment, action="append", default=[],
                   metavar="SECTION.KEY=VALUE",
                   help="set a training-config value of every evaluated model before its policy is built, e.g. "
                        "student.head_velocity=true (the released student's true base velocity; a probe, not "
                        "the deployable policy); recorded in the results (repeatable)")
    p.add_argument("--table", action="store_true", help="the comparison of vision configurations (9 rows)")
    for flag, (text, tasks) in ROW_MODELS.items():
        p.add_argument(f"--{flag}", metavar="RUN_OR_PT", help=f"{text}: task {' or '.join(tasks)}")
    p.add_argument("--rs_grid", action="store_true", help="the R_s^t × R_s^e cross-evaluation")
    # The flags of many values take them all when repeated (extend), as a flag given once does.
    p.add_argument("--rs_models", nargs="+", action="extend", metavar="RS=RUN_OR_PT",
                   help="R_s^t (m) = its checkpoint")
    p.add_argument("--curves", nargs="+", action="extend", metavar="[LABEL=]RUN",
                   help="training-reward curves of these runs")
    p.add_argument("--teacher_check", metavar="RUN_OR_PT",
                   help="the teacher on gap and on step tiles at difficulty 0.5 against MXD >= 0.8, TSR >= 70%%")
    p.add_argument("--merge", nargs="+", action="extend", metavar="TABLE_OR_GRID",
                   help="one table from separate --table runs' comparison.json, or one grid from --rs_grid runs' "
                        "rs_grid.json (or their folders; a merged one too), to --out")
    p.add_argument("--rs_displacement", nargs="+", action="extend", metavar="GRID",
                   help="TSR and MXD of these grids (rs_grid.json or folders) against the remote camera's mean "
                        "actual displacement, so grids of both sphere laws read on one scale; to --out")
    p.add_argument("--seed_spread", nargs="+", action="extend", metavar="TABLE",
                   help="the spread across terrain seeds of these tables (comparison.json or folders) of one "
                        "protocol and the same checkpoints, each run with its own --seed; to --out")
    return p


def parse_rs_models(items) -> dict:
    """{R_s^t: checkpoint} from "0.1=RUN" items; R_s^t must be one of the grid's radii."""
    models = {}
    for item in items:
        radius, sep, spec = item.partition("=")
        try:
            rs = round(float(radius), 3)
        except ValueError:
            rs = None
        if not sep or rs is None or not spec:
            raise ValueError(f"--rs_models takes RS=RUN_OR_PT items, got '{item}'")
        if rs not in [round(v, 3) for v in R_S_VALUES]:
            raise ValueError(f"--rs_models: R_s^t {rs} is not one of the grid's {list(R_S_VALUES)}")
        if rs in models:
            raise ValueError(f"--rs_models: R_s^t {rs} given twice")
        models[rs] = spec
    return models


def _validate(args):
    models = {f: getattr(args, f) for f in ROW_MODELS if getattr(args, f) is not None}
    if models and not args.table:
        raise ValueError(f"--{', --'.join(models)} belong to --table")
    actions = args.table or args.rs_grid or args.curves or args.teacher_check
    readers = [f for f in ("merge", "rs_displacement", "seed_spread") if getattr(args, f)]
    if readers and (actions or models or len(readers) > 1):
        raise ValueError(f"--{readers[0]} runs alone: it evaluates nothing")
    if not (actions or readers):
        raise ValueError("nothing to do: pass --table, --rs_grid, --curves, --teacher_check, --merge, "
                         "--rs_displacement or --seed_spread")
    if args.table and not models:
        raise ValueError(f"--table needs at least one of --{', --'.join(ROW_MODELS)}")
    if args.rs_grid != bool(args.rs_models):
        raise ValueError("--rs_grid and --rs_models go together")
    return models


class Invocation:
    """The settings shared by every evaluation of one invocation, and the result header they give."""

    def __init__(self, args, argv):
        proto = quick(get_protocol(args.protocol)) if args.quick else get_protocol(args.protocol)
        self.protocol, self.device = proto, args.device
        self.num_envs = args.num_envs  # None: the protocol's (by the model's cameras)
        self.steps = args.steps or proto.steps
        if args.quick:  # the sizes used: --num_envs and --steps override the smoke run's
            print(f"[evaluate] --quick: {self.num_envs or proto.num_envs} envs, {self.steps} steps, "
                  f"{proto.episode_length_s:g} s episodes (a smoke run: its numbers say nothing of the protocol's)",
                  flush=True)
        self.seed = proto.seed if args.seed is None else args.seed
        default_out = os.path.join(LEGGED_GYM_ROOT_DIR, "results", "quick" if args.quick else "")
        self.out = os.path.normpath(args.out or default_out)
        check_folder(self.out, "--out")
        argv = [checkpoints.recorded_path(a) if os.path.exists(a) else a for a in argv]  # repository paths
        self.runs, self.first_run = args.runs, args.first_run
        self.assignments = tuple(args.assignments)
        self.header = {"card": device_card(args.device), "command": shlex.join(["python", SCRIPT, *argv]),
                       "protocol": args.protocol, "num_envs": self.num_envs or proto.num_envs, "steps": self.steps,
                       "seed": self.seed, "device": args.device, "quick": args.quick,
                       "sphere_law": proto.sphere_law, "runs": args.runs, "first_run": args.first_run}
        if self.assignments:  # a probe's results say so, and merge only with the same probe's
            self.header["assignments"] = [assignment_text(key, value) for key, value in self.assignments]

    def run(self, spec: str, tasks, labels, conditions, tiles=None) -> list[dict]:
        """One summary per Condition of `conditions`, evaluated in one env (a block of worlds each)."""
        evaluation = Evaluation(self.protocol, tuple(conditions), self.num_envs, self.seed, tiles=tiles,
                                assignments=self.assignments)
        rollouts = Rollouts(self.steps, self.device, self.runs, self.first_run, labels[0])
        summaries = evaluate(spec, evaluation, rollouts, expected_tasks=tasks)
        for summary, label in zip(summaries, labels, strict=True):
            print(one_line(summary, label), flush=True)
        return summaries

    def check(self, flag: str, spec: str, tasks) -> dict:
        """runner.check_loads on this device, its errors prefixed by the flag that named the checkpoint."""
        try:
            return check_loads(spec, tasks, self.device, self.assignments)
        except checkpoints.CheckpointError as err:
            raise checkpoints.CheckpointError(f"{flag}: {err}") from err


def recorded(described: dict) -> dict:
    """The header's checkpoints with their paths as results record them (repository-relative)."""
    return {key: {**info, "path": checkpoints.recorded_path(info["path"])} for key, info in described.items()}


def table_groups(paths: dict) -> dict:
    """Checkpoint path → (the first flag naming it, its table rows in order), from row flag → path:
    every row of one checkpoint is evaluated in one env (the remote-only model's two rows, without
    --remote_only_rd, are one group)."""
    groups = {}
    for row in COMPARISON_ROWS:
        flag = "remote_only_rd" if row.key == "remote_only_rd" else row.policy
        if flag in paths:
            groups.setdefault(paths[flag], (flag, []))[1].append(row)
    return groups


def run_table(ev: Invocation, models: dict) -> dict:
    """The comparison table's rows whose model was given; the writer's paths."""
    if "remote_only" in models:
        models.setdefault("remote_only_rd", models["remote_only"])
    described = {flag: ev.check(f"--{flag}", spec, ROW_MODELS[flag][1]) for flag, spec in models.items()}
    results = {}
    for path, (flag, rows) in table_groups({flag: info["path"] for flag, info in described.items()}).items():
        conditions = [Condition(row.dropout.value) for row in rows]
        summaries = ev.run(path, ROW_MODELS[flag][1], [r.key for r in rows], conditions)
        results.update({row.key: summary for row, summary in zip(rows, summaries, strict=True)})
    paths = write_comparison(results, ev.out, {**ev.header, "checkpoints": recorded(described)})
    print(f"[evaluate] table: {', '.join(paths.values())}")
    return paths


def run_rs_grid(ev: Invocation, items) -> dict:
    """Each R_s^t model at every R_s^e without RD; the grid files and the two figures."""
    models = parse_rs_models(items)
    described = {rs_t: ev.check(f"--rs_models {rs_t}", spec, RS_TASKS) for rs_t, spec in models.items()}
    for rs_t, info in described.items():
        trained = trained_sphere_radius(info["path"])
        if trained is not None and round(trained, 3) != rs_t:
            print(f"[evaluate] warning: {info['path']} was trained with R_s = {trained} m, listed as R_s^t = {rs_t}")
    results = {}
    for rs_t, info in described.items():
        row = ev.run(info["path"], RS_TASKS, [f"R_s^t {rs_t:.1f}"] * len(R_S_VALUES),
                     [Condition("off", rs_e) for rs_e in R_S_VALUES])
        results.update({(rs_t, rs_e): summary for rs_e, summary in zip(R_S_VALUES, row, strict=True)})
    header = {**ev.header, "checkpoints": recorded({f"R_s^t={rs_t:.1f}": info for rs_t, info in described.items()})}
    return write_grid(results, header, ev.out, "R_s grid")


def grid_law(header: dict) -> tuple[str, str]:
    """(label, sphere law) of a grid from its header; a grid written before the header named its law
    has its protocol's."""
    law = header.get("sphere_law") or get_protocol(header["protocol"]).sphere_law
    return f"{header['protocol']} protocol, {law} law", law


def write_grid(results: dict, header: dict, out: str, what: str) -> dict:
    """The grid's tables, its two figures and the figure against the mean actual displacement."""
    label, law = grid_law(header)
    paths = {**write_rs_grid(results, out, header), **{f"png_{k}": v for k, v in plot_rs(results, out).items()},
             "png_displacement": plot_rs_displacement({label: (results, law)},
                                                      os.path.join(out, "rs_displacement.png"))}
    print(f"[evaluate] {what}: {', '.join(paths.values())}")
    return paths


def run_curves(ev: Invocation, items) -> dict:
    """The training-reward figure and its CSV from the runs' TensorBoard events; a run resumed from
    checkpoints is drawn from all its folders (the chain of `resumed_from` in their config.json)."""
    runs = {}
    for item in items:
        label, sep, spec = item.partition("=")
        if not sep or os.path.exists(item):
            label, spec = "", item
        else:
            check_curve_label(label, item)
        run_dir = os.path.dirname(spec) if os.path.isfile(spec) else spec
        if not os.path.isdir(run_dir):
            raise checkpoints.CheckpointError(f"--curves: run folder {run_dir} does not exist")
        if not label:
            try:
                label = checkpoints.run_config(run_dir)["task"]
            except checkpoints.CheckpointError:
                label = os.path.basename(os.path.normpath(run_dir))
            if label in runs:
                label = f"{label} ({os.path.basename(os.path.normpath(run_dir))})"
        runs[label] = resume_chain(run_dir)
    scalars = {label: read_scalars(chain) for label, chain in runs.items()}  # each event file read once
    for label, chain in runs.items():
        if REWARD_TAG not in scalars[label]:
            raise ValueError(f"--curves: {label} ({chain[-1]}) has no scalar {REWARD_TAG!r}")
    png, csv = (os.path.join(ev.out, f"training_reward.{ext}") for ext in ("png", "csv"))
    plot_training_curves(scalars, png, csv)
    per_run = {label: export_scalars(scalars[label], os.path.basename(os.path.normpath(chain[-1])),
                                     os.path.join(ev.out, "curves", label.replace(" ", "_")))
               for label, chain in runs.items()}
    cost = {}
    for label, chain in runs.items():  # a run from before train.py logged its timing has no cost
        try:
            cost[label] = {"legs": [os.path.basename(leg) for leg in chain], **chain_cost(chain, scalars[label])}
        except KeyError:
            continue
        print(f"[evaluate] {label}: {cost[label]['iterations']} iterations in {len(chain)} legs, "
              f"{cost[label]['gpu_minutes']:.1f} GPU-minutes, {cost[label]['env_steps_per_s'] / 1e3:.0f}k env-steps/s")
    cost_json = os.path.join(ev.out, "training_cost.json")
    with open(cost_json, "w") as f:
        json.dump(cost, f, indent=2)
    print(f"[evaluate] curves: {png}, {csv}, {os.path.join(ev.out, 'curves')}/, {cost_json}")
    return {"png": png, "csv": csv, "per_run": per_run, "cost": cost_json}


def check_curve_label(label: str, item: str) -> None:
    """ValueError unless a --curves LABEL is a name: it names the folder of its run's curves under --out,
    so a '/', '.', '..' or nothing would write elsewhere."""
    if not is_folder_name(label):
        raise ValueError(f"--curves {item}: the label {label!r} is not a name (it names a folder under --out: "
                         "no '/', not '.' or '..')")


# Per kind of result file (result_kind), what it is and the check of the rows or cells the readers use.
RESULT_KINDS = {"table": ("a comparison table", check_table), "grid": ("an R_s grid", check_grid)}


def read_results(items, flag: str, file_name: str, kind: str | None = None) -> dict:
    """{path: parsed JSON} of result files given as files or their folders (`file_name` inside), each of
    `kind` (None: either) and checked for what merging, spreading or plotting it reads (its header:
    tables.check_source_header; its rows or cells: RESULT_KINDS), so that a corrupt or foreign file is one
    line naming it and what is wrong."""
    paths, seen = [os.path.join(item, file_name) if os.path.isdir(item) else item for item in items], {}
    for path in paths:
        real = os.path.realpath(path)
        if real in seen:
            also = "" if seen[real] == path else f" (also as {seen[real]})"
            raise ValueError(f"--{flag}: {path} is given twice{also}: give each result once")
        seen[real] = path
    loaded = {}
    for path in paths:
        try:
            with open(path) as f:
                loaded[path] = json.load(f)
        except OSError as err:
            raise ValueError(f"--{flag}: cannot read {path} ({err.strerror})") from err
        except json.JSONDecodeError as err:
            raise ValueError(f"--{flag}: {path} is not valid JSON ({err})") from err
        result = loaded[path]
        if not isinstance(result, dict) or not isinstance(result.get("header"), dict) or not isinstance(
                result.get("rows", []), list):
            raise ValueError(f"--{flag}: {path} is not a result file of evaluate.py")
        found = result_kind(path, result)
        if kind not in (None, found):
            raise ValueError(f"--{flag}: {path} is not {RESULT_KINDS[kind][0]}")
        try:
            check_source_header(result["header"])
            RESULT_KINDS[found][1](result)
        except ValueError as err:
            raise ValueError(f"--{flag}: {path}: {err}") from None
    return loaded


def result_kind(path: str, result: dict) -> str:
    if "rows" in result:
        return "table"
    if "rs_train" in result:
        return "grid"
    raise ValueError(f"{path} is neither a comparison table (--table) nor an R_s grid (--rs_grid)")


def run_merge(ev: Invocation, items) -> dict:
    """One comparison table from separate --table runs (tables.merge_comparisons), or one R_s grid from
    separate --rs_grid runs (tables.merge_rs_grids), with the card, settings and commands of theirs,
    not of this machine. A folder stands for the comparison.json or rs_grid.json inside it."""
    files = [os.path.join(item, "rs_grid.json" if os.path.isfile(os.path.join(item, "rs_grid.json"))
                          else "comparison.json") if os.path.isdir(item) else item for item in items]
    loaded = read_results(files, "merge", "comparison.json")
    kinds = {result_kind(path, result) for path, result in loaded.items()}
    if len(kinds) > 1:
        raise ValueError("--merge: tables and grids given together; merge each kind on its own")
    if kinds == {"grid"}:
        results, header = merge_rs_grids(loaded, ev.header["command"])
        return write_grid(results, header, ev.out, f"merged R_s grid ({len(results)} cells from {len(loaded)} files)")
    results, header = merge_comparisons(loaded, ev.header["command"])
    paths = write_comparison(results, ev.out, header)
    print(f"[evaluate] merged table ({len(results)} rows from {len(loaded)} files): {', '.join(paths.values())}")
    return paths


def run_rs_displacement(ev: Invocation, items) -> str:
    """The grids' TSR and MXD against the remote camera's mean actual displacement, one figure."""
    read = []
    for path, grid in read_results(items, "rs_displacement", "rs_grid.json", "grid").items():
        if "cells" not in grid:
            raise ValueError(f"--rs_displacement: {path} is not an R_s grid with per-cell summaries")
        read.append((path, *grid_law(grid["header"]), grid_results(grid)))
    labels = [label for _, label, _, _ in read]
    grids = {}  # grids of one protocol and sphere law (e.g. two model sets) are told apart by their folders
    for path, label, law, results in read:
        named = label if labels.count(label) == 1 else f"{label}, {os.path.basename(os.path.dirname(path))}"
        grids[named] = (results, law)
    path = plot_rs_displacement(grids, os.path.join(ev.out, "rs_displacement.png"))
    print(f"[evaluate] R_s grids against the mean displacement: {path}")
    return path


def run_seed_spread(ev: Invocation, items) -> dict:
    """The tables of one protocol under several terrain seeds, row by row (tables.seed_spread)."""
    loaded = read_results(items, "seed_spread", "comparison.json", "table")
    spread, header = seed_spread(loaded, ev.header["command"])
    paths = write_seed_spread(spread, ev.out, header)
    print(f"[evaluate] spread across seeds {header['seeds']} ({len(spread)} rows): {', '.join(paths.values())}")
    return paths


def run_teacher_check(ev: Invocation, spec: str) -> dict:
    """The teacher on every tile type of TEACHER_CHECK_TILES at its difficulty, under the protocol's
    randomisation, horizon and env count; the check's files and whether it passed."""
    info = ev.check("--teacher_check", spec, TEACHER_TASKS)
    results = {terrain: ev.run(info["path"], TEACHER_TASKS, [f"teacher {terrain} {difficulty}"], [Condition()],
                               tiles=(terrain, difficulty))[0] for terrain, difficulty in TEACHER_CHECK_TILES}
    written = write_teacher_check(results, ev.out, {**ev.header, "checkpoints": recorded({"teacher": info})})
    print(f"[evaluate] teacher check {'passed' if written['passed'] else 'failed'}: {written['md']}, {written['json']}")
    return written


def main(argv=None) -> dict:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = evaluate_parser().parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING  # no Warp banner or per-module load lines
    try:
        models = _validate(args)
        ev = Invocation(args, argv)
        written = {}
        if args.table:
            written["table"] = run_table(ev, models)
        if args.rs_grid:
            written["rs_grid"] = run_rs_grid(ev, args.rs_models)
        if args.curves:
            written["curves"] = run_curves(ev, args.curves)
        if args.teacher_check:
            written["teacher_check"] = run_teacher_check(ev, args.teacher_check)
        if args.merge:
            written["merged"] = run_merge(ev, args.merge)
        if args.rs_displacement:
            written["rs_displacement"] = run_rs_displacement(ev, args.rs_displacement)
        if args.seed_spread:
            written["seed_spread"] = run_seed_spread(ev, args.seed_spread)
        return written
    except (checkpoints.CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {cli.error_line(err)}")


if __name__ == "__main__":
    main()
