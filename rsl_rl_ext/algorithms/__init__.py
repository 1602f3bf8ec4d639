"""Learning algorithms of the teacher."""

from .ppo_roa import PPOROA, latent_distance, priv_reg_coef

__all__ = ["PPOROA", "latent_distance", "priv_reg_coef"]
