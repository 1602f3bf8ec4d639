"""What every benchmark records: the card, the commit, where results go."""

import contextlib
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time

import torch

from legged_gym.utils.config import assignment_text

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "benchmarks")


def commit() -> str:
    """The checkout's short hash, with "-dirty" where the tracked files differ from it (a GPU host's copy of
    the tree may carry an older .git); `$BENCH_COMMIT` names it where the tree travels without one."""
    if os.environ.get("BENCH_COMMIT"):
        return os.environ["BENCH_COMMIT"]
    root = os.path.dirname(os.path.dirname(RESULTS))
    try:
        head = subprocess.check_output(["git", "rev-parse", "--short", "HEAD"], text=True, cwd=root).strip()
        clean = subprocess.run(["git", "diff", "--quiet", "HEAD"], cwd=root).returncode == 0
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head if clean else f"{head}-dirty"


def device_name(device: str) -> str:
    return torch.cuda.get_device_name(torch.device(device)) if device.startswith("cuda") else "cpu"


# Flags whose argparse dest is not their name (legged_gym.utils.cli's --set and --env_set).
FLAG_OF_DEST = {"assignments": "--set", "env_assignments": "--env_set"}


def command_line(script: str, args) -> str:
    """The command that reproduces a run, as a shell reads it: `python benchmarks/<script>` with every flag
    that has a value (a repeated flag once per value, a --set pair as SECTION.KEY=VALUE)."""
    def words(flag, value):
        if value is True:
            return [flag]
        if isinstance(value, list):
            return [w for item in value for w in words(flag, item)]
        return [flag, assignment_text(*value) if isinstance(value, tuple) else str(value)]

    flags = [w for k, v in vars(args).items() if v is not None and v is not False and v != "" and v != []
             for w in words(FLAG_OF_DEST.get(k, f"--{k}"), v)]
    return shlex.join(["python", f"benchmarks/{script}", *flags])


def write_result(prefix: str, result: dict, suffix: str = "") -> str:
    """results/benchmarks/<prefix>_<card>_<num_envs><suffix>.json"""
    os.makedirs(RESULTS, exist_ok=True)
    card = result["device"].replace(" ", "_")
    path = os.path.join(RESULTS, f"{prefix}_{card}_{result['num_envs']}{suffix}.json")
    with open(path, "w") as f:
        json.dump(result, f, indent=2, default=str)
    return path


def max_gap(a: torch.Tensor, b: torch.Tensor) -> float:
    """max |a − b| over elements, equal values (infs and NaNs included) counting 0 and a NaN facing
    anything else inf, so that a non-finite mismatch is never hidden."""
    if a.numel() == 0:
        return 0.0
    a, b = a.double(), b.double()
    same = (a == b) | (a.isnan() & b.isnan())
    return float(torch.where(same, 0.0, (a - b).abs().nan_to_num(nan=float("inf"), posinf=float("inf"))).max())


def gaps_over_change(first: list, second: list, before: list) -> list:
    """Per tensor, the gap between two results of one update (`first`, `second`: the tensors after it by two
    paths, `before`: as it found them) relative to the change the update made to that tensor; a tensor the
    update left unchanged must come out identical (inf otherwise)."""
    gaps = []
    for a, b, start in zip(first, second, before):
        gap, change = max_gap(a, b), max_gap(a, start)
        gaps.append(0.0 if gap == 0.0 else gap / change if change > 0.0 else float("inf"))
    return gaps


def worst_gap_over_change(first: list, second: list, before: list) -> float:
    """The largest of gaps_over_change."""
    return max(gaps_over_change(first, second, before), default=0.0)


def timed(fn) -> tuple:
    """(fn(), seconds) with the GPU drained before and after, so the time is the work's own."""
    torch.cuda.synchronize()
    t0 = time.time()
    out = fn()
    torch.cuda.synchronize()
    return out, time.time() - t0


def timed_call(fn, calls: list, cuda: bool):
    """`fn` wrapped so that each call appends (host s, start event, end event) to `calls`, the events recorded
    on the stream around the call on CUDA (else None)."""
    def call(*args, **kwargs):
        events = ((torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)) if cuda
                  else (None, None))
        if cuda:
            events[0].record()
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        host = time.perf_counter() - t0
        if cuda:
            events[1].record()
        calls.append((host, *events))
        return out
    return call


def timed_regions(regions: dict, owners: dict, run, cuda: bool) -> dict:
    """Run `run()` with each region's method (or callable attribute) wrapped by timed_call; per region the
    list of its calls."""
    calls = {name: [] for name in regions}
    own = {name: owners[o].__dict__.get(m) for name, (o, m) in regions.items()}  # instance attributes
    for name, (o, m) in regions.items():
        setattr(owners[o], m, timed_call(getattr(owners[o], m), calls[name], cuda))
    try:
        run()
    finally:
        for name, (o, m) in regions.items():
            if own[name] is None:
                delattr(owners[o], m)  # the class's method again
            else:
                setattr(owners[o], m, own[name])
    if cuda:
        torch.cuda.synchronize()
    return calls


def per_call_ms(calls: list, count: int, cuda: bool) -> dict:
    """Host and GPU milliseconds of `calls` summed and divided by `count`."""
    return {"host": 1e3 * sum(h for h, _, _ in calls) / count,
            "gpu": sum(a.elapsed_time(b) for _, a, b in calls) / count if cuda else None}


