"""Train a task: `python legged_gym/scripts/train.py --task go2_parkour_teacher --headless`.

Logs, TensorBoard events, config.json and model_N.pt go to logs/<experiment>/<date_run>/: the
save_interval multiples and the latest checkpoint, written once runner.latest_save_interval_s seconds
(30; 0: every iteration) have passed since the last write. SIGTERM or Ctrl-C stops the run at the next
control step, keeping the last complete iteration's model_N.pt (exit status 128 + the signal's number),
so `--resume` continues from there; a second one quits at once. A run whose rollout storage would not
fit in the free memory stops before allocating it.
"""

import importlib.util
import json
import os
import signal
import sys

import numpy as np
import torch
import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.runs import RunSpec, compose
from legged_gym.runs.checkpoints import saved_run
from legged_gym.runs.command_line import ENV_SET_KEYS
from legged_gym.utils import checkpoints, cli, distributed
from legged_gym.utils.config import class_to_dict
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.outputs import check_folder, is_folder_name
from legged_gym.utils.training import CPU_ENVS, check_rollout_fits, make_runner, save_configs
from rsl_rl_ext.runners.graceful_stop import TrainingStopped

TEACHER_EXPERIMENT = "go2_parkour_teacher"
# The training-config sections a resume must keep as the run had them, and the flag that sets a key.
RESUMED_TRAIN_SECTIONS = ("algorithm", "student")  # what --set (and --backbone) may change
RESUME_FLAGS = {"student.backbone": "--backbone "}
SHIPPED_TEACHER = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_parkour_teacher")  # students' default
# rsl-rl's log writers (runner.logger: --logger, or --set runner.logger=neptune), each importing the package
# of its name.
LOGGERS = ("tensorboard", "wandb", "neptune")


def setup(args):
    """Configs, env and runner of a run (checkpoints loaded); returns (runner, log_dir, max_iterations)."""
    env_cfg, train_cfg, _ = compose(RunSpec(task=args.task, args=args))
    _check_run_folder(train_cfg.runner, args)
    _check_logger_installed(train_cfg.runner.logger)
    world, rank, local_rank = distributed.ranks()
    device = distributed.rank_device(args.device, local_rank)
    env_cfg.seed = train_cfg.seed = train_cfg.seed + rank  # each rank collects different data
    torch.manual_seed(train_cfg.seed)  # rank 0's initial weights are broadcast to the others
    np.random.seed(train_cfg.seed)
    if device == "cpu":
        wp.set_device("cpu")
    else:
        torch.cuda.set_device(device)  # each rank's streams, graphs and allocations on its own GPU
    r = train_cfg.runner
    resume_path = checkpoints.resolve_checkpoint(r.experiment_name, r.load_run, r.checkpoint) if r.resume else None
    resumed = checkpoints.read_checkpoint(resume_path) if resume_path else None
    if resumed is not None and resumed.get("weights_only"):
        raise checkpoints.CheckpointError(
            f"{resume_path} is a finished model (weights only, from slim_checkpoint.py): it plays, evaluates and "
            "can be distilled from, but holds no optimiser state to resume; resume from its run's model_N.pt")
    if resumed is not None and checkpoints.checkpoint_kind(resumed) != env_cfg.env.kind:
        raise checkpoints.CheckpointError(
            f"{resume_path} is a {checkpoints.checkpoint_kind(resumed)} checkpoint and {args.task} trains a "
            f"{env_cfg.env.kind}: resume a run of this task" + (
                " (a teacher is distilled from with --teacher)" if env_cfg.env.kind == "student" else ""))
    if resume_path is not None:
        _check_resume_keeps_the_run(resume_path, env_cfg, train_cfg)
    teacher_path = _teacher_checkpoint(args, r) if resume_path is None else None
    if resume_path is not None and args.teacher is not None:  # said, not refused: the legs' commands pass both
        print(f"[train] --teacher {args.teacher} is not read on --resume: the student checkpoint carries the "
              "teacher it distils from", flush=True)
    log_dir = checkpoints.new_run_dir(r.experiment_name, r.run_name) if rank == 0 else None
    if log_dir is not None:
        check_folder(log_dir, "the log folder")
    if device == "cpu" and env_cfg.env.num_envs > CPU_ENVS:
        print(f"[train] {args.task} at {env_cfg.env.num_envs} envs is sized for a GPU "
              f"({env_cfg.env.num_envs * r.num_steps_per_env:,} env-steps per iteration, a CPU makes a few hundred "
              "a second): on a CPU pass --num_envs 4", flush=True)
    env, _ = task_registry.make_env(args.task, env_cfg, device=device)
    check_rollout_fits(env, train_cfg, device)
    runner = make_runner(env, train_cfg, log_dir, device)
    if teacher_path is not None:
        print(f"[train] distilling from the teacher {teacher_path}")
        runner.load(teacher_path)
    if resume_path is not None:
        print(f"[train] resuming from {resume_path}")
        runner.load(resume_path)
        runner.current_learning_iteration += 1  # the loaded iteration is done; continue after it
        env_state = resumed.get("env_state")
        if env_state is not None:  # the curriculum continues at the saved terrain levels
            env.restore_curriculum(env_state)
        # Step-count schedules (the action-delay switch) continue where the run stopped.
        env.common_step_counter = runner.current_learning_iteration * r.num_steps_per_env
    if rank == 0:
        save_configs(log_dir, env_cfg, train_cfg, {"task": args.task, "resumed_from": resume_path,
                                                   "teacher": teacher_path, "world_size": world, "argv": sys.argv})
    print(f"[train] rank {rank}/{world}: task {args.task}, {env.num_envs} envs on {device}, logging to {log_dir}")
    return runner, log_dir, r.max_iterations


