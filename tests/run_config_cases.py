"""The configurations that train (resume), play, evaluate and sim2sim build for every shipped run, as
flat JSON. tests/data/run_configs.json holds them as the scripts built them before legged_gym.runs
composed them (commit 3ca8462, each script's own assembly); tests/test_runs.py checks that the
scripts build the same now. `python tests/run_config_cases.py` rewrites the file from this checkout,
after an intended change of a config; `python tests/run_config_cases.py --add RUN [RUN ...]` records
newly shipped (or replaced) runs (pretrained/RUN), keeps every other shipped run's record as it is and
drops the records of runs no longer shipped.

Per shipped run the file holds the run's composed config once ("base": the registered task under its
config.json) and, per case, only the keys that differ from it, so the whole stays small.
"""

import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data", "run_configs.json")
PRETRAINED = "pretrained"
PROTOCOL_NAMES = ("paper", "reference", "released")


def flatten(tree, prefix: str = "") -> dict:
    """{"section.key": value} of a plain config dict (as JSON holds it: tuples as lists)."""
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict) and value and key not in ("proportions", "default_joint_angles"):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def plain(env_cfg, train_cfg) -> dict:
    """Both configs as one flat JSON-able dict (env.*, train.*)."""
    from legged_gym.utils.config import class_to_dict

    cfgs = {"env": class_to_dict(env_cfg), "train": class_to_dict(train_cfg)}
    return flatten(json.loads(json.dumps(cfgs)))


def shipped_runs() -> list:
    return sorted(d for d in os.listdir(os.path.join(ROOT, PRETRAINED))
                  if os.path.isfile(os.path.join(ROOT, PRETRAINED, d, "config.json")))


def saved_config(run: str) -> dict:
    with open(os.path.join(ROOT, PRETRAINED, run, "config.json")) as f:
        return json.load(f)


def train_argv(run: str) -> list:
    """The run's own training command line (config.json's argv), resuming from its pretrained/ folder."""
    argv = saved_config(run)["argv"][1:]
    at = argv.index("--load_run")
    return argv[:at + 1] + [os.path.join(PRETRAINED, run)] + argv[at + 2:]


def play_argvs(run: str, task: str) -> dict:
    base = ["--task", task, "--load_run", os.path.join(PRETRAINED, run), "--headless"]
    flags = ["--terrain", "gap", "--difficulty", "0.5", "--num_envs", "4", "--seed", "3"]
    if task not in ("go2_parkour_teacher", "go2_multiview_ego"):  # the remote camera's flags, for the models with one
        flags += ["--rd", "full", "--sphere_radius", "0.2"]  # recorded as --rs 0.2, play's name for it then
    return {"play": base, "play_flags": base + flags}


def evaluation_cases(task: str) -> dict:
    """name → (protocol, conditions [(rd_mode, rs)], tiles, num_envs, run): as evaluate.py asks them."""
    from legged_gym.eval.tables import COMPARISON_ROWS, R_S_VALUES, TEACHER_CHECK_TILES

    rows_of = {"go2_multiview_ego": "baseline", "go2_multiview_exo": "remote_only", "go2_multiview_nord": "combined",
               "go2_multiview": "combined_rd"}
    cases = {}
    for name in PROTOCOL_NAMES:
        if task == "go2_parkour_teacher":
            cases[f"{name}_teacher"] = (name, [("off", None)], None, None, 0)
            for terrain, difficulty in TEACHER_CHECK_TILES:
                cases[f"{name}_check_{terrain}"] = (name, [("off", None)], (terrain, difficulty), None, 0)
            continue
        rows = [r for r in COMPARISON_ROWS if r.policy == rows_of[task]]
        cases[f"{name}_table"] = (name, [(r.dropout.value, None) for r in rows], None, None, 0)
        if task == "go2_multiview":
            cases[f"{name}_rs_grid"] = (name, [("off", rs) for rs in R_S_VALUES], None, None, 0)
            cases[f"{name}_rs_cell"] = (name, [("off", 0.3)], None, None, 0)
    cases["paper_runs"] = ("paper", [("off", None)], None, 16, 2)
    cases["quick"] = ("quick", [("off", None)], None, None, 0)
    return cases


def build_cases(run: str) -> dict:
    """case name → flat configs, as the scripts of this checkout build them (legged_gym.runs.compose)."""
    import legged_gym.envs  # noqa: F401
    from legged_gym.eval import playback
    from legged_gym.eval.protocols import get_protocol, quick
    from legged_gym.eval.sim2sim_world import complete
    from legged_gym.runs import Condition, Evaluation, RunSpec, compose
    from legged_gym.scripts.play import play_parser
    from legged_gym.utils import cli

    path = os.path.join(ROOT, PRETRAINED, run)
    env_cfg, train_cfg, provenance = compose(RunSpec(checkpoint=path))  # the run as trained
    task = provenance["task"]
    out = {"base": plain(env_cfg, train_cfg)}
    args = cli.train_parser().parse_args(train_argv(run))
    out["train_resume"] = plain(*compose(RunSpec(task=args.task, args=args))[:2])  # as train.py's setup
    for name, argv in play_argvs(run, task).items():
        env_cfg, train_cfg, _ = playback.play_cfgs(play_parser().parse_args(argv))
        out[name] = plain(env_cfg, train_cfg)
    for name, (protocol, conditions, tiles, num_envs, run_index) in evaluation_cases(task).items():
        proto = quick(get_protocol("paper")) if protocol == "quick" else get_protocol(protocol)
        evaluation = Evaluation(proto, tuple(Condition(*c) for c in conditions), num_envs, proto.seed, run_index,
                                tiles)
        out[f"evaluate_{name}"] = plain(*compose(RunSpec(checkpoint=path, variant=evaluation))[:2])  # runner.build's
    done = complete(path)
    out["sim2sim"] = flatten(json.loads(json.dumps({"env": done["env_cfg"], "train": done["train_cfg"]})))
    return out


def dump(runs) -> dict:
    out = {}
    for run in runs:
        built = build_cases(run)
        base = built.pop("base")
        cases = {name: {k: v for k, v in cfg.items() if base.get(k, "<absent>") != v} for name, cfg in built.items()}
        for name, cfg in built.items():
            missing = sorted(set(base) - set(cfg))
            if missing:
                cases[name]["<absent>"] = missing
        out[run] = {"base": base, "cases": cases}
    return out


if __name__ == "__main__":
    import argparse

    sys.path.insert(0, ROOT)
    p = argparse.ArgumentParser(description="record the configs the scripts build for the shipped runs")
    p.add_argument("--add", nargs="+", metavar="RUN", help="record these pretrained/ runs only, keeping the others'")
    args = p.parse_args()
    unknown = sorted(set(args.add or ()) - set(shipped_runs()))
    if unknown:
        sys.exit(f"error: not shipped runs (pretrained/RUN/config.json): {', '.join(unknown)}")
    recorded = {}
    if args.add:
        with open(DATA) as f:
            shipped = shipped_runs()
            recorded = {run: record for run, record in json.load(f).items() if run in shipped}
    recorded.update(dump(args.add or shipped_runs()))
    with open(DATA, "w") as f:
        json.dump(recorded, f, indent=0, sort_keys=True)
    print(f"wrote {DATA} ({os.path.getsize(DATA) / 1024:.0f} KB)")
