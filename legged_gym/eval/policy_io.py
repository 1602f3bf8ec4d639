"""Load a trained policy from model_N.pt as it would run on the robot, for play and evaluation.

One entry point, `load_policy(checkpoint_path, env, train_cfg) -> InferencePolicy`, for both phases:
  * teacher (PPO checkpoint, `actor_state_dict`): `act_inference(proprio, history, scandots)`, i.e. the
    history encoder and velocity estimator instead of any privileged input;
  * student (DAgger checkpoint, `student_state_dict`): the multi-view student's deterministic forward on
    its observation groups, its recurrent state kept inside the InferencePolicy.
The kind is the task's (a train config with a `student` section plays a student); a checkpoint of the
other kind, or one whose weights do not fit the models this env builds, is a CheckpointError that names
the task the checkpoint was trained for (from the run's config.json).

Why the models are built here and not through the task's runner: a runner also allocates its rollout
storage (the student's is 2.65 MiB per env), which evaluation over thousands of envs cannot afford.
"""

from __future__ import annotations

from pathlib import Path

import torch
from rsl_rl.utils import resolve_class, resolve_obs_groups
from tensordict import TensorDict

from legged_gym.utils.checkpoints import CheckpointError, checkpoint_kind, read_checkpoint, run_config
from legged_gym.utils.training import runner_cfg
from rsl_rl_ext import export_student, export_teacher
from rsl_rl_ext.runners.load_errors import state_dict_mismatch

# kind → (train-config section and observation set of the played model, its checkpoint key)
KINDS = {"teacher": ("actor", "actor_state_dict"), "student": ("student", "student_state_dict")}


class InferencePolicy:
    """A trained policy fed only what a robot has; `act` and `reset` run under `torch.inference_mode()`.

    `kind` is "teacher" or "student", `model` the network (ParkourTeacher or MultiViewStudent, eval mode),
    `cameras` the depth cameras it reads (empty for the teacher).
    """

    kind: str
    cameras: tuple[str, ...] = ()

    def __init__(self, model: torch.nn.Module):
        self.model = model.eval()

    def act(self, obs: TensorDict, max_fresh: int | None = None) -> torch.Tensor:
        """Actions (N, 12) for the env's observation; a normal tensor, so the env may modify it in place.
        `max_fresh`: the env's `extras["max_fresh"]` of the step that produced `obs` (students skip their
        encoder between frames without a GPU read, and encode only the worlds a render step may reach),
        or None."""
        with torch.inference_mode():
            actions = self._act(obs, max_fresh)
        return actions.clone()  # outside inference mode: not an inference tensor

    def _act(self, obs: TensorDict, max_fresh: int | None) -> torch.Tensor:
        raise NotImplementedError

    def reset(self, dones: torch.Tensor) -> None:
        """Start new episodes for the envs with `dones` (N,) True or 1: their recurrent state is zeroed."""

    def export(self, out_dir: str | Path, metadata: dict) -> dict[str, Path]:
        """TorchScript + ONNX of the deployable network and `metadata` as JSON; returns the written paths."""
        raise NotImplementedError


class TeacherPolicy(InferencePolicy):
    kind = "teacher"

    def _act(self, obs: TensorDict, max_fresh: int | None) -> torch.Tensor:
        x, lay = obs["policy"], self.model.layout
        return self.model.act_inference(x[:, lay.proprio], x[:, lay.history], x[:, lay.scan])

    def export(self, out_dir, metadata):
        return export_teacher(self.model, out_dir, metadata)


class StudentPolicy(InferencePolicy):
    """The student with its GRU state; the policy group reaches it with everything but proprio and history zeroed.

    The env's policy group also carries the teacher's inputs (scandots, privileged terms, the true Δψ);
    the student is built not to read them, and zeroing them here makes that a property of the rollout.
    """

    kind = "student"

    def __init__(self, model: torch.nn.Module):
        super().__init__(model)
        self.cameras = tuple(model.cameras)
        lay = model.layout
        keep = torch.zeros(lay.num_obs, device=next(model.parameters()).device)
        keep[lay.proprio] = 1.0
        keep[slice(*lay.yaw_slice)] = 0.0  # Δψ: the student predicts it from depth
        keep[lay.history] = 1.0
        self._keep = keep
        self._groups = list(model.obs_groups)
        model.reset()  # no state until the first frame

    def _act(self, obs: TensorDict, max_fresh: int | None) -> torch.Tensor:
        deployable = {g: obs[g] for g in self._groups}
        deployable["policy"] = obs["policy"] * self._keep
        with self.model.frames_hint(max_fresh):
            return self.model(TensorDict(deployable, batch_size=obs.batch_size, device=obs.device))

    def reset(self, dones: torch.Tensor) -> None:
        with torch.inference_mode():
            self.model.reset(dones)

    def export(self, out_dir, metadata):
        return export_student(self.model, out_dir, metadata)


