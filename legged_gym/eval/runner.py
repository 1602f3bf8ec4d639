"""Evaluate one checkpoint under one protocol and mode: build the env, load the deployable policy,
roll out, record every finished episode, summarise; `runs` repeats that with the next env seeds on
the same tiles and summarises the runs' pooled episodes. `evaluate_conditions` evaluates one checkpoint
under several conditions (RD mode, R_s^e) in one env, one block of the protocol's worlds per
condition, each block recorded on its own: the R_s grid takes 6 rollouts instead of 36, a combined
model's three table rows one.

The env resets finished envs inside `step()`; what the recorder needs about the step itself comes
from the step's return: reward and done, and its `extras["step"]` (envs.base.legged_robot.StepInfo:
failure, the goals reached, the feet in contact on an edge cell, ours and the released code's). b_t is
read before the step (its frame decision comes after the reset, so a done env's value read
afterwards would belong to the next episode); the terrain type is the env's fixed tile (curriculum
off). All of it is tensor work on the env's device: no per-env Python loop and no host sync per step
(the student policy's one-per-step read of its frame flag aside).
"""

import contextlib
import io
import os
import time

import torch
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.eval.episodes import EpisodeRecorder, EpisodeSet
from legged_gym.eval.metrics import run_stats, summarize_runs
from legged_gym.eval.protocols import (apply_eval_mode, apply_protocol, eval_settings, get_protocol,
                                      has_remote_camera)
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.utils.checkpoints import (CheckpointError, read_checkpoint, recorded_path, resolve_model,
                                          run_config)
from legged_gym.utils.config import update_from_dict
from legged_gym.utils.task_registry import task_registry


# ---- checkpoints and their runs ------------------------------------------------------------------
def resume_chain(run_dir: str) -> list:
    """The run folders of a training that was resumed from checkpoints, oldest first, ending with
    `run_dir`: each run's config.json names the checkpoint it resumed from (`resumed_from`). That
    path may belong to another machine, so a missing folder is looked up by name beside `run_dir`.
    A parent that is a copy without TensorBoard events (a pretrained/ folder) stands for the one run
    beside `run_dir` that wrote the same model_N.pt. The chain stops at a run that was not resumed
    or whose parent is not here."""
    chain = [os.path.normpath(run_dir)]
    while True:
        try:
            parent = run_config(chain[0]).get("resumed_from")
        except CheckpointError:
            break
        if not parent:
            break
        parent_dir = os.path.dirname(os.path.normpath(parent))
        if not os.path.isdir(parent_dir):
            parent_dir = os.path.join(os.path.dirname(chain[0]), os.path.basename(parent_dir))
        elif not _has_events(parent_dir):
            parent_dir = _run_that_wrote(os.path.dirname(chain[0]), os.path.basename(parent)) or parent_dir
        parent_dir = os.path.normpath(parent_dir)
        if not os.path.isdir(parent_dir) or parent_dir in chain:
            break
        chain.insert(0, parent_dir)
    return chain


def _has_events(folder: str) -> bool:
    return any(f.startswith("events.out.tfevents") for f in os.listdir(folder))


def _run_that_wrote(experiment_dir: str, checkpoint_name: str) -> str | None:
    """The only run folder in `experiment_dir` holding `checkpoint_name` and TensorBoard events, else None."""
    runs = [d for d in (os.path.join(experiment_dir, r) for r in sorted(os.listdir(experiment_dir)))
            if os.path.isfile(os.path.join(d, checkpoint_name)) and _has_events(d)]
    return runs[0] if len(runs) == 1 else None


def training_budget(checkpoint: str, config: dict) -> dict:
    """Iterations × steps per env × envs of the training that produced the checkpoint.

    `iter` is the checkpoint's last completed iteration (0-based); env steps assume the run's
    config.json env count and rollout length held for all of them (a resumed run keeps its last).
    """
    it = int(read_checkpoint(checkpoint, mmap=True).get("iter", 0))
    steps = config.get("train_cfg", {}).get("runner", {}).get("num_steps_per_env")
    envs = config.get("env_cfg", {}).get("env", {}).get("num_envs")
    budget = {"iteration": it, "iterations": it + 1, "num_steps_per_env": steps, "num_envs": envs}
    budget["env_steps"] = (it + 1) * steps * envs if steps and envs else None
    return budget


