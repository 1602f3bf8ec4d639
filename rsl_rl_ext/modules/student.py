"""Multi-view depth student as an rsl-rl model (``class_name: rsl_rl_ext.modules.student:MultiViewStudent``).

Phase 2 of Extreme Parkour with the multi-view encoder of Rahem & Suleiman. Per depth frame (10 Hz):

    f_c   = B_c(image_c)                      c ∈ cameras, one CNN per camera, no shared parameters
    u     = W₂ · ELU(W₁ · [f_ego | f_exo | p₀ | b_t] + c₁) + c₂        (→128 →32; b_t only if RD-aware)
    h'    = GRU(u, h)                         hidden 512
    y     = tanh(W_o · h' + c_o)              34 values
    z, Δψ̂ = y[:32], 1.5 · y[32:34]            depth latent (replaces the scandot latent), (Δψ, Δψ_next)

with p₀ the proprioception with its Δψ entries zeroed (EP). Every control step (50 Hz) the actor —
the teacher's head, estimator and history encoder, copied — acts on the latest frame's (z, Δψ̂):

    p' = p with p[5:7] ← Δψ̂,    a = head([ p' | z | v̂(p') | φ(history) ])

v̂ (the teacher's velocity estimator) and φ (its ROA history encoder; ``freeze_history_encoder=False``
fine-tunes it) are frozen; the head is fine-tuned.
The student reads only the proprio and history blocks of the 714-d policy observation: never the
scandots, priv_explicit, priv_latent or the true Δψ.

Observation groups (fixed names): ``policy`` (N, 714), ``depth_ego`` / ``depth_exo`` (N, 1, 58, 87),
``remote_flag`` (N, 1) b_t, ``depth_fresh`` (N, 1) = 1 where a new frame arrived at this step.

Recurrent state, per world: (h (1, N, 512), [z | Δψ̂] (N, 34)). A world whose depth_fresh is 0 keeps
its h and (z, Δψ̂). Frames come every 5th control step for all worlds together, so the encoder runs
for the whole batch only on steps where some world is fresh and
its result is kept for the fresh worlds alone (a world reset between frames is not fresh until its
new episode's first frame). How many worlds may be fresh comes from the env's host-side frame
schedule when the caller passes it (``max_fresh``, as DAgger does), else from one host read of
depth_fresh. Where that bound is below the batch (a render step, whose frame reaches only the worlds
that began an episode since the last one), the encoder runs on that many worlds, gathered and
scattered back on the device. The very first step after a full ``reset()`` encodes whatever image it
gets, since there is no frame to hold yet. ``reset(dones)`` zeroes h of the done worlds only (EP
never reset it); their held (z, Δψ̂) stays until their next frame, from which their GRU restarts at zero.

``forward`` is one control step; ``forward_sequence`` runs K stored steps at once (the DAgger replay),
with only the GRU stepping in order over the frames (one step per frame slot). One step is a sequence of one, so both
share the code.

Parameter counts (cameras="both", use_remote_flag=True):
    compact backbone  48,160 per camera (baseline DepthOnlyFCBackbone58x87: 8,010,784)
    fusion MLP 18,976 (115 → 128 → 32), GRU 838,656, output head 17,442
    actor: head 220,044, history encoder 4,980 (fine-tuned), estimator 14,979 (frozen)
    total 1,211,397 (1,196,418 trainable) with the compact backbones; 17,136,645 with the baseline.

The DAgger student acts deterministically (EP): the model has no output distribution. In training
mode the head takes the true (Δψ, Δψ_next) in place of Δψ̂ where |Δψ| ≥ ``true_yaw_from`` (EP's
distillation; see ``_head_yaw``); in eval mode, as deployed, it always takes Δψ̂.
"""

from __future__ import annotations

import contextlib

import torch
import torch.nn as nn
from tensordict import TensorDict

from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP

from rsl_rl_ext.modules.depth_encoder import BACKBONES, MultiViewDepthEncoder
from rsl_rl_ext.modules.obs_layout import ObsLayout
from rsl_rl_ext.modules.student_export import ExportedStudent
from rsl_rl_ext.modules.teacher import StateHistoryEncoder

