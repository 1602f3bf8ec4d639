"""PPO with regularized online adaptation (ROA) and a velocity estimator — the Extreme-Parkour teacher update.

``class_name: rsl_rl_ext.algorithms.ppo_roa:PPOROA``; the actor must be a ``ParkourTeacher``.

Per minibatch (k = learning iteration):
    L_PPO   = L_clip + c_v·L_V − c_H·H + β(k)·‖z_priv − sg(z_hist)‖₂   (PPO Adam: head, scan/priv encoders, critic)
    L_est   = mean (v̂(proprio) − v_true)²                              (own Adam, estimator only)
After a rollout that used z_hist (k % dagger_update_freq == 0), epochs × minibatches over the stored obs:
    L_adapt = ‖sg(z_priv) − z_hist‖₂                                  (own Adam, history encoder only)
‖·‖₂ is the per-sample L2 norm, averaged over the batch.

The adaptive learning rate is the same rule as rsl-rl's PPO, kept on the device (a 0-d tensor shared by
the fused Adam's param groups), so that the 20 minibatch updates of an iteration wait on no host read.
On one CUDA device each minibatch update is then replayed as a captured CUDA graph (``cuda_graph``;
see ``cuda_graph.py``): its ~400 kernels are launched at once instead of one by one.
"""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F
from itertools import chain

from rsl_rl.algorithms import PPO
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import resolve_optimizer
from rsl_rl.utils.utils import reduce_gradients_in_buckets

from rsl_rl_ext.algorithms.cuda_graph import GraphedUpdate
from rsl_rl_ext.algorithms.rollout_checks import assert_finite_rollout
from rsl_rl_ext.modules.teacher import ParkourTeacher


def priv_reg_coef(counter: int, schedule: tuple[float, float, int, int]) -> float:
    """ROA weight β(k) = β0 + (β1 − β0)·clip((k − k0)/Δk, 0, 1), schedule = (β0, β1, k0, Δk).

    Same meaning as EP's ``priv_reg_coef_schedual``: the last entry is the ramp *length*, so
    (0, 0.1, 2000, 3000) holds 0 until k = 2000 and reaches 0.1 at k = 5000.
    """
    start, end, start_step, ramp_steps = schedule
    progress = min(max((counter - start_step) / ramp_steps, 0.0), 1.0)
    return start + (end - start) * progress


def latent_distance(target: torch.Tensor, prediction: torch.Tensor) -> torch.Tensor:
    """mean_b ‖target_b − prediction_b‖₂ (the ROA and adaptation loss)."""
    return (target - prediction).norm(p=2, dim=-1).mean()


