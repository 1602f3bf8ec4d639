"""Learning algorithms: the teacher's PPO + ROA, the student's DAgger distillation."""

from .dagger import DAgger, dagger_loss
from .ppo_roa import PPOROA, latent_distance, priv_reg_coef
from .storage_size import storage_bytes_per_env

__all__ = ["DAgger", "PPOROA", "dagger_loss", "latent_distance", "priv_reg_coef", "storage_bytes_per_env"]
