"""The command line over a run's configs (layer 4 of `compose`), applied once: the flags that were
given (an unset flag keeps what the layers below set), and the checkpoint those flags name."""

from legged_gym.eval.protocols import has_remote_camera
from legged_gym.utils.checkpoints import resolve_checkpoint
from legged_gym.utils.config import set_value
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training_laws import apply_training_laws

# What --env_set may change, section → its keys (None: any), the depth keys on students only: a resume
# checks them against the run's (train.py). depth.latency_steps trains, say, under the released laws at the
# paper's 20 ms (`--laws reference --env_set depth.latency_steps=1`).
# depth.max_first_frames bounds the worlds a frame starts at once (DelayedFrameBuffer).
# sim.compile_env_step fuses the env step's kernels (the same numbers to float32 rounding).
ENV_SET_KEYS = {"terrain": None, "depth": ("latency_steps", "max_first_frames"), "sim": ("compile_env_step",)}
RUNNER_FLAGS = ("experiment_name", "run_name", "load_run", "checkpoint", "max_iterations", "logger")
# Student-only flags and what a teacher task lacks for them; the remote camera's flags are refused on an
# onboard-only student too.
REMOTE_CAMERA_FLAGS = ("sphere_radius", "rd", "drop_at")
STUDENT_FLAGS = {**dict.fromkeys(REMOTE_CAMERA_FLAGS, "has no remote camera"), "laws": "trains without cameras",
                 "backbone": "has no depth encoder"}


def apply_command_line(args, env_cfg, train_cfg) -> list:
    """Copy the flags of `args` that were given onto the configs; the flags applied, in order.
    ValueError for a student-only flag on a teacher task or a remote camera's flag on a student that reads
    none (it would be ignored), KeyError or ValueError for a bad --set or --env_set."""
    given = [flag for flag in STUDENT_FLAGS if getattr(args, flag, None) is not None]
    if env_cfg.env.kind != "student" and given:
        raise ValueError(f"--{given[0]} is for student tasks; '{args.task}' {STUDENT_FLAGS[given[0]]}")
    remote = [flag for flag in given if flag in REMOTE_CAMERA_FLAGS]
    if remote and not has_remote_camera(env_cfg):
        raise ValueError(f"--{remote[0]} acts on the remote camera; the model of '{args.task}' reads none "
                         f"(cameras: {env_cfg.depth.cameras})")
    applied = []
    if getattr(args, "num_envs", None) is not None:
        env_cfg.env.num_envs = args.num_envs
        applied.append("num_envs")
    if getattr(args, "seed", None) is not None:
        env_cfg.seed = train_cfg.seed = args.seed
        applied.append("seed")
    for flag in RUNNER_FLAGS:
        if getattr(args, flag, None) is not None:
            setattr(train_cfg.runner, flag, getattr(args, flag))
            applied.append(flag)
    if getattr(args, "resume", False):
        train_cfg.runner.resume = True
        applied.append("resume")
    if getattr(args, "delay", False):
        env_cfg.control.action_delay = 1
        env_cfg.control.delay_switch_env_steps = None
        applied.append("delay")
    if "rd" in given:
        env_cfg.remote_dropout.mode = args.rd
    if "sphere_radius" in given:
        env_cfg.exo_camera.sphere_radius = args.sphere_radius
    if "laws" in given:  # after R_s^t, on which the reference exo pose law depends
        apply_training_laws(env_cfg, args.laws)
    if "backbone" in given:
        train_cfg.student.backbone = args.backbone
    for key, value in getattr(args, "assignments", []):
        set_value(train_cfg, key, value)
        applied.append(f"set {key}")
    for key, value in getattr(args, "env_assignments", []):
        section, _, name = key.partition(".")
        keys = ENV_SET_KEYS.get(section, ())  # an unknown section: no key
        if keys is not None and name not in keys:
            allowed = (f"{s}.KEY" if names is None else ", ".join(f"{s}.{n}" for n in names)
                       for s, names in ENV_SET_KEYS.items())
            raise ValueError(f"--env_set {key}: only {', '.join(allowed)} (what a resume checks)")
        if section == "depth" and env_cfg.env.kind != "student":
            raise ValueError(f"--env_set {key} is for student tasks; '{args.task}' trains without cameras")
        set_value(env_cfg, key, value)
        if key == "depth.latency_steps" and not 0 <= env_cfg.depth.latency_steps <= env_cfg.depth.update_interval:
            raise ValueError(f"--env_set {key}: control steps from a frame's render to the policy, 0 to the "
                             f"{env_cfg.depth.update_interval} between frames, got {env_cfg.depth.latency_steps}")
        if key == "depth.max_first_frames" and env_cfg.depth.max_first_frames < 0:
            raise ValueError(f"--env_set {key}: the most worlds a frame starts at once, 0 for no bound, got "
                             f"{env_cfg.depth.max_first_frames}")
        applied.append(f"env_set {key}")
    return applied + [flag for flag in given if flag != "drop_at"]


def checkpoint_of(args) -> str:
    """The model_N.pt the flags name (--experiment_name, --load_run, --checkpoint), each unset one the
    task's own (its latest run and last iteration by default)."""
    runner = task_registry.get_cfgs(args.task)[1].runner
    pick = lambda flag: getattr(runner, flag) if getattr(args, flag, None) is None else getattr(args, flag)  # noqa: E731
    return resolve_checkpoint(pick("experiment_name"), pick("load_run"), pick("checkpoint"))