def policy_kind(train_cfg) -> str:
    """The kind of policy a task plays: "student" if its train config has a student section (DAgger), else "teacher"."""
    return "student" if hasattr(train_cfg, "student") else "teacher"


def trained_task(checkpoint_path: str) -> str:
    """Task named in the run's config.json (written by train.py), or 'unknown' without a readable one."""
    try:
        return run_config(checkpoint_path)["task"]
    except CheckpointError:
        return "unknown"


def _describe(kind: str, train_cfg) -> str:
    if kind == "teacher":
        return f"a teacher ({train_cfg.actor.class_name.rsplit(':', 1)[-1]})"
    s = train_cfg.student
    return f"a student ({s.class_name.rsplit(':', 1)[-1]}, cameras {s.cameras}, b_t input {s.use_remote_flag})"


def build_model(env, train_cfg, kind: str) -> torch.nn.Module:
    """The untrained played model of `kind` for `env`, as the task's algorithm constructs it."""
    section, _ = KINDS[kind]
    cfg = runner_cfg(train_cfg)
    model_class, model_cfg = resolve_class(cfg[section])
    obs = env.get_observations()
    groups = resolve_obs_groups(obs, cfg["obs_groups"], [section])
    return model_class(obs, groups, section, env.num_actions, **model_cfg).to(env.device)


def check_policy_kind(checkpoint_path: str, saved: dict, train_cfg) -> str:
    """The kind `train_cfg` plays ("teacher" or "student"); CheckpointError when `saved` (the checkpoint as
    read) holds the other kind (e.g. a teacher checkpoint for a student task). Needs no env, so a script
    checks it before building one."""
    kind = policy_kind(train_cfg)
    found = checkpoint_kind(saved)
    if found != kind:
        hint = ("train a student from it: train.py --task <student task> --teacher <its run>" if found == "teacher"
                else "play it with the student task it was trained for")
        raise CheckpointError(
            f"checkpoint {checkpoint_path} is a {found} checkpoint (trained for task "
            f"'{trained_task(checkpoint_path)}'), but this task plays {_describe(kind, train_cfg)}; {hint}"
        )
    return kind


def load_policy(checkpoint_path: str, env, train_cfg, saved: dict | None = None) -> InferencePolicy:
    """The checkpoint's policy for `env` (kind from `train_cfg`), in eval mode on the env's device;
    `saved`: the checkpoint as already read (read_checkpoint), else it is read now.

    Raises CheckpointError when the file is missing or unreadable, when it holds the other kind of
    policy (check_policy_kind), or when its weights do not fit the model this env and train config
    build (another task's cameras, observation size, ...).
    """
    saved = read_checkpoint(checkpoint_path, env.device) if saved is None else saved
    kind = check_policy_kind(checkpoint_path, saved, train_cfg)
    model = build_model(env, train_cfg, kind)
    try:
        model.load_state_dict(saved[KINDS[kind][1]])
    except RuntimeError as err:
        raise CheckpointError(
            f"checkpoint {checkpoint_path} (trained for task '{trained_task(checkpoint_path)}') does not fit "
            f"{_describe(kind, train_cfg)} on {env.obs_buf.shape[1]} observations and {env.num_actions} "
            f"actions: {state_dict_mismatch(err)}"
        ) from err
    # The env continues the training's step count, so schedules that depend on it (the teacher's
    # action-delay switch) are the ones the checkpoint was trained under.
    env.common_step_counter = (int(saved.get("iter", 0)) + 1) * train_cfg.runner.num_steps_per_env
    return StudentPolicy(model) if kind == "student" else TeacherPolicy(model)