def train(args):
    runner, log_dir, iterations = setup(args)
    try:
        with runner.logger.stop_request.installed():
            runner.learn(num_learning_iterations=iterations, init_at_random_ep_len=True)
    except TrainingStopped as stop:
        if log_dir is not None:
            saved = "nothing saved"
            if stop.iteration is not None:
                path = os.path.join(log_dir, f"model_{stop.iteration}.pt")
                if not os.path.isfile(path):  # stopped before rsl-rl saved it, or its save was not due
                    runner.save(path, now=True)
                saved = f"kept {path}"
            runner.logger.stop_logging_writer()
            print(f"[train] {stop}: {saved}", flush=True)
        sys.exit(128 + stop.signum)
    finally:
        distributed.leave_process_group()
    return log_dir


def _check_logger_installed(logger):
    """ValueError, one line, when the log writer's package is missing: rsl-rl imports it only in its first
    iteration, after the env is built and config.json written."""
    if logger in LOGGERS and importlib.util.find_spec(logger) is None:
        raise ValueError(f"--logger {logger} needs the {logger} package (pip install {logger})")


def _check_run_folder(runner, args):
    """The composed runner, whether a flag or --set gave it: a run under logs/<experiment>/ (one folder name
    each) and a run to load only for --resume (it would otherwise be ignored, the run starting from scratch);
    the error names the flag where one gave the value."""
    for key in ("experiment_name", "run_name"):
        name = getattr(runner, key)
        if (name or key == "experiment_name") and not is_folder_name(str(name)):
            raise ValueError(f"runner.{key} is one folder name (no '/', not '.', '..' or empty), got {name!r}")
    picked = [key for key in ("load_run", "checkpoint")
              if getattr(args, key) is not None or str(getattr(runner, key)) not in ("-1", "None")]
    if picked and not runner.resume:
        key = picked[0]
        given = f"--{key}" if getattr(args, key) is not None else f"runner.{key} = {getattr(runner, key)!r}"
        raise ValueError(f"{given} only picks what --resume continues from: add --resume (a student's teacher "
                         "is given with --teacher)")


