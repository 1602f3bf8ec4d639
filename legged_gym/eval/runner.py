"""Evaluate one checkpoint under an `Evaluation` (legged_gym.runs: a protocol and its conditions): build
the env, load the deployable policy, roll out, record every finished episode, summarise; `runs` repeats
that with the next env seeds on the same tiles and summarises the runs' pooled episodes. The conditions
(RD mode, R_s^e) share one env, one block of the protocol's worlds each, each block recorded on its own:
the R_s grid takes 6 rollouts instead of 36, a combined model's three table rows one.

The env resets finished envs inside `step()`; what the recorder needs about the step itself comes
from the step's return: reward and done, and its `extras["step"]` (envs.base.legged_robot.StepInfo:
failure, the goals reached, the feet in contact on an edge cell, ours and the released code's). b_t is
read before the step (its frame decision comes after the reset, so a done env's value read
afterwards would belong to the next episode); the terrain type is the env's fixed tile (curriculum
off). All of it is tensor work on the env's device: no per-env Python loop and no host sync per step
(the student policy's one-per-step read of its frame flag aside).
"""

import contextlib
import dataclasses
import io
import os
import sys
import time
from dataclasses import dataclass

import torch
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.eval.episodes import EpisodeRecorder, EpisodeSet
from legged_gym.eval.metrics import run_stats, summarize_runs
from legged_gym.eval.protocols import eval_settings, get_protocol, has_remote_camera
from legged_gym.runs import Evaluation, RunSpec, compose
from legged_gym.runs.checkpoints import describe_checkpoint, trained_sphere_radius
from legged_gym.utils.checkpoints import recorded_path
from legged_gym.utils.task_registry import task_registry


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
        self._friction = env.scene.randomizer.contact_friction().clone()  # the episode's, before a reset

    def after(self, rewards: torch.Tensor, dones: torch.Tensor, extras: dict) -> dict:
        step, done = extras["step"], dones.bool()
        return dict(reward=rewards, done=done, failed=step.fell & done, goal_index=step.goal_index,
                    feet_on_edge_contact=step.feet_on_edge, feet_on_reference_edge=step.feet_on_reference_edge,
                    connected=self._connected, terrain_type=self.terrain_type, tile=self.tile,
                    diverged=step.diverged & done, distance=self._distance, friction=self._friction)


class _ProgressLines:
    """The progress of a rollout whose stderr is not a terminal (a log file, nohup): a line at every tenth
    of the steps, with the time spent and the time left, where a bar would fill a log with redraws."""

    def __init__(self, steps: int, label: str, parts: int = 10):
        self.steps, self.label, self.done, self.start = steps, label or "rollout", 0, time.monotonic()
        self.marks = {round(steps * k / parts) for k in range(1, parts)}

    def update(self):
        self.done += 1
        if self.done in self.marks:
            spent = time.monotonic() - self.start
            print(f"[evaluate] {self.label}: step {self.done}/{self.steps}, {spent:.0f} s, "
                  f"~{spent * (self.steps - self.done) / self.done:.0f} s left", flush=True)

    def close(self):
        pass


def _progress(steps: int, label: str, enabled: bool):
    """A bar on a terminal, lines in a log, nothing when disabled."""
    if not enabled:
        return None
    if not sys.stderr.isatty():
        return _ProgressLines(steps, label)
    try:
        from tqdm import tqdm
    except ImportError:
        return _ProgressLines(steps, label)
    return tqdm(total=steps, desc=label, unit="step", leave=False, mininterval=1.0)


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
        hint = extras.get("max_fresh")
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
@dataclass(frozen=True)
class Rollouts:
    """How an evaluation is rolled out: `steps` control steps (None: the protocol's) on `device`, `runs`
    runs from run `first_run` (each its own env seed, protocols.env_seed), the steps' progress (a bar on a
    terminal, a line per tenth in a log) labelled `label`, and `quiet` hiding what building the env and
    the models prints (model summaries)."""

    steps: int | None = None
    device: str = "cpu"
    runs: int = 1
    first_run: int = 0
    label: str = ""
    progress: bool = True
    quiet: bool = True


def build(checkpoint: str, evaluation: Evaluation, device: str = "cpu", quiet: bool = True):
    """(env, policy, env_cfg, provenance) of a resolved checkpoint under an evaluation (runs.compose).

    Raises CheckpointError when the weights do not fit the models the run's task builds, ValueError for a
    condition the model cannot have.
    """
    from legged_gym.eval.policy_io import load_policy  # the deployable-policy loader (teacher or student)

    env_cfg, train_cfg, provenance = compose(RunSpec(checkpoint=checkpoint, variant=evaluation))
    if torch.device(device).type == "cpu":
        wp.set_device("cpu")
    torch.manual_seed(env_cfg.seed)
    with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
        env, _ = task_registry.make_env(provenance["task"], env_cfg, device=device)
        policy = load_policy(checkpoint, env, train_cfg)
    return env, policy, env_cfg, provenance


