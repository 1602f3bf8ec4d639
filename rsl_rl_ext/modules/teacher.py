"""Extreme-Parkour teacher actor as an rsl-rl model (``class_name: rsl_rl_ext.modules.teacher:ParkourTeacher``).

The flat 714-d observation (layout in ``rsl_rl_ext.modules.obs_layout``) is split into its parts and
the actor head sees

    a = head([ proprio 50 | E_scan(scan) 32 | sg(v̂(proprio)) 3 | z 20 ]),   z = E_priv(priv_latent)  or  φ(history)

with v̂ the base-velocity estimator and φ the ROA adaptation module (history encoder). rsl-rl's
``MLPModel`` supplies the head MLP and the Gaussian action distribution; this class only builds the
head input. The critic is rsl-rl's stock ``MLPModel`` on the full observation.
"""

from __future__ import annotations

import copy

import torch
import torch.nn as nn
from tensordict import TensorDict

from rsl_rl_ext.modules.obs_layout import ObsLayout
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP
from rsl_rl.utils import resolve_nn_activation

DEFAULT_DISTRIBUTION = {"class_name": "rsl_rl_ext.modules.distribution:SyncFreeGaussianDistribution", "init_std": 1.0}


class StateHistoryEncoder(nn.Module):
    """ROA adaptation module φ: proprio history → env latent z_hist (EP's ``StateHistoryEncoder``).

    Each frame is embedded on its own, then two temporal convolutions mix neighbouring frames:
        (B, T·n) → (B, T, 30) → Conv1d(30→20, k4, s2) → Conv1d(20→10, k2, s1) → flatten → Linear → z.
    For T = 10 the convolutions leave 3 steps, so the flattened feature is 10·3 = 30.
    """

    def __init__(self, n_proprio: int, history_len: int, latent_dim: int, activation: str = "elu") -> None:
        super().__init__()
        self.n_proprio = n_proprio
        self.history_len = history_len
        conv_len = (history_len - 4) // 2  # length after k4/s2 then k2/s1
        if conv_len < 1:
            raise ValueError(f"history_len must be at least 6, got {history_len}")
        self.embed = nn.Sequential(nn.Linear(n_proprio, 30), resolve_nn_activation(activation))
        self.temporal = nn.Sequential(
            nn.Conv1d(30, 20, kernel_size=4, stride=2),
            resolve_nn_activation(activation),
            nn.Conv1d(20, 10, kernel_size=2, stride=1),
            resolve_nn_activation(activation),
        )
        self.out = nn.Sequential(nn.Linear(10 * conv_len, latent_dim), resolve_nn_activation(activation))

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        """(B, T·n_proprio), oldest frame first → (B, latent_dim)."""
        frames = self.embed(history.unflatten(-1, (self.history_len, self.n_proprio)))  # (B, T, 30)
        return self.out(self.temporal(frames.transpose(1, 2)).flatten(1))