def check_task(checkpoint: str, task: str, expected) -> None:
    """CheckpointError unless `task` (the run's) is one of `expected` (what the caller evaluates it as)."""
    if expected and task not in expected:
        raise CheckpointError(f"checkpoint {checkpoint} was trained for task '{task}', "
                              f"but this evaluation needs one of: {', '.join(expected)}")


def describe_checkpoint(spec: str, expected_tasks=None) -> dict:
    """{"path", "task", "training_budget"} of a run folder or model_N.pt, checked against the tasks the
    caller accepts: everything a result header records, and every checkpoint error, before any rollout."""
    path = resolve_model(spec)
    config = run_config(path)
    check_task(path, config["task"], expected_tasks)
    return {"path": os.path.abspath(path), "task": config["task"], "training_budget": training_budget(path, config)}


def take_run_configs(env_cfg, train_cfg, config: dict):
    """Overwrite the configs with a run's saved ones (its config.json), so a checkpoint runs with the
    models and observations of its training."""
    update_from_dict(env_cfg, config.get("env_cfg", {}))
    update_from_dict(train_cfg, config.get("train_cfg", {}))


def eval_cfgs(config: dict, protocol, rd_mode: str, rs, num_envs, seed, tiles=None, run: int = 0):
    """(env_cfg, train_cfg): the task's registered configs, overwritten by the run's saved ones (so
    the models and observations are those of training), then the protocol (tiles drawn with `seed`, the
    env seeded for run `run`: protocols.env_seed) and the evaluation mode.
    tiles = (terrain type, difficulty) puts every tile of the evaluation grid at that type and
    difficulty (the teacher check); None keeps the protocol's mix. rd_mode and/or rs as tuples (of one
    length G) give the env G blocks of the protocol's (or `num_envs`) worlds, one per condition."""
    env_cfg, train_cfg = task_registry.get_cfgs(config["task"])
    take_run_configs(env_cfg, train_cfg, config)
    apply_protocol(env_cfg, protocol, num_envs=num_envs, seed=seed, run=run)
    apply_eval_mode(env_cfg, rd_mode, rs)
    blocks = {len(x) for x in (rd_mode, rs) if isinstance(x, (list, tuple))}
    if len(blocks) > 1:
        raise ValueError(f"one RD mode and one R_s^e per block: got {rd_mode!r} and {rs!r}")
    env_cfg.terrain.condition_blocks = blocks.pop() if blocks else 1
    env_cfg.env.num_envs *= env_cfg.terrain.condition_blocks
    if tiles is not None:
        env_cfg.terrain.only_type, env_cfg.terrain.difficulty = tiles
    return env_cfg, train_cfg


def device_card(device) -> str:
    dev = torch.device(device)
    return torch.cuda.get_device_name(dev) if dev.type == "cuda" else "cpu"


# ---- one step's recorder inputs ------------------------------------------------------------------
class StepProbe:
    """Reads around each env.step what `EpisodeRecorder.step` takes (see the module docstring)."""

    def __init__(self, env):
        self.env = env
        self.remote = has_remote_camera(env.cfg)
        self.always_connected = torch.ones(env.num_envs, dtype=torch.bool, device=env.device)
        self.tile = env.tile_ids.clone()  # curriculum off: tiles never change
        self.terrain_type = env.scene.tile_types[self.tile]

    def connected(self) -> torch.Tensor:
        """b_t now: the remote stream's state (all True without a remote camera)."""
        return self.env.dropout.connected.clone() if self.remote else self.always_connected

    def before(self):
        env = self.env
        self._connected = self.connected()
        self._distance = (env.base_pos[:, :2] - env.scene.spawn[self.tile, :2]).norm(dim=1)

    def after(self, rewards: torch.Tensor, dones: torch.Tensor, extras: dict) -> dict:
        step, done = extras["step"], dones.bool()
        return dict(reward=rewards, done=done, failed=step.fell & done, goal_index=step.goal_index,
                    feet_on_edge_contact=step.feet_on_edge, feet_on_reference_edge=step.feet_on_reference_edge,
                    connected=self._connected, terrain_type=self.terrain_type, tile=self.tile,
                    diverged=step.diverged & done, distance=self._distance)


def _progress(steps: int, label: str, enabled: bool):
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=steps, desc=label, unit="step", disable=not enabled, leave=False, mininterval=1.0)