def check_loads(spec: str, expected_tasks=None, device: str = "cpu", assignments: tuple = ()) -> dict:
    """describe_checkpoint, and the policy loaded into a one-env build of its task (with the
    evaluation's training-config assignments): every checkpoint or --set error of a long evaluation,
    found before its first rollout."""
    info = describe_checkpoint(spec, expected_tasks)
    build(info["path"], Evaluation(get_protocol("paper"), num_envs=1, assignments=assignments), device=device)
    return info


def evaluate(checkpoint: str, evaluation: Evaluation, rollouts: Rollouts = Rollouts(), expected_tasks=None) -> list:
    """metrics.summarize_runs() of each condition of `evaluation`, plus "meta": what was evaluated and how.

    checkpoint: a run folder or model_N.pt, whose task (its config.json's) must be one of `expected_tasks`
    (None: any). One env holds one block of worlds per condition (`Evaluation`), each block recorded on
    its own: one summary per condition, in order. Raises CheckpointError for a missing, unreadable or
    incompatible checkpoint, ValueError for a condition the model cannot have.
    """
    if rollouts.runs < 1 or rollouts.first_run < 0:
        raise ValueError(f"runs must be >= 1 and first_run >= 0, got {rollouts.runs} and {rollouts.first_run}")
    info = describe_checkpoint(checkpoint, expected_tasks)
    steps = evaluation.protocol.steps if rollouts.steps is None else rollouts.steps
    blocks = len(evaluation.conditions)
    block_runs, wall, first = [[] for _ in range(blocks)], 0.0, None
    for run in range(rollouts.first_run, rollouts.first_run + rollouts.runs):
        env, policy, env_cfg, provenance = build(info["path"], dataclasses.replace(evaluation, run=run),
                                                 rollouts.device, rollouts.quiet)
        if first is None:  # what the summaries' meta records
            first = (env_cfg, provenance, getattr(policy, "kind", None))
        start = time.perf_counter()
        label = (rollouts.label or info["task"]) + (f" run {run}" if rollouts.runs > 1 else "")
        episodes = rollout(env, policy, steps, label, rollouts.progress, blocks=blocks)
        wall += time.perf_counter() - start
        for block, ep in zip(block_runs, episodes, strict=True):
            block.append(run_stats(ep, env_cfg.seed, env_cfg.terrain.seed, env.terrain.difficulty.reshape(-1)))
        del env, policy  # the next run builds its own
    env_cfg, provenance, policy_kind = first
    radius = env_cfg.exo_camera.sphere_radius if has_remote_camera(env_cfg) else None
    radii = radius if isinstance(radius, tuple) else (radius,) * blocks
    block_envs, device = provenance["block_envs"], rollouts.device
    meta = {"task": info["task"], "checkpoint": recorded_path(info["path"]), "policy_kind": policy_kind,
            "training_budget": info["training_budget"], "protocol": provenance["protocol"],
            "rs_train": trained_sphere_radius(info["path"]),
            "ego_pitch_range_deg": list(env_cfg.ego_camera.pitch_range_deg) if env_cfg.env.kind == "student" else None,
            "assignments": provenance["assignments"], "steps": steps, "num_envs": block_envs, "device": str(device),
            "card": device_card(device), "wall_s": wall,
            "env_steps_per_s": steps * block_envs * blocks * rollouts.runs / wall if wall > 0 else None,
            "settings": eval_settings(env_cfg)}
    if blocks > 1:  # one env, one block of worlds per condition
        meta["evaluated_with"] = [[c.rd_mode, r] for c, r in zip(evaluation.conditions, radii, strict=True)]
    summaries = []
    for condition, radius, stats in zip(evaluation.conditions, radii, block_runs, strict=True):
        summary = summarize_runs(stats)
        summary["meta"] = {**meta, "rd_mode": condition.rd_mode, "rs_eval": radius,
                           "env_seeds": [run["env_seed"] for run in summary["runs"]]}
        summaries.append(summary)
    return summaries


def one_line(summary: dict, label: str) -> str:
    """The progress line printed per evaluation."""
    o, m = summary["overall"], summary["meta"]
    fmt = lambda x: "nan" if x != x else f"{x:.2f}"  # noqa: E731
    return (f"[evaluate] {label}: {m['task']} {os.path.basename(m['checkpoint'])}, {m['protocol']}, RD {m['rd_mode']}"
            + (f", R_s^e {m['rs_eval']:.1f} (exo pose drawn per {m['settings']['depth']['exo_resample']})"
               if m["rs_eval"] is not None else "")
            + f" → AER {fmt(o['AER']['mean'])}, TSR {fmt(o['TSR']['mean'])} %, MXD {fmt(o['MXD']['mean'])}, "
              f"MEV {fmt(o['MEV']['mean'])}, ADT {fmt(o['ADT']['mean'])} s over {o['num_episodes']} finished "
              f"episodes ({summary['num_unfinished']} more still running, left out), "
              f"{summary.get('num_diverged', 0)} diverged"
              + (f", {summary['num_runs']} runs" if summary.get("num_runs", 1) > 1 else "")
              + f" in {m['wall_s']:.1f} s")