class ParkourTeacher(MLPModel):
    """Teacher actor: scan encoder, privileged encoder, history encoder, velocity estimator, MLP head.

    ``use_history_latent`` picks z: False → E_priv(priv_latent) (default), True → φ(history).
    In the RL path (rollouts and PPO update alike) the head always gets the *estimated* base velocity,
    detached, never the true priv_explicit. EP trained the estimator the same way but recomputed the
    PPO ratio with the true velocity, so the ratio compared two different policies; here the policy
    that acted is the policy that is optimised. z_hist is detached too: φ is trained only by its own
    regression (``PPOROA.update_adaptation``), as in EP.
    """

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (512, 256, 128),
        activation: str = "elu",
        distribution_cfg: dict | None = None,
        scan_encoder_dims: tuple[int, ...] | list[int] = (128, 64, 32),
        priv_encoder_dims: tuple[int, ...] | list[int] = (64, 20),
        estimator_hidden_dims: tuple[int, ...] | list[int] = (128, 64),
        use_history_latent: bool = False,
    ) -> None:
        # Read by MLPModel.__init__ through _get_latent_dim() to size the head (as rsl-rl's CNNModel does).
        self.layout = ObsLayout()
        self._head_input_dim = (
            self.layout.n_proprio + scan_encoder_dims[-1] + self.layout.n_priv_explicit + priv_encoder_dims[-1]
        )
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims,
            activation,
            obs_normalization=False,
            distribution_cfg=distribution_cfg or DEFAULT_DISTRIBUTION,
        )
        if self.obs_dim != self.layout.num_obs:
            raise ValueError(f"ParkourTeacher expects {self.layout.num_obs} observations, got {self.obs_dim}")
        lay = self.layout
        self.scan_encoder = MLP(lay.n_scan, scan_encoder_dims[-1], scan_encoder_dims[:-1], activation, "tanh")
        latent_dim = priv_encoder_dims[-1]  # z_priv and z_hist share one latent space
        self.priv_encoder = MLP(lay.n_priv_latent, latent_dim, priv_encoder_dims[:-1], activation, activation)
        self.history_encoder = StateHistoryEncoder(lay.n_proprio, lay.history_len, latent_dim, activation)
        self.estimator = MLP(lay.n_proprio, lay.n_priv_explicit, estimator_hidden_dims, activation)
        self.use_history_latent = use_history_latent

    # --- pieces the algorithm and the student use -------------------------------------------------
    def observation(self, obs: TensorDict | torch.Tensor) -> torch.Tensor:
        """The flat (B, 714) observation, from the TensorDict or as given; one group's tensor itself (a cat
        would copy it: 70 MB per PPO minibatch at 4,096 envs, twice per step)."""
        if isinstance(obs, torch.Tensor):
            return obs
        groups = [obs[g] for g in self.obs_groups]
        return groups[0] if len(groups) == 1 else torch.cat(groups, dim=-1)

    def privileged_latent(self, obs: TensorDict | torch.Tensor) -> torch.Tensor:
        """z_priv = E_priv(priv_latent), (B, 20)."""
        return self.priv_encoder(self.observation(obs)[:, self.layout.priv_latent])

    def history_latent(self, obs: TensorDict | torch.Tensor) -> torch.Tensor:
        """z_hist = φ(history), (B, 20)."""
        return self.history_encoder(self.observation(obs)[:, self.layout.history])

    def estimate_velocity(self, obs: TensorDict | torch.Tensor) -> torch.Tensor:
        """v̂(proprio), (B, 3), in the units of priv_explicit (body-frame lin vel × 2)."""
        return self.estimator(self.observation(obs)[:, self.layout.proprio])

    def rl_parameters(self) -> list[nn.Parameter]:
        """Parameters PPO optimises: everything but the estimator and history encoder (own regressions)."""
        own = {id(p) for m in (self.estimator, self.history_encoder) for p in m.parameters()}
        return [p for p in self.parameters() if id(p) not in own]

    def act_inference(self, proprio: torch.Tensor, history: torch.Tensor, scandots: torch.Tensor) -> torch.Tensor:
        """Deterministic (mean) action from deployable inputs only: z = φ(history), velocity = v̂(proprio).

        Differentiable end to end, so the student can fine-tune a copy through it.
        """
        latent = self._head_input(proprio, scandots, self.estimator(proprio), self.history_encoder(history))
        return self.distribution.deterministic_output(self.mlp(latent))

    # --- rsl-rl model hooks -----------------------------------------------------------------------
    def get_latent(self, obs: TensorDict, masks=None, hidden_state=None) -> torch.Tensor:
        """Head input for rollouts and the PPO update (estimated velocity; z from the selected source)."""
        x = self.observation(obs)
        proprio = x[:, self.layout.proprio]
        env_latent = self.history_latent(x).detach() if self.use_history_latent else self.privileged_latent(x)
        return self._head_input(proprio, x[:, self.layout.scan], self.estimator(proprio).detach(), env_latent)

    def _get_latent_dim(self) -> int:
        return self._head_input_dim

    def _head_input(self, proprio, scandots, velocity, env_latent) -> torch.Tensor:
        return torch.cat([proprio, self.scan_encoder(scandots), velocity, env_latent], dim=-1)

    def as_jit(self) -> nn.Module:
        """Deployable policy (proprio, history, scandots) → actions; what ``export_policy_to_jit`` scripts."""
        return ExportedTeacher(self)

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Same deployable policy for ``export_policy_to_onnx`` (``verbose`` is the rsl-rl hook's argument)."""
        return ExportedTeacher(self)


class ExportedTeacher(nn.Module):
    """CPU copy of ``ParkourTeacher.act_inference`` with no privileged input, scriptable and ONNX-exportable.

    Only the deployable sub-networks are copied (the live model's cached action distribution may hold
    autograd graph tensors, which cannot be deep-copied).
    """

    input_names = ["proprio", "history", "scandots"]
    output_names = ["actions"]

    def __init__(self, teacher: ParkourTeacher) -> None:
        super().__init__()
        lay = teacher.layout
        self.input_shapes = [lay.n_proprio, lay.history_len * lay.n_proprio, lay.n_scan]
        self.scan_encoder = copy.deepcopy(teacher.scan_encoder).cpu()
        self.history_encoder = copy.deepcopy(teacher.history_encoder).cpu()
        self.estimator = copy.deepcopy(teacher.estimator).cpu()
        self.mlp = copy.deepcopy(teacher.mlp).cpu()
        self.deterministic_output = teacher.distribution.as_deterministic_output_module()
        self.eval()

    def forward(self, proprio: torch.Tensor, history: torch.Tensor, scandots: torch.Tensor) -> torch.Tensor:
        latent = torch.cat(
            [proprio, self.scan_encoder(scandots), self.estimator(proprio), self.history_encoder(history)], dim=-1
        )
        return self.deterministic_output(self.mlp(latent))

    def get_dummy_inputs(self) -> tuple[torch.Tensor, ...]:
        """Zero inputs of batch 1, for tracing."""
        return tuple(torch.zeros(1, n) for n in self.input_shapes)