@torch.no_grad()
def rollout(env, policy, steps: int, label: str = "", progress: bool = True, blocks: int = 1) -> list[EpisodeSet]:
    """`steps` control steps of the policy from the env's current state; the finished episodes of
    each of `blocks` equal consecutive blocks of worlds (evaluated conditions, e.g. R_s^e radii)."""
    probe = StepProbe(env)
    size = env.num_envs // blocks
    recorders = [EpisodeRecorder(size, env.dt, device=env.device, num_goals=env.cfg.env.num_goals)
                 for _ in range(blocks)]
    bar = _progress(steps, label, progress)
    obs, hint = env.get_observations(), None
    for _ in range(steps):
        probe.before()
        obs, rewards, dones, extras = env.step(policy.act(obs, hint))
        hint = extras.get("frames_may_arrive")
        step = probe.after(rewards, dones, extras)
        for b, recorder in enumerate(recorders):
            recorder.step(**{k: v[b * size:(b + 1) * size] for k, v in step.items()})
        policy.reset(dones)
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    return [recorder.finish() for recorder in recorders]


# ---- one checkpoint ------------------------------------------------------------------------------
def build(checkpoint: str, protocol, rd_mode: str = "off", rs: float | None = None, num_envs: int | None = None,
          seed: int | None = None, device: str = "cpu", quiet: bool = True, tiles=None, run: int = 0):
    """(env, policy, env_cfg, run config) of a resolved checkpoint under a protocol and mode.

    quiet hides what building the env and the models prints (model summaries). Raises CheckpointError
    when the weights do not fit the models the run's task builds, ValueError for an impossible mode.
    """
    from legged_gym.eval.policy_io import load_policy  # the deployable-policy loader (teacher or student)

    config = run_config(checkpoint)
    env_cfg, train_cfg = eval_cfgs(config, protocol, rd_mode, rs, num_envs, seed, tiles, run)
    if torch.device(device).type == "cpu":
        wp.set_device("cpu")
    torch.manual_seed(env_cfg.seed)
    with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
        env, _ = task_registry.make_env(config["task"], env_cfg, device=device)
        policy = load_policy(checkpoint, env, train_cfg)
    return env, policy, env_cfg, config


def check_loads(spec: str, expected_tasks=None, device: str = "cpu") -> dict:
    """describe_checkpoint, and the policy loaded into a one-env build of its task: every checkpoint
    error of a long evaluation, found before its first rollout."""
    info = describe_checkpoint(spec, expected_tasks)
    build(info["path"], get_protocol("paper"), num_envs=1, device=device)
    return info


def evaluate_checkpoint(task: str | None, checkpoint: str, protocol: str = "paper", rd_mode: str = "off",
                        rs: float | None = None, num_envs: int | None = None, steps: int | None = None,
                        device: str = "cpu", seed: int | None = None, expected_tasks=None, label: str = "",
                        progress: bool = True, quiet: bool = True, tiles=None, runs: int = 1,
                        first_run: int = 0) -> dict:
    """metrics.summarize_runs() of one evaluation, plus "meta": what was evaluated and how.

    task: the task to evaluate the checkpoint as (None: the run's, from its config.json; given, it must
    be the run's). protocol: a name of protocols.PROTOCOLS or a Protocol; rd_mode: a DropoutMode ("off"
    | "random" | "full"); rs: R_s^e in m (None: the run's training radius); num_envs / steps / seed:
    None for the protocol's 256 / 1500 / fixed seed (the tiles' seed). runs: how many runs, the first
    being run `first_run` (its env seed protocols.env_seed(seed, first_run)). expected_tasks: the tasks the
    caller accepts (e.g. a table row's); progress: a progress bar over the steps; quiet: see `build`;
    tiles: see `eval_cfgs`. Raises CheckpointError for a missing, unreadable or incompatible checkpoint,
    ValueError for a mode the model cannot have.
    """
    return _evaluate(task, checkpoint, protocol, rd_mode, rs, num_envs, steps, device, seed, expected_tasks,
                     label, progress, quiet, tiles, runs, first_run)[0]


def evaluate_conditions(checkpoint: str, conditions, protocol: str = "paper", num_envs: int | None = None,
                        steps: int | None = None, device: str = "cpu", seed: int | None = None, expected_tasks=None,
                        label: str = "", progress: bool = True, quiet: bool = True, runs: int = 1,
                        first_run: int = 0) -> list[dict]:
    """evaluate_checkpoint under each (rd_mode, rs) of `conditions` at once: one env holds one block of
    `num_envs` worlds (the protocol's 256) per condition, so each still gets its own runs over the whole
    tile grid; one summary per condition, in order. rs None keeps the run's radius (then for every
    condition). Every block's worlds take the tiles of a standalone run of the block's size, the same
    in every block (`terrain.condition_blocks`), so the conditions are compared on the same tiles."""
    modes = tuple(m for m, _ in conditions)
    radii = tuple(r for _, r in conditions)
    if None in radii and set(radii) != {None}:
        raise ValueError(f"R_s^e for every condition or for none: {conditions}")
    return _evaluate(None, checkpoint, protocol, modes, None if None in radii else radii, num_envs, steps, device,
                     seed, expected_tasks, label, progress, quiet, None, runs, first_run)


