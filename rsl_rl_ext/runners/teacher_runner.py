"""On-policy runner for the ROA teacher (``PPOROA`` + ``ParkourTeacher``).

rsl-rl's ``OnPolicyRunner.learn`` runs rollout → ``alg.update()`` → log → save with no per-iteration
hook, so the iteration schedule (history-latent rollout and adaptation update every
``dagger_update_freq`` iterations) lives in ``PPOROA``: this runner seeds it with the iteration it
starts (or resumes) from, and otherwise keeps rsl-rl's loop and TensorBoard logging (its per-step
bookkeeping kept on the device: ``DeviceEpisodeLogger``).
A checkpoint whose weights do not fit the teacher built for this env raises ValueError saying so
(``CheckedLoad``). Checkpoints carry the extra optimisers (``PPOROA.save``) and the env's terrain levels; they
are written atomically, the latest once ``runner.latest_save_interval_s`` have passed since the last write
(``IterationCheckpoints``).
"""

from __future__ import annotations

from rsl_rl.runners import OnPolicyRunner

from rsl_rl_ext.algorithms.ppo_roa import PPOROA
from rsl_rl_ext.runners.atomic_save import IterationCheckpoints
from rsl_rl_ext.runners.distributed import CpuCapableDistributed
from rsl_rl_ext.runners.episode_logger import DeviceLogging
from rsl_rl_ext.runners.load_errors import CheckedLoad


class TeacherRunner(CheckedLoad, IterationCheckpoints, DeviceLogging, CpuCapableDistributed, OnPolicyRunner):
    """``OnPolicyRunner`` whose iteration k uses z_hist (and then adapts φ) iff k % dagger_update_freq == 0."""

    alg: PPOROA

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """rsl-rl's loop, started at the resumed iteration; leaves the actor on the privileged latent."""
        self.alg.set_iteration(self.current_learning_iteration)
        super().learn(num_learning_iterations, init_at_random_ep_len)
        self.alg.get_policy().use_history_latent = False

    def fitted_models(self) -> str:
        return f"the teacher built for this env ({self.env.num_actions} actions)"

    def checkpoint_kinds(self) -> str:
        return "not a PPO teacher checkpoint (actor_state_dict)"