UPDATE_REGIONS = {  # the DAgger update's parts, per Adam step: the window's student pass, then the step
    "forward_sequence": ("student", "forward_sequence"),
    "backward_and_step": ("alg", "_gradient_step"),
}
GRAPHED_UPDATE_REGION = ("window_replays", ("alg", "_graphed"))  # algorithm.cuda_graph: a window's step replayed


def update_breakdown(alg, run_iteration, cuda: bool) -> dict:
    """Milliseconds per iteration of each part of the DAgger `alg`'s update (UPDATE_REGIONS, and the window
    replays where the update is graphed) over `run_iteration()` (one more collection and update), with
    `adam_steps` and the whole update's time; `other` is the update's rest (the rollout's gathers per env
    group, the loss, the state merge)."""
    owners = {"alg": alg, "student": alg._raw_student}
    total = []
    update = alg.update

    def timed_update():
        t0 = time.perf_counter()
        losses = update()
        if cuda:
            torch.cuda.synchronize()
        total.append(time.perf_counter() - t0)
        return losses

    own = alg.__dict__.get("update")  # time_updates' wrapper, if any
    alg.update = timed_update
    regions = dict(UPDATE_REGIONS)
    if getattr(alg, "_graphed", None) is not None:  # the replays run no student pass or step of their own
        regions.update([GRAPHED_UPDATE_REGION])
    try:
        calls = timed_regions(regions, owners, run_iteration, cuda)
    finally:
        if own is None:
            del alg.update
        else:
            alg.update = own
    out = {name: per_call_ms(c, 1, cuda) for name, c in calls.items()}
    out["adam_steps"] = len(calls["backward_and_step"]) + len(calls.get("window_replays", []))
    out["update_ms"] = 1e3 * total[0]
    clock = "gpu" if cuda else "host"
    out["other_ms"] = out["update_ms"] - sum(out[name][clock] for name in regions)
    return out


def add_config_flags(parser) -> None:
    """--set and --env_set, as train.py's."""
    from legged_gym.utils import cli  # here: the learning-only benchmarks run on a host without MuJoCo Warp

    parser.add_argument("--set", dest="assignments", type=cli.assignment, action="append", default=[],
                        metavar="SECTION.KEY=VALUE", help="a training-config value, as train.py --set")
    parser.add_argument("--env_set", dest="env_assignments", type=cli.assignment, action="append", default=[],
                        metavar="SECTION.KEY=VALUE", help="an env-config value, as train.py --env_set")


def composed_configs(args) -> tuple:
    """(env_cfg, train_cfg) of `args.task` as train.py composes them (the command line's layer sets
    --num_envs, --set and --env_set and checks them); a bad value is one line and exit 1."""
    from legged_gym.runs import RunSpec, compose
    from legged_gym.utils import cli

    try:
        env_cfg, train_cfg, _ = compose(RunSpec(task=args.task, args=args))
    except (KeyError, ValueError) as err:
        sys.exit(f"error: --set: {cli.error_line(err)}")
    return env_cfg, train_cfg


def assignment_suffix(args) -> str:
    """The result file's name part for each --set and --env_set value (_KEYVALUE)."""
    return "".join(f"_{key.rsplit('.', 1)[-1]}{value}" for key, value in args.assignments + args.env_assignments)


def runner_of(env, train_cfg, log_dir: str, device: str, teacher: str | None):
    """The task's runner as train.py makes it, a student's distilling from `teacher` (run folder or
    model_N.pt) when given."""
    from legged_gym.scripts.train import TEACHER_EXPERIMENT
    from legged_gym.utils.checkpoints import resolve_checkpoint
    from legged_gym.utils.training import make_runner

    runner = make_runner(env, train_cfg, log_dir, device)
    if teacher:
        runner.load(resolve_checkpoint(TEACHER_EXPERIMENT, teacher))
    return runner


@contextlib.contextmanager
def warmed_runner(task: str, env_cfg, train_cfg, device: str, teacher: str | None, warmup: int):
    """(env, runner) of `task` as train.py makes them (runner_of), logging to a temporary folder and with
    checkpoint saves stubbed (a save's copies to the host are no part of what a profile looks at), after
    `warmup` iterations from random episode lengths (captures and compilations done, episodes under way)."""
    from legged_gym.utils.task_registry import task_registry  # here: see add_config_flags

    env, _ = task_registry.make_env(task, env_cfg, device=device)
    with tempfile.TemporaryDirectory() as log_dir:
        runner = runner_of(env, train_cfg, log_dir, device, teacher)
        runner.save = lambda *a, **k: None
        runner.learn(warmup, init_at_random_ep_len=True)
        yield env, runner


def make_env(task: str, num_envs: int, device: str, configure=None):
    """The task's env of `num_envs` worlds on `device` (Warp put on the CPU for a CPU run); `configure`
    may edit the composed env config before the env is built."""
    import warp as wp  # here: the learning-only benchmarks run on a host without MuJoCo Warp

    import legged_gym.envs  # noqa: F401  (registers the tasks)
    from legged_gym.runs import RunSpec, compose
    from legged_gym.utils.task_registry import task_registry

    if not device.startswith("cuda"):
        wp.set_device("cpu")
    env_cfg, _, _ = compose(RunSpec(task=task))
    env_cfg.env.num_envs = num_envs
    if configure is not None:
        configure(env_cfg)
    return task_registry.make_env(task, env_cfg, device=device)[0]