class PPOROA(PPO):
    """rsl-rl PPO whose update adds the ROA term, the estimator regression and the adaptation update.

    ``iteration`` is the learning iteration whose rollout is being collected / learned from; it drives
    β(k) and the latent source (z_hist iff k % dagger_update_freq == 0). The runner seeds it
    (``set_iteration``) and ``update()`` advances it, because rsl-rl's learning loop has no
    per-iteration hook other than ``update()``. A history rollout is also learned with z_hist, so the
    PPO ratio compares the policy that acted with its update.
    """

    actor: ParkourTeacher

    def __init__(
        self,
        actor: ParkourTeacher,
        critic: nn.Module,
        storage: RolloutStorage,
        learning_rate: float = 2e-4,
        optimizer: str = "adam",
        priv_reg_coef_schedule: tuple[float, float, int, int] | list = (0.0, 0.1, 2000, 3000),
        estimator_learning_rate: float = 1e-4,
        adaptation_learning_rate: float = 2e-4,
        dagger_update_freq: int = 20,
        cuda_graph: bool = True,
        **ppo_kwargs,
    ) -> None:
        super().__init__(actor, critic, storage, learning_rate=learning_rate, optimizer=optimizer, **ppo_kwargs)
        if self.rnd or self.symmetry or self.use_mixed_precision:
            raise NotImplementedError("PPOROA supports fp32 training without RND or symmetry.")
        if actor.is_recurrent or critic.is_recurrent:
            raise NotImplementedError("PPOROA supports feed-forward actor and critic only.")
        if priv_reg_coef_schedule[3] <= 0:
            raise ValueError("priv_reg_coef_schedule[3] is the ramp length and must be positive.")
        if optimizer not in ("adam", "adamw"):
            raise ValueError(f"PPOROA keeps its learning rate on the device, which needs a fused Adam or AdamW, "
                             f"not {optimizer!r}.")
        # Graph replay needs one CUDA device (the multi-GPU path all-reduces between the steps).
        self.cuda_graph = cuda_graph and torch.device(self.device).type == "cuda" and not self.is_multi_gpu
        if self.cuda_graph and any(getattr(m, "obs_normalization", False) for m in (actor, critic)):
            raise ValueError("cuda_graph needs obs_normalization off: rsl-rl's normaliser replaces its std "
                             "tensor at every update, which a captured graph would never read; set "
                             "algorithm.cuda_graph = False to normalise observations.")
        # PPO's optimiser must not touch the regressed sub-networks, so rebuild it without them.
        self.optimizer = resolve_optimizer(optimizer)(
            chain(actor.rl_parameters(), self.critic.parameters()), lr=self._lr, fused=True,
            capturable=self.cuda_graph,
        )  # type: ignore
        self.estimator_optimizer = torch.optim.Adam(actor.estimator.parameters(), lr=estimator_learning_rate,
                                                    fused=True, capturable=self.cuda_graph)
        self.adaptation_optimizer = torch.optim.Adam(actor.history_encoder.parameters(), lr=adaptation_learning_rate,
                                                     fused=True)
        self._coef = torch.zeros((), device=self.device)  # β of this iteration, read by the (captured) update
        self._advantages: torch.Tensor | None = None  # the rollout's, at a fixed address
        self._graphed = self._new_graphed_update()
        self.priv_reg_coef_schedule = tuple(priv_reg_coef_schedule)
        self.dagger_update_freq = dagger_update_freq
        self.set_iteration(0)

    # --- learning rate on the device ------------------------------------------------------------
    @property
    def learning_rate(self) -> float:
        """The current PPO learning rate (a host read: the runner logs it once per iteration)."""
        return float(self._lr)

    @learning_rate.setter
    def learning_rate(self, value) -> None:
        if not hasattr(self, "_lr"):
            self._lr = torch.tensor(float(value), device=self.device)
        else:
            self._lr.fill_(float(value))

    def _share_learning_rate(self) -> None:
        """Point every PPO param group at the one device tensor (a loaded state dict brings its own)."""
        for group in self.optimizer.param_groups:
            group["lr"] = self._lr

    # --- CUDA graph -------------------------------------------------------------------------------
    def _new_graphed_update(self) -> GraphedUpdate | None:
        """The minibatch update as a CUDA graph, keyed by the latent source (two code paths)."""
        if not self.cuda_graph:
            return None
        return GraphedUpdate(self._update_stored_minibatch, self._clear_grads, self.device, clone=torch.clone,
                             tensors=lambda index: (index,))

    def _clear_grads(self) -> None:
        for optimizer in (self.optimizer, self.estimator_optimizer):
            optimizer.zero_grad(set_to_none=True)

    # --- iteration bookkeeping --------------------------------------------------------------------
    def set_iteration(self, iteration: int) -> None:
        """Select the latent source for iteration k's rollout and update: history iff k % freq == 0."""
        self.iteration = iteration
        self._raw_actor.use_history_latent = iteration % self.dagger_update_freq == 0

    def priv_reg_coef(self) -> float:
        """β at the current iteration."""
        return priv_reg_coef(self.iteration, self.priv_reg_coef_schedule)

    # --- losses -----------------------------------------------------------------------------------
    def priv_reg_loss(self, obs) -> torch.Tensor:
        """‖z_priv − sg(z_hist)‖₂: pulls the privileged encoder towards what history can recover."""
        return latent_distance(self._raw_actor.privileged_latent(obs), self._raw_actor.history_latent(obs).detach())

    def _surrogate_loss(self, batch: RolloutStorage.Batch, advantages: torch.Tensor,
                        log_prob: torch.Tensor) -> torch.Tensor:
        """Clipped surrogate −min(r·A, clip(r, 1±ε)·A), r = π(a|o)/π_old(a|o)."""
        ratio = torch.exp(log_prob - batch.old_actions_log_prob.squeeze(-1))
        advantages = advantages.squeeze(-1)
        clipped = ratio.clamp(1.0 - self.clip_param, 1.0 + self.clip_param)
        return torch.max(-advantages * ratio, -advantages * clipped).mean()

    def _value_loss(self, batch: RolloutStorage.Batch, values: torch.Tensor) -> torch.Tensor:
        """(V − R)², optionally with V clipped to V_old ± ε (pessimistic max of both)."""
        if not self.use_clipped_value_loss:
            return (values - batch.returns).pow(2).mean()
        clipped = batch.values + (values - batch.values).clamp(-self.clip_param, self.clip_param)
        return torch.max((values - batch.returns).pow(2), (clipped - batch.returns).pow(2)).mean()

    def _adapt_learning_rate(self, old_params: tuple[torch.Tensor, ...]) -> None:
        """Adaptive schedule: lr ÷1.5 if KL > 2·KL*, ×1.5 if 0 < KL < KL*/2, within [1e-5, 1e-2]."""
        if self.schedule != "adaptive" or self.desired_kl is None:
            return
        with torch.no_grad():
            kl = self.actor.get_kl_divergence(old_params, self.actor.output_distribution_params).mean()
            if self.is_multi_gpu:  # every rank takes the same step size from the mean KL
                torch.distributed.all_reduce(kl, op=torch.distributed.ReduceOp.SUM)
                kl /= self.gpu_world_size
            lower = (self._lr / 1.5).clamp(min=1e-5)
            higher = (self._lr * 1.5).clamp(max=1e-2)
            small = (kl > 0.0) & (kl < self.desired_kl / 2.0)
            self._lr.copy_(torch.where(kl > 2.0 * self.desired_kl, lower, torch.where(small, higher, self._lr)))

    # --- updates ----------------------------------------------------------------------------------
    def update(self) -> dict[str, float]:
        """PPO + ROA + estimator over the rollout; then the adaptation update after a history rollout."""
        assert_finite_rollout(self.storage)
        coef = self.priv_reg_coef()
        self._coef.fill_(coef)
        totals = torch.zeros(5, device=self.device)
        self._advantages = self.storage.advantages.clone() if self._advantages is None else self._advantages.copy_(
            self.storage.advantages)  # compute_returns rebinds them: a graph reads them here
        for index in self._minibatch_indices():
            if self._graphed is not None:
                totals += self._graphed(self._raw_actor.use_history_latent, index)
            else:
                totals += self._update_stored_minibatch(index)
        # One host sync for all logged means.
        surrogate, value, entropy, priv_reg, estimator = (totals / self._num_minibatch_updates()).tolist()
        loss_dict = {
            "value": value,
            "surrogate": surrogate,
            "entropy": entropy,
            "estimator": estimator,
            "priv_reg": priv_reg,
            "priv_reg_coef": coef,
        }
        if self._raw_actor.use_history_latent:
            loss_dict["adaptation"] = self.update_adaptation()
        self.critic.update_normalization(self.storage.observations.flatten(0, 1))  # type: ignore
        self.storage.clear()
        self.set_iteration(self.iteration + 1)
        return loss_dict

    def _minibatch_indices(self):
        """The rows of each minibatch update, in rsl-rl's order (``mini_batch_generator``: one permutation of
        the rollout, its minibatches in turn, for every epoch)."""
        st = self.storage
        size = st.num_envs * st.num_transitions_per_env // self.num_mini_batches
        indices = torch.randperm(self.num_mini_batches * size, requires_grad=False, device=self.device)
        for _ in range(self.num_learning_epochs):
            for i in range(self.num_mini_batches):
                yield indices[i * size:(i + 1) * size]

    def _update_stored_minibatch(self, index: torch.Tensor) -> torch.Tensor:
        """``_update_minibatch`` on the stored rows ``index``: gathered here, inside a captured graph, from
        the storage's fixed tensors (a minibatch gathered outside would be copied into the graph's)."""
        st = self.storage

        def rows(t):
            return t.flatten(0, 1)[index]

        return self._update_minibatch(RolloutStorage.Batch(
            observations=rows(st.observations), actions=rows(st.actions), values=rows(st.values),
            advantages=rows(self._advantages), returns=rows(st.returns),
            old_actions_log_prob=rows(st.actions_log_prob),
            old_distribution_params=tuple(rows(p) for p in st.distribution_params),
        ))

    def _update_minibatch(self, batch: RolloutStorage.Batch) -> torch.Tensor:
        """One PPO step (with the ROA term β = ``_coef``) and one estimator step; returns the detached
        loss terms. Leaves ``batch`` unchanged and reads no host value, so it can be graph-captured."""
        advantages = batch.advantages
        if self.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        obs = batch.observations
        flat_obs = self._raw_actor.observation(obs)
        self.actor(obs, stochastic_output=True)
        log_prob = self.actor.get_output_log_prob(batch.actions)
        values = self.critic(obs)
        entropy = self.actor.output_entropy.mean()
        self._adapt_learning_rate(batch.old_distribution_params)

        surrogate = self._surrogate_loss(batch, advantages, log_prob)
        value = self._value_loss(batch, values)
        priv_reg = self.priv_reg_loss(flat_obs)
        loss = surrogate + self.value_loss_coef * value - self.entropy_coef * entropy + self._coef * priv_reg
        self.optimizer.zero_grad()
        loss.backward()
        if self.is_multi_gpu:
            self.reduce_parameters()
        nn.utils.clip_grad_norm_(self._raw_actor.rl_parameters(), self.max_grad_norm)
        nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
        self.optimizer.step()

        estimator = self._update_estimator(flat_obs)
        return torch.stack([surrogate, value, entropy, priv_reg, estimator]).detach()

    def _update_estimator(self, x: torch.Tensor) -> torch.Tensor:
        """One step of MSE(v̂(proprio), true priv_explicit) on the estimator alone; x is the flat obs."""
        actor = self._raw_actor
        loss = F.mse_loss(actor.estimate_velocity(x), x[:, actor.layout.priv_explicit])
        self.estimator_optimizer.zero_grad()
        loss.backward()
        self._average_gradients(actor.estimator)
        nn.utils.clip_grad_norm_(actor.estimator.parameters(), self.max_grad_norm)
        self.estimator_optimizer.step()
        return loss.detach()

    def update_adaptation(self) -> float:
        """Regress z_hist onto sg(z_priv) over the stored rollout (epochs × minibatches); mean loss."""
        actor = self._raw_actor
        total = torch.zeros((), device=self.device)
        for batch in self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs):
            x = actor.observation(batch.observations)
            with torch.no_grad():
                target = actor.privileged_latent(x)
            loss = latent_distance(target, actor.history_latent(x))
            self.adaptation_optimizer.zero_grad()
            loss.backward()
            self._average_gradients(actor.history_encoder)
            nn.utils.clip_grad_norm_(actor.history_encoder.parameters(), self.max_grad_norm)
            self.adaptation_optimizer.step()
            total += loss.detach()
        return (total / self._num_minibatch_updates()).item()

    def _average_gradients(self, module: nn.Module) -> None:
        """Multi-GPU: average a regressed sub-network's gradients over the ranks (rsl-rl's buckets)."""
        if self.is_multi_gpu:
            reduce_gradients_in_buckets(module.parameters(), self.gpu_world_size, self.grad_reduce_bucket_mb)

    def _num_minibatch_updates(self) -> int:
        return self.num_learning_epochs * self.num_mini_batches

    # --- checkpoint -------------------------------------------------------------------------------
    def save(self) -> dict:
        """PPO's dict plus the estimator and adaptation optimisers."""
        saved = super().save()
        saved["estimator_optimizer_state_dict"] = self.estimator_optimizer.state_dict()
        saved["adaptation_optimizer_state_dict"] = self.adaptation_optimizer.state_dict()
        return saved

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """PPO's load; the extra optimisers follow the ``optimizer`` switch of ``load_cfg``."""
        load_iteration = super().load(loaded_dict, load_cfg, strict)
        self._share_learning_rate()
        if load_cfg is None or load_cfg.get("optimizer"):
            self.estimator_optimizer.load_state_dict(loaded_dict["estimator_optimizer_state_dict"])
            self.adaptation_optimizer.load_state_dict(loaded_dict["adaptation_optimizer_state_dict"])
        for optimizer in (self.optimizer, self.estimator_optimizer):  # a loaded state dict brings its own flag
            for group in optimizer.param_groups:
                group["capturable"] = self.cuda_graph
        self._graphed = self._new_graphed_update()  # the graphs held the replaced optimiser states
        return load_iteration
