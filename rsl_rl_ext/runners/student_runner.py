"""Distillation runner for the multi-view student (``DAgger`` + ``MultiViewStudent`` + ``ParkourTeacher``).

``load(path)`` takes either checkpoint:
  * a PPO teacher checkpoint (``actor_state_dict``): loads the teacher and seeds the student's head,
    estimator and history encoder from it; the iteration count stays 0;
  * a student checkpoint (``student_state_dict``): resumes student, teacher, optimiser and iteration.
A checkpoint that does not fit the models built for this env (another task, obs size or architecture)
raises ValueError saying so. Checkpoints are written atomically, the latest once
``runner.latest_save_interval_s`` have passed since the last write (``IterationCheckpoints``).
"""

from __future__ import annotations

from rsl_rl.env import VecEnv
from rsl_rl.runners import DistillationRunner

from rsl_rl_ext.algorithms.dagger import DAgger
from rsl_rl_ext.algorithms.storage_size import storage_bytes_per_env
from rsl_rl_ext.runners.atomic_save import IterationCheckpoints
from rsl_rl_ext.runners.distributed import CpuCapableDistributed
from rsl_rl_ext.runners.episode_logger import DeviceLogging
from rsl_rl_ext.runners.load_errors import CheckedLoad


class StudentRunner(CheckedLoad, IterationCheckpoints, DeviceLogging, CpuCapableDistributed, DistillationRunner):
    """rsl-rl's ``DistillationRunner`` with clear checkpoint errors and a checkpoint per iteration."""

    alg: DAgger

    def __init__(self, env: VecEnv, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir, device)
        per_env = storage_bytes_per_env(self.alg.storage)
        print(
            f"[student] rollout storage {per_env / 2**20:.2f} MiB per env, "
            f"{per_env * env.num_envs / 2**30:.2f} GiB for {env.num_envs} envs"
        )

    def fitted_models(self) -> str:
        teacher = self.alg.teacher
        return (f"the models built for this env (teacher {type(teacher).__name__} on {teacher.obs_dim} observations, "
                f"{self.env.num_actions} actions; student {type(self.alg.student).__name__})")

    def checkpoint_kinds(self) -> str:
        return "neither a PPO teacher checkpoint (actor_state_dict) nor a student checkpoint (student_state_dict)"