def _evaluate(task, checkpoint, protocol, rd_mode, rs, num_envs, steps, device, seed, expected_tasks, label,
              progress, quiet, tiles, runs, first_run) -> list[dict]:
    if runs < 1 or first_run < 0:
        raise ValueError(f"runs must be >= 1 and first_run >= 0, got {runs} and {first_run}")
    proto = get_protocol(protocol)
    info = describe_checkpoint(checkpoint, expected_tasks if task is None else (task,))
    check_task(info["path"], info["task"], expected_tasks)
    steps = proto.steps if steps is None else steps
    modes = tuple(DropoutMode.parse(m).value for m in (rd_mode if isinstance(rd_mode, tuple) else (rd_mode,)))
    block_runs, wall, first = [[] for _ in modes], 0.0, None
    for run in range(first_run, first_run + runs):
        env, policy, env_cfg, config = build(info["path"], proto, rd_mode, rs, num_envs, seed, device, quiet, tiles,
                                             run)
        if first is None:  # what the summaries' meta records
            first = (env_cfg, config, env.num_envs // len(modes), getattr(policy, "kind", None))
        start = time.perf_counter()
        episodes = rollout(env, policy, steps, (label or config["task"]) + (f" run {run}" if runs > 1 else ""),
                           progress, blocks=len(modes))
        wall += time.perf_counter() - start
        for block, ep in zip(block_runs, episodes, strict=True):
            block.append(run_stats(ep, env_cfg.seed, env_cfg.terrain.seed))
        del env, policy  # the next run builds its own
    env_cfg, config, block_envs, policy_kind = first
    radius = env_cfg.exo_camera.sphere_radius if has_remote_camera(env_cfg) else None
    radii = radius if isinstance(radius, tuple) else (radius,) * len(modes)
    summaries = []
    for mode, radius, stats in zip(modes, radii, block_runs, strict=True):
        summary = summarize_runs(stats)
        summary["meta"] = {
            "task": config["task"], "checkpoint": recorded_path(info["path"]), "policy_kind": policy_kind,
            "training_budget": info["training_budget"], "protocol": proto.name, "rd_mode": mode,
            "rs_eval": radius, "rs_train": config.get("env_cfg", {}).get("exo_camera", {}).get("sphere_radius"),
            "ego_pitch_range_deg": list(proto.ego_pitch_range_deg) if env_cfg.env.kind == "student" else None,
            "steps": steps, "num_envs": block_envs, "device": str(device),
            "card": device_card(device), "wall_s": wall,
            "env_steps_per_s": steps * block_envs * len(modes) * runs / wall if wall > 0 else None,
            "env_seeds": [run["env_seed"] for run in summary["runs"]],
            "settings": eval_settings(env_cfg),
        }
        if len(modes) > 1:  # one env, one block of worlds per condition
            summary["meta"]["evaluated_with"] = [list(c) for c in zip(modes, radii)]
        summaries.append(summary)
    return summaries


def one_line(summary: dict, label: str) -> str:
    """The progress line printed per evaluation."""
    o, m = summary["overall"], summary["meta"]
    fmt = lambda x: "nan" if x != x else f"{x:.2f}"  # noqa: E731
    return (f"[evaluate] {label}: {m['task']} {os.path.basename(m['checkpoint'])}, {m['protocol']}, RD {m['rd_mode']}"
            + (f", R_s^e {m['rs_eval']:.1f}" if m["rs_eval"] is not None else "")
            + f" → AER {fmt(o['AER']['mean'])}, TSR {fmt(o['TSR']['mean'])} %, MXD {fmt(o['MXD']['mean'])}, "
              f"MEV {fmt(o['MEV']['mean'])}, ADT {fmt(o['ADT']['mean'])} s over {o['num_episodes']} finished "
              f"episodes ({summary['num_unfinished']} more still running, left out), "
              f"{summary.get('num_diverged', 0)} diverged"
              + (f", {summary['num_runs']} runs" if summary.get("num_runs", 1) > 1 else "")
              + f" in {m['wall_s']:.1f} s")
