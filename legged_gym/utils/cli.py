"""Command-line flags of legged_gym's scripts (legged_gym/runs/command_line.py applies them to the configs)."""

import argparse
import json

import torch

# The number types, re-exported: the scripts name them cli._positive and so on.
from legged_gym.utils.number_flags import (  # noqa: F401
    _finite, _non_negative, _non_negative_int, _port, _positive, _positive_int, _seed, _unit_interval)
from legged_gym.utils.outputs import is_folder_name
from legged_gym.utils.training_laws import TRAINING_LAWS


def error_line(err: Exception) -> str:
    """The one line a script stops with: the message itself (a KeyError's str() adds quotes)."""
    return str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)


def _run_name(text: str) -> str:
    """--run_name: one folder name, the suffix of logs/<experiment>/<date>_<run_name>; a '/' (or '.', '..',
    nothing) would write the run outside its experiment's folder, or leave an empty folder behind."""
    if not is_folder_name(text):
        raise argparse.ArgumentTypeError(f"a run name is one folder name (no '/', not '.', '..' or empty), "
                                         f"got {text!r}")
    return text


def default_device() -> str:
    return "cuda:0" if torch.cuda.is_available() else "cpu"


def _task_and_run(text: str) -> tuple:
    """TASK=RUN, TASK a registered task."""
    from legged_gym.utils.task_registry import task_registry  # the registry fills as legged_gym.envs loads

    task, sep, run = text.partition("=")
    if not sep or not run:
        raise argparse.ArgumentTypeError(f"expected TASK=RUN, got {text!r}")
    try:
        task_registry.get_task_class(task)
    except KeyError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return task, run


def assignment(text: str) -> tuple:
    """SECTION.KEY=VALUE, VALUE read as JSON where it parses (120, 0.5, true, [1, 2]), else as a string."""
    key, sep, value = text.partition("=")
    if not sep or "." not in key:
        raise argparse.ArgumentTypeError(f"expected SECTION.KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def _device(text: str) -> str:
    try:
        dev = torch.device(text)
    except RuntimeError as err:
        raise argparse.ArgumentTypeError(f"not a torch device: {text!r}") from err
    if dev.type not in ("cpu", "cuda"):
        raise argparse.ArgumentTypeError(f"device must be cpu or cuda[:N], got {text!r}")
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise argparse.ArgumentTypeError(f"device {text!r} asked for but CUDA is not available here")
    return text


def sphere_radius_flag(parser, help_text: str):
    """--sphere_radius R: R_s, the radius (m) of the remote camera's position sphere, in every script."""
    parser.add_argument("--sphere_radius", type=_non_negative, metavar="R_S", help=help_text)


def base_parser(description: str, default_task: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=description, allow_abbrev=False)  # --num_env is a typo, not --num_envs
    p.add_argument("--task", default=default_task, help="registered task name")
    p.add_argument("--num_envs", type=_positive_int, help="override env.num_envs")
    p.add_argument("--seed", type=_seed, help="override the seed")
    p.add_argument("--device", type=_device, default=default_device(),
                   help="cpu or cuda[:N] (default: cuda if present)")
    p.add_argument("--headless", action="store_true", help="no viewer window")
    p.add_argument("--experiment_name", help="log folder under logs/ (default: the task's)")
    p.add_argument("--run_name", type=_run_name, help="suffix of the run folder")
    p.add_argument("--load_run", help="run folder to load from (default: the latest)")
    p.add_argument("--checkpoint", type=int, help="model_N.pt to load (default: the last)")
    return p


def train_parser() -> argparse.ArgumentParser:
    p = base_parser("Train a policy (PPO teacher or DAgger student).", "go2_parkour_teacher")
    p.add_argument("--max_iterations", type=_positive_int, help="learning iterations to run")
    p.add_argument("--resume", action="store_true", help="continue from --load_run/--checkpoint")
    p.add_argument("--logger", choices=("tensorboard", "wandb"), help="log writer")
    p.add_argument("--teacher", help="student only: teacher run folder (or checkpoint file) to distil from")
    p.add_argument("--delay", action="store_true",
                   help="one control step of action delay from the first step (the teacher otherwise "
                        "switches it on after 8k iterations; the students always have it)")
    sphere_radius_flag(p, "student only: R_s^t (m), the radius of the remote camera's position perturbation")
    p.add_argument("--backbone", choices=("compact", "pooled", "baseline"),
                   help="student only: the CNN per camera (default: the task's; rsl_rl_ext.modules.student)")
    p.add_argument("--set", dest="assignments", type=assignment, action="append", default=[],
                   metavar="SECTION.KEY=VALUE",
                   help="set a training-config value, e.g. algorithm.gradient_length=120 (repeatable; saved in "
                        "config.json, and a resume must repeat it)")
    p.add_argument("--env_set", dest="env_assignments", type=assignment, action="append", default=[],
                   metavar="SECTION.KEY=VALUE",
                   help="set a terrain-config value, e.g. terrain.max_init_terrain_level=9, or a student's "
                        "depth.latency_steps (repeatable; saved in config.json, and a resume must repeat it)")
    p.add_argument("--laws", choices=TRAINING_LAWS,
                   help="student only: the training laws, paper (the paper's text; default) or reference (the "
                        "released code's training); docs/protocols.md, 'Training laws'")
    return p