POLICY_GROUP = "policy"
IMAGE_GROUPS = {"ego": "depth_ego", "exo": "depth_exo"}
FLAG_GROUP = "remote_flag"
FRESH_GROUP = "depth_fresh"
CAMERAS = {"both": ("ego", "exo"), "ego": ("ego",), "exo": ("exo",)}
# The base velocity the head reads: the teacher's frozen estimator v̂ (deployable), or the simulator's true
# one from the policy observation, as the released code's student reads it in training and evaluation.
HEAD_VELOCITIES = ("estimated", "true")


def frame_steps_of(fresh: torch.Tensor) -> list[bool]:
    """Per step of ``depth_fresh`` (K, N, 1): did some world get a new frame? One host read, for
    callers without the env's schedule (``extras["max_fresh"]``)."""
    return (fresh > 0).flatten(1).any(dim=1).tolist()


class ActorInput(nn.Module):
    """Head input x = [ p' | z | v̂(p') | φ(history) ], p' = p with p[5:7] ← Δψ̂ (the teacher's order);
    ``velocity`` given (the simulator's, as the released student reads it) takes v̂'s place."""

    def __init__(self, estimator: nn.Module, history_encoder: StateHistoryEncoder, layout: ObsLayout) -> None:
        super().__init__()
        self.estimator = estimator
        self.history_encoder = history_encoder
        self.yaw_start, self.yaw_stop = layout.yaw_slice

    def forward(
        self, proprio: torch.Tensor, history: torch.Tensor, depth_latent: torch.Tensor, yaw: torch.Tensor,
        velocity: torch.Tensor | None = None,
    ) -> torch.Tensor:
        proprio = torch.cat([proprio[:, : self.yaw_start], yaw, proprio[:, self.yaw_stop :]], dim=-1)
        velocity = self.estimator(proprio) if velocity is None else velocity
        return torch.cat([proprio, depth_latent, velocity, self.history_encoder(history)], dim=-1)