def _check_resume_keeps_the_run(resume_path: str, env_cfg, train_cfg):
    """A resume keeps what the flags set: the student's R_s^t (--sphere_radius) and training laws (--laws),
    the action delay (--delay), the learning settings (--backbone, --set) and the terrain and depth latency
    (--env_set) must repeat the run's (its config.json beside the checkpoint; unchecked without one). The
    laws come first: they set values that --env_set may change too."""
    try:
        run = saved_run(resume_path)
    except checkpoints.CheckpointError:
        return
    saved = run.get("env_cfg", {})
    if env_cfg.env.kind == "student":
        trained = saved.get("exo_camera", {}).get("sphere_radius")
        if trained is not None and float(trained) != float(env_cfg.exo_camera.sphere_radius):
            raise ValueError(f"{resume_path} was trained with R_s = {trained} m, this resume would use "
                             f"{env_cfg.exo_camera.sphere_radius} m: pass --sphere_radius {trained}")
        laws = saved.get("env", {}).get("training_laws", "paper")  # runs saved before the choice: the paper's
        if laws != env_cfg.env.training_laws:
            raise ValueError(f"{resume_path} was trained under the {laws} laws, this resume would use the "
                             f"{env_cfg.env.training_laws} laws: pass --laws {laws}")
    checked = ((train_cfg, dict.fromkeys(RESUMED_TRAIN_SECTIONS), "--set", run.get("train_cfg", {})),
               (env_cfg, ENV_SET_KEYS, "--env_set", saved))
    for cfg, sections, setter, trained in checked:
        current = json.loads(json.dumps(class_to_dict(cfg)))
        for section, keys in sections.items():
            for key, value in trained.get(section, {}).items():
                if (keys is None or key in keys) and current.get(section, {}).get(key, value) != value:
                    name = f"{section}.{key}"
                    flag = RESUME_FLAGS.get(name, f"{setter} {name}=")
                    flag += value if isinstance(value, str) else json.dumps(value)
                    raise ValueError(f"{resume_path} was trained with {name} = {value!r}, this resume would use "
                                     f"{current[section][key]!r}: pass {flag}")
    control = saved.get("control", {})
    delayed_from_start = control.get("action_delay") == 1 and control.get("delay_switch_env_steps") is None
    if delayed_from_start and env_cfg.control.action_delay != 1:
        raise ValueError(f"{resume_path} was trained with --delay (one step of action delay from the start): "
                         "pass --delay to resume it")


def _teacher_checkpoint(args, runner_cfg):
    """Students distil from a teacher: --teacher RUN (under logs/go2_parkour_teacher/) or a model_N.pt."""
    if not hasattr(runner_cfg, "teacher_checkpoint"):
        if args.teacher is not None:
            raise ValueError(f"--teacher is for student tasks; '{args.task}' trains from scratch")
        return None
    teacher = args.teacher if args.teacher is not None else runner_cfg.teacher_checkpoint
    if teacher is None:
        if not os.path.isdir(SHIPPED_TEACHER):  # an install from a wheel carries no pretrained/
            raise ValueError(f"task '{args.task}' distils a teacher and this install ships none: "
                             "pass --teacher <run folder or model_N.pt>")
        teacher = SHIPPED_TEACHER
        print(f"[train] no --teacher: distilling from the shipped teacher {os.path.relpath(teacher)}")
    path = checkpoints.resolve_checkpoint(TEACHER_EXPERIMENT, teacher)
    if checkpoints.checkpoint_kind(checkpoints.read_checkpoint(path)) != "teacher":
        raise checkpoints.CheckpointError(
            f"--teacher {teacher}: {path} is a student checkpoint (student_state_dict); a student distils from a "
            f"teacher run, e.g. {os.path.relpath(SHIPPED_TEACHER)}")
    return path


def main(argv=None):
    args = cli.train_parser().parse_args(argv)
    try:
        train(args)
    except (checkpoints.CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {cli.error_line(err)}")
    except KeyboardInterrupt:  # before the run's stop handler is installed
        print("[train] interrupted before the first iteration: nothing saved", file=sys.stderr)
        sys.exit(128 + signal.SIGINT)


if __name__ == "__main__":
    main()
