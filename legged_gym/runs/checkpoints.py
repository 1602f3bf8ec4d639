"""Run folders as the scripts read them: the saved run (config.json, migrated), a resumed training's
chain of folders, the training budget behind a checkpoint, and the check that a checkpoint is of a
task the caller accepts (every checkpoint error found before any rollout)."""

import os

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.runs.migrate import migrate_run
from legged_gym.utils.checkpoints import CheckpointError, model_iteration, read_checkpoint, resolve_model, run_config
from legged_gym.utils.cli import error_line
from legged_gym.utils.config import update_from_dict
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import ENV_COUNTS, check_counts


def saved_run(checkpoint: str, check: bool = True) -> dict:
    """The run's config.json beside `checkpoint` (a model_N.pt or the run folder), its env config's keys
    where today's configs have them and its train config with the defaults it ran with (runs/migrate.py),
    checked against its task's registered configs (apply_saved_run) unless `check` is False (compose, which
    checks it as it applies it), so that every reader of a run (a resume, slim_checkpoint, evaluate's
    headers) refuses a corrupt one in one line. A task this install does not register is left to the
    caller, which names it."""
    config = run_config(checkpoint)
    try:
        config = migrate_run(config)
    except ValueError as err:  # a bad value, as apply_saved_run's (play too refuses it, not only a strict reader)
        raise ValueError(f"{_config_file(checkpoint)}: {err}") from None
    if check and config["task"] in task_registry.task_classes:
        apply_saved_run(config, *task_registry.get_cfgs(config["task"]), checkpoint)
    return config


def apply_saved_run(config: dict, env_cfg, train_cfg, checkpoint: str) -> None:
    """A saved run's env and train configs (`config`, as saved_run reads it) over `env_cfg` and `train_cfg`,
    in place: each value checked as --set checks one (utils.config.checked_value: its default's type, a
    finite number, a section where one is expected), and the env config's counts (ENV_COUNTS). KeyError or
    ValueError in one line naming the config.json and the key."""
    try:
        update_from_dict(env_cfg, config.get("env_cfg", {}), "env_cfg.")
        update_from_dict(train_cfg, config.get("train_cfg", {}), "train_cfg.")
        check_counts(env_cfg, ENV_COUNTS)
    except (KeyError, ValueError) as err:
        raise type(err)(f"{_config_file(checkpoint)}: {error_line(err)}") from None


def _config_file(checkpoint: str) -> str:
    """The config.json of a model_N.pt or run folder, where run_config reads it."""
    run_dir = checkpoint if os.path.isdir(checkpoint) else os.path.dirname(os.path.abspath(checkpoint))
    return os.path.join(run_dir, "config.json")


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


def leg_starts(chain: list) -> list:
    """The first iteration of each leg after the first of a resumed training (resume_chain's folders, oldest
    first): the one after the model_N.pt its config.json resumed from."""
    starts = []
    for leg in chain[1:]:
        parent = run_config(leg).get("resumed_from") or ""
        if model_iteration(parent) is None:
            raise CheckpointError(f"{leg}: its config.json's resumed_from is not a model_N.pt: {parent!r}")
        starts.append(model_iteration(parent) + 1)
    return starts


def episode_iterations(run_dir: str) -> float:
    """Training iterations a full-length episode of the run spans (its episode length over the control step
    and the steps per env of an iteration), from its config.json over its task's configs."""
    config = saved_run(run_dir, check=False)
    env_cfg, train_cfg = task_registry.get_cfgs(config["task"])
    apply_saved_run(config, env_cfg, train_cfg, run_dir)
    control_dt = env_cfg.sim.dt * env_cfg.sim.decimation
    return env_cfg.env.episode_length_s / control_dt / train_cfg.runner.num_steps_per_env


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


def trained_sphere_radius(checkpoint: str):
    """R_s^t of the run that saved `checkpoint`: its exo camera's sphere radius (m), None for a run without
    a remote camera."""
    return saved_run(checkpoint).get("env_cfg", {}).get("exo_camera", {}).get("sphere_radius")


def describe_checkpoint(spec: str, expected_tasks=None) -> dict:
    """{"path", "task", "training_budget"} of a run folder or model_N.pt, checked against the tasks the
    caller accepts: everything a result header records, and every checkpoint error, before any rollout."""
    path = resolve_model(spec)
    config = saved_run(path)  # checked: its training budget reads the run's counts
    check_task(path, config["task"], expected_tasks)
    return {"path": os.path.abspath(path), "task": config["task"], "training_budget": training_budget(path, config)}