class MultiViewStudent(MLPModel):
    """rsl-rl recurrent model: multi-view depth encoder + the teacher's actor (see the module docstring).

    ``cameras``: "both" (combined), "ego" (onboard-only baseline) or "exo" (remote-only);
    ``use_remote_flag``: feed b_t to the encoder (the RD-aware model; needs the exo camera);
    ``backbone``: "compact" (default), "pooled" (0.39 M) or "baseline" (EP's 8 M-parameter CNN per camera).
    ``head_velocity``: "estimated" (v̂, default) or "true" (the simulator's; not deployable, see HEAD_VELOCITIES).
    ``freeze_history_encoder``: keep the teacher's ROA history encoder φ as copied (default), so the
    distillation cannot unlearn what φ infers of the body draws; False fine-tunes it, as the released
    code's student does (docs/decisions.md: frozen, the onboard-only student gains 11–13 points).
    ``hidden_dims``, ``activation``, ``estimator_hidden_dims``, ``scan_latent_dim`` and
    ``history_latent_dim`` must be the teacher's, whose weights ``load_teacher_parts`` copies in.
    """

    is_recurrent: bool = True

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        cameras: str = "both",
        use_remote_flag: bool = False,
        backbone: str = "compact",
        hidden_dims: tuple[int, ...] | list[int] = (512, 256, 128),
        activation: str = "elu",
        estimator_hidden_dims: tuple[int, ...] | list[int] = (128, 64),
        scan_latent_dim: int = 32,
        history_latent_dim: int = 20,
        true_yaw_from: float | None = 0.6,
        head_velocity: str = "estimated",
        freeze_history_encoder: bool = True,
    ) -> None:
        if cameras not in CAMERAS:
            raise ValueError(f"cameras must be one of {list(CAMERAS)}, got {cameras!r}")
        if backbone not in BACKBONES:
            raise ValueError(f"backbone must be one of {list(BACKBONES)}, got {backbone!r}")
        if head_velocity not in HEAD_VELOCITIES:
            raise ValueError(f"head_velocity must be one of {list(HEAD_VELOCITIES)}, got {head_velocity!r}")
        if use_remote_flag and "exo" not in CAMERAS[cameras]:
            raise ValueError("use_remote_flag needs the remote (exo) camera; cameras='ego' has none")
        self.layout = ObsLayout()
        self.cameras = CAMERAS[cameras]
        self.use_remote_flag = use_remote_flag
        lay = self.layout
        # Read by MLPModel.__init__ through _get_obs_dim() / _get_latent_dim() (as rsl-rl's CNNModel does).
        self._head_input_dim = lay.n_proprio + scan_latent_dim + lay.n_priv_explicit + history_latent_dim
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation)
        image_shape = tuple(obs[IMAGE_GROUPS[self.cameras[0]]].shape[1:])
        self.depth_encoder = MultiViewDepthEncoder(
            self.cameras, use_remote_flag, backbone, image_shape, lay, scan_latent_dim, activation
        )
        estimator = MLP(lay.n_proprio, lay.n_priv_explicit, estimator_hidden_dims, activation)
        estimator.requires_grad_(False)  # frozen copy of the teacher's
        history_encoder = StateHistoryEncoder(lay.n_proprio, lay.history_len, history_latent_dim, activation)
        history_encoder.requires_grad_(not freeze_history_encoder)
        self.actor_input = ActorInput(estimator, history_encoder, lay)
        self.image_shape = image_shape
        self.hidden_state: tuple[torch.Tensor, torch.Tensor] | None = None
        self.predicted_yaw: torch.Tensor | None = None  # Δψ̂ of the last forward, for the DAgger loss
        # Training only: the head takes the true (Δψ, Δψ_next) where |Δψ| ≥ true_yaw_from (None: never).
        self.true_yaw_from = true_yaw_from
        self.head_velocity = head_velocity
        # Host-side bound for the next forward, set by its caller (DAgger, from the env's schedule): how
        # many worlds' frames may be fresh (0: skip the encoder; below the batch: encode that many worlds;
        # None: read depth_fresh back from the GPU, one host sync, and encode all if any is fresh).
        self.max_fresh: int | None = None

    # --- teacher weights ---------------------------------------------------------------------------
    def load_teacher_parts(self, teacher_actor_state_dict: dict[str, torch.Tensor]) -> None:
        """Copy the teacher's head (``mlp``), ``estimator`` and ``history_encoder`` from its state dict.

        Raises ValueError when the teacher's parts are missing or shaped differently from the student's.
        """
        parts = {
            "mlp": self.mlp,
            "estimator": self.actor_input.estimator,
            "history_encoder": self.actor_input.history_encoder,
        }
        for prefix, module in parts.items():
            state = {k[len(prefix) + 1 :]: v for k, v in teacher_actor_state_dict.items() if k.startswith(prefix + ".")}
            try:
                module.load_state_dict(state)
            except RuntimeError as err:
                raise ValueError(
                    f"the teacher's '{prefix}' does not fit the student's (hidden_dims, estimator_hidden_dims and "
                    f"latent sizes must be the teacher's): {err}"
                ) from err

    def trainable_parameters(self) -> list[nn.Parameter]:
        """All parameters but the frozen estimator's."""
        return [p for p in self.parameters() if p.requires_grad]

    # --- one control step --------------------------------------------------------------------------
    @contextlib.contextmanager
    def frames_hint(self, max_fresh: int | None):
        """``max_fresh`` for the forwards inside, cleared after them (a stale bound would make a later
        caller skip real frames). It is the env's ``extras["max_fresh"]`` of the step that produced the
        observation, or None; it must bound the worlds that depth_fresh marks."""
        if isinstance(max_fresh, bool):
            raise TypeError("max_fresh counts worlds (extras['max_fresh']), not a bool")
        self.max_fresh = max_fresh
        try:
            yield
        finally:
            self.max_fresh = None

    def get_latent(self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state=None) -> torch.Tensor:
        """Head input of this control step (a sequence of one); runs the encoder only if a new depth frame arrived."""
        if masks is not None:
            raise NotImplementedError("MultiViewStudent steps one control step at a time (no padded trajectories)")
        max_fresh = self.max_fresh
        if max_fresh is None and self.hidden_state is not None:  # (the first step encodes in any case)
            max_fresh = obs.batch_size[0] if frame_steps_of(obs[FRESH_GROUP].unsqueeze(0))[0] else 0
        latent, yaw = self._sequence_latent(obs.unsqueeze(0), None, [bool(max_fresh)], max_fresh=max_fresh)
        self.predicted_yaw = yaw[0]
        return latent[0]

    def forward_sequence(self, obs: TensorDict, dones: torch.Tensor, frame_steps: list[bool],
                         frame_slots: list | None = None) -> torch.Tensor:
        """Actions (K, N, A) of K consecutive control steps (``obs`` batch (K, N)) in one pass; the same as K
        ``forward`` calls with ``reset(dones[t])`` after each step but the last (which, as after ``forward``,
        is the caller's). ``frame_steps[t]``: some world's frame may be fresh at step t (``frame_steps_of``).
        ``frame_slots[t]`` (the env's ``extras["frame_slot"]``, None: every frame step its own): frame
        steps of one slot deliver each world at most one frame between them (a frame reaches a world reset
        just before it at once, every other world after the latency), so they take one encoder pass and
        one GRU step, each world's inputs read at its own fresh step.

        Only the GRU steps in order, over the slots; the CNNs, the fusion, the read-out and the actor run
        batched over all frames and steps (what makes the DAgger replay fast on a GPU). Sets
        ``predicted_yaw`` (K, N, 2)."""
        latent, self.predicted_yaw = self._sequence_latent(obs, dones, frame_steps, frame_slots)
        return self.mlp(latent)

    def _sequence_latent(
        self, obs: TensorDict, dones: torch.Tensor | None, frame_steps: list[bool], frame_slots: list | None = None,
        max_fresh: int | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Head inputs (K, N, D) and held Δψ̂ (K, N, 2) of K steps; advances the recurrent state.
        ``max_fresh``: the most worlds fresh over the K steps (None: any number); below N, with one
        frame slot, the encoder runs on that many worlds only (``_encode_few``)."""
        policy = obs[POLICY_GROUP]
        num_steps, num_envs = policy.shape[:2]
        proprio = policy[..., self.layout.proprio]
        fresh = obs[FRESH_GROUP][..., 0] > 0
        slots = list(range(num_steps)) if frame_slots is None else list(frame_slots)
        if self.hidden_state is None:  # no frame to hold yet: the first step encodes whatever it gets
            gru = self.depth_encoder.gru
            hidden = proprio.new_zeros(gru.num_layers, num_envs, gru.hidden_size)
            frame = proprio.new_zeros(num_envs, self.depth_encoder.latent_dim + 2)
            fresh = torch.cat([torch.ones_like(fresh[:1]), fresh[1:]])
            frame_steps, slots[0] = [True, *frame_steps[1:]], object()  # every world fresh: a slot of its own
            max_fresh = None
        else:
            hidden, frame = self.hidden_state
        keep = None if dones is None else (dones.view(num_steps, num_envs) == 0).to(hidden.dtype)
        steps = [t for t, may_arrive in enumerate(frame_steps) if may_arrive]
        groups = {}  # slot → its frame steps (a frame step without a slot is a slot of its own)
        for t in steps:
            groups.setdefault(("step", t) if slots[t] is None else slots[t], []).append(t)
        groups = list(groups.values())
        held = [frame]  # the (z, Δψ̂) held from each frame step on
        reset_through = 0
        if len(groups) == 1 and max_fresh is not None and max_fresh < num_envs:
            reset_through = groups[0][0]
            hidden = self._zero_done(hidden, keep, 0, reset_through)  # the worlds done before the slot
            hidden, encoded = self._encode_few(obs, proprio, fresh, hidden, groups[0], max_fresh)
        elif groups:
            at = torch.stack([self._fresh_step(fresh, group) for group in groups])  # (G, N): each world's step
            envs = torch.arange(num_envs, device=at.device)
            u = self._fuse(obs, proprio, at, envs).view(len(groups), num_envs, -1)
            outputs = []
            for i, group in enumerate(groups):
                hidden = self._zero_done(hidden, keep, reset_through, group[0])
                reset_through = max(reset_through, group[0])
                out, new_hidden = self.depth_encoder.gru(u[i : i + 1], hidden)
                outputs.append(out[0])
                updated = fresh[at[i], envs]  # fresh at some step of the slot (device indices: no host copy)
                hidden = torch.where(updated.view(1, -1, 1), new_hidden, hidden)
            encoded = torch.cat(self.depth_encoder.readout(torch.stack(outputs)), dim=-1)  # (G, N, 34)
        for t, i in sorted((t, i) for i, group in enumerate(groups) for t in group):
            held.append(torch.where(fresh[t].view(-1, 1), encoded[i], held[-1]))
        hidden = self._zero_done(hidden, keep, reset_through, num_steps - 1)
        self.hidden_state = (hidden, held[-1])
        lengths = [b - a for a, b in zip([0, *steps], [*steps, num_steps])]
        frames = torch.cat([f.expand(n, -1, -1) for f, n in zip(held, lengths)]).flatten(0, 1)  # (K·N, 34)
        depth_latent, yaw = frames[:, :-2], frames[:, -2:]
        flat_policy = policy.flatten(0, 1)
        velocity = flat_policy[:, self.layout.priv_explicit] if self.head_velocity == "true" else None
        head_input = self.actor_input(
            proprio.flatten(0, 1), flat_policy[:, self.layout.history], depth_latent, self._head_yaw(flat_policy, yaw),
            velocity,
        )
        return head_input.view(num_steps, num_envs, -1), yaw.view(num_steps, num_envs, 2)

    def _encode_few(self, obs: TensorDict, proprio: torch.Tensor, fresh: torch.Tensor, hidden: torch.Tensor,
                    group: list, max_fresh: int) -> tuple[torch.Tensor, torch.Tensor]:
        """One frame slot's encoder step for at most ``max_fresh`` fresh worlds: their inputs gathered into a
        batch of that size, then (h (1, N, H) with theirs stepped, [z | Δψ̂] (1, N, 34), set in their rows).
        Without a host read of how many there are, the batch is padded; its spare rows read the last
        world's inputs and are written to a spare row dropped after. Fresh worlds beyond ``max_fresh``
        would be left out: the bound is the env's schedule (DelayedFrameBuffer.max_fresh)."""
        num_envs = fresh.shape[1]
        rows = self._rows_of(fresh[group].any(dim=0), max_fresh)
        envs = rows.clamp(max=num_envs - 1)
        u = self._fuse(obs, proprio, self._fresh_step(fresh, group)[envs], envs)
        out, stepped = self.depth_encoder.gru(u.unsqueeze(0), hidden[:, envs])
        encoded = torch.cat(self.depth_encoder.readout(out), dim=-1)  # (1, max_fresh, 34)
        hidden = torch.cat([hidden, hidden[:, :1]], dim=1).index_copy(1, rows, stepped)[:, :num_envs]
        return hidden, encoded.new_zeros(1, num_envs + 1, encoded.shape[-1]).index_copy(1, rows, encoded)[:, :num_envs]

    def _fuse(self, obs: TensorDict, proprio: torch.Tensor, steps: torch.Tensor, envs: torch.Tensor) -> torch.Tensor:
        """The fusion's u of each world ``envs`` at its step ``steps`` (index tensors broadcast together),
        flattened over them: the images (stored in float16), b_t and the proprioception read there."""
        def read(x: torch.Tensor) -> torch.Tensor:
            return x[steps, envs].flatten(0, steps.dim() - 1)

        images = {c: read(obs[IMAGE_GROUPS[c]]).float() for c in self.cameras}
        ego, exo = images.get("ego", images.get("exo")), images.get("exo", images.get("ego"))  # unused slot: any
        flag = read(obs[FLAG_GROUP]).float() if self.use_remote_flag else None
        return self.depth_encoder.fuse(ego, exo, read(proprio), flag)

    @staticmethod
    def _zero_done(hidden: torch.Tensor, keep: torch.Tensor | None, start: int, stop: int) -> torch.Tensor:
        """h ← 0 for the worlds done at steps start … stop−1 (``keep``: 0 where done; None: no dones)."""
        if keep is None or stop <= start:
            return hidden
        return hidden * keep[start:stop].prod(dim=0).view(1, -1, 1)

    @staticmethod
    def _rows_of(mask: torch.Tensor, size: int) -> torch.Tensor:
        """(size,) the indices of ``mask``'s first ``size`` True entries in order, then len(mask) for the
        rest; cumsum and scatter only, so no host read (capturable)."""
        n = mask.shape[0]
        place = torch.where(mask, torch.cumsum(mask, 0) - 1, size).clamp(max=size)
        return torch.full((size + 1,), n, dtype=torch.long, device=mask.device).scatter(
            0, place, torch.arange(n, device=mask.device))[:size]

    @staticmethod
    def _fresh_step(fresh: torch.Tensor, group: list) -> torch.Tensor:
        """(N,) per world the step of `group` at which it is fresh (a world is fresh at most once in a
        slot), or the group's first step where it is fresh at none."""
        at = torch.full(fresh.shape[1:], group[0], dtype=torch.long, device=fresh.device)
        for t in group[1:]:
            at = torch.where(fresh[t], t, at)
        return at

    def _head_yaw(self, policy: torch.Tensor, predicted_yaw: torch.Tensor) -> torch.Tensor:
        """The Δψ the head acts on: Δψ̂, except in training where the true heading error is large
        (EP's distillation: predicted only where delta_yaw < 0.6, here |Δψ| so both turn directions
        alike). A student that has not yet learned the heading would otherwise walk away from the
        goals, and DAgger would label states the teacher never visits. Deployed, always Δψ̂."""
        if not self.training or self.true_yaw_from is None:
            return predicted_yaw
        true = policy[:, slice(*self.layout.yaw_slice)]
        return torch.where(true[:, :1].abs() < self.true_yaw_from, predicted_yaw, true)

    # --- recurrent-state hooks (rsl-rl's RNNModel interface) ----------------------------------------
    def reset(self, dones: torch.Tensor | None = None, hidden_state=None) -> None:
        """``reset()``: drop the state (or set ``hidden_state``); ``reset(dones)``: h ← 0 for done worlds only.

        Out of place, so a state saved by the algorithm (and the autograd graph) is never modified.
        """
        if dones is None:
            self.hidden_state = hidden_state
        elif self.hidden_state is not None:
            hidden, frame = self.hidden_state
            keep = (dones.view(1, -1, 1) == 0).to(hidden.dtype)
            self.hidden_state = (hidden * keep, frame)

    def get_hidden_state(self) -> tuple[torch.Tensor, torch.Tensor] | None:
        """(h (1, N, 512), held [z | Δψ̂] (N, 34)), or None before the first step."""
        return self.hidden_state

    def detach_hidden_state(self, dones: torch.Tensor | None = None) -> None:
        """Cut the graph through the state (truncated BPTT): for all worlds, or only the done ones."""
        if self.hidden_state is None:
            return
        hidden, frame = self.hidden_state
        if dones is None:
            self.hidden_state = (hidden.detach(), frame.detach())
        else:
            done = dones.view(-1) != 0
            self.hidden_state = (
                torch.where(done.view(1, -1, 1), hidden.detach(), hidden),
                torch.where(done.view(-1, 1), frame.detach(), frame),
            )

    @property
    def output_std(self) -> torch.Tensor:
        """Zeros: the student acts with its mean action (read by rsl-rl's logger)."""
        return self.mlp[-1].bias.new_zeros(self.mlp[-1].out_features)

    # --- rsl-rl model hooks ------------------------------------------------------------------------
    def _get_obs_dim(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str) -> tuple[list[str], int]:
        """Check the groups this student reads are in its observation set; the 'obs dim' is the policy's."""
        groups = obs_groups[obs_set]
        needed = [POLICY_GROUP, FRESH_GROUP, *(IMAGE_GROUPS[c] for c in self.cameras)]
        needed += [FLAG_GROUP] if self.use_remote_flag else []
        missing = [g for g in needed if g not in groups]
        if missing:
            raise ValueError(f"MultiViewStudent's observation set '{obs_set}' lacks the groups {missing}")
        obs_dim = obs[POLICY_GROUP].shape[-1]
        if obs_dim != self.layout.num_obs:
            raise ValueError(f"MultiViewStudent expects a {self.layout.num_obs}-d policy observation, got {obs_dim}")
        return groups, obs_dim

    def _get_latent_dim(self) -> int:
        return self._head_input_dim

    def as_jit(self) -> nn.Module:
        """The one-step deployable policy (new frame + action), for ``export_policy_to_jit``."""
        return ExportedStudent(self)

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Same module for ``export_policy_to_onnx`` (``verbose`` is the rsl-rl hook's argument)."""
        return ExportedStudent(self)

    def export_shapes(self) -> dict[str, tuple[int, ...]]:
        """Batch-1 shapes of every deployable input and intermediate, by name."""
        lay, gru = self.layout, self.depth_encoder.gru
        return {
            "proprio": (1, lay.n_proprio),
            "history": (1, lay.history_len * lay.n_proprio),
            "ego": (1, *self.image_shape),
            "exo": (1, *self.image_shape),
            "remote_flag": (1, 1),
            "hidden": (gru.num_layers, 1, gru.hidden_size),
            "depth_latent": (1, self.depth_encoder.latent_dim),
            "yaw": (1, 2),
        }
