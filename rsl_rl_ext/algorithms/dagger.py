"""DAgger distillation of the ROA teacher into the multi-view depth student (phase 2).

``class_name: rsl_rl_ext.algorithms.dagger:DAgger``; the student must be a ``MultiViewStudent``, the
teacher a ``ParkourTeacher`` with ``use_history_latent=True``.

Rollout (rsl-rl's ``Distillation.act``): the env is driven by the student's action a_S (DAgger); the
label a_T is the teacher's deployable path: a_T = head([p | E_scan(scandots) | v̂(p) | φ(history)]).
Update, per rollout of T control steps, replayed in order through the recurrent student:

    L_t = mean_b ‖a_S − a_T‖₂ + mean_b ‖Δψ̂_S − Δψ_T‖₂        (L2 norms, not squared: the paper's)

with Δψ_T the true (Δψ, Δψ_next) of the policy observation (entries 5:7). Truncated BPTT: every
``gradient_length`` control steps (default 24 → 5 windows of a 120-step rollout) one Adam step on the
window's mean loss (1/K)·Σ_{t in window} L_t, gradients clipped to ``max_grad_norm``, then the recurrent
state is detached. ``use_mixed_precision`` (rsl-rl's name; default off) runs the replay's student pass
under bfloat16 autocast, the loss and the Adam step in float32, as rsl-rl's Distillation does. The
frozen estimator is left out of the optimiser. Each window is one ``forward_sequence`` pass of the
student (the GRU steps in order over the window's frames, the rest batched over its steps): the
step-by-step replay took ~180 small kernels per step and was launch-bound on a GPU (5.7 s of a 7.6 s
iteration at 4,096 envs in 8 groups on an H200). Windowed, the update is still bound by the host that
issues its kernels (docs/performance.md); ``cuda_graph`` (off here, on in the students' config; CUDA
on one device) captures each window position's step (student pass, loss, backward, clipping, Adam step)
as a CUDA graph once and replays it for every env group, the group's window and recurrent state
copied into the graph's inputs (cuda_graph.py; the optimiser is then a capturable Adam).
``cuda_graph_act`` (off here, on in the students' config since a card checked it) replays the rollout's
student and teacher pass the same way, one graph per bound on the fresh worlds (extras["max_fresh"]), the
observation and recurrent state copied in.

Env minibatches: each epoch replays the rollout for ``num_mini_batches`` random groups of envs in
turn (each group's sequences whole, from its own start state), so one rollout gives
``num_mini_batches × T / gradient_length`` Adam steps. The baseline (EP) takes one Adam step per
rollout of 96 envs × 120 steps (11.5k samples) for 10k iterations; with one group, 4,096 envs take
only 5 steps per 491k samples, too few for the same sample budget (tested on CPU: the loss stays
flat). 8 groups at 4,096 envs take 40 steps of 12.3k samples per iteration, EP's batch size.

Storage: rsl-rl's ``RolloutStorage`` keeps each group in the dtype of the template observation it is
built from, so ``construct_algorithm`` builds it from a template whose image groups are float16 (runner
key ``float16_obs_groups``, default depth_ego and depth_exo): 20,184 B of images per env-step instead
of 40,368 (float16 resolves normalised depth in [−0.5, 0.5] to ≤ 2.4e-4, i.e. ≤ 0.7 mm over 3 m). It
keeps only the groups that ``obs_groups`` names: a one-camera student's task leaves the other camera's
(zero) images out, 10,092 B per env-step, 4.96 GB at 4,096 envs × 120 steps.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import torch
import torch.nn as nn
from tensordict import TensorDict

from rsl_rl.algorithms import Distillation
from rsl_rl.env import VecEnv
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import resolve_optimizer

from rsl_rl_ext.algorithms.cuda_graph import GraphedUpdate
from rsl_rl_ext.algorithms.rollout_checks import assert_finite_rollout
from rsl_rl_ext.modules.student import FRESH_GROUP, IMAGE_GROUPS, MultiViewStudent, frame_steps_of
from rsl_rl_ext.modules.teacher import ParkourTeacher

DEFAULT_FLOAT16_OBS_GROUPS = tuple(IMAGE_GROUPS.values())


@dataclass
class Window:
    """One TBPTT window of one env group: its stored steps (K, n), the recurrent state it starts from (None
    at the first update's start) and the env's frame schedule over it (host lists, which shape the student
    pass: part of a graph's key)."""

    observations: TensorDict
    dones: torch.Tensor
    privileged_actions: torch.Tensor
    hidden: torch.Tensor | None
    frame: torch.Tensor | None
    frame_steps: list
    frame_slots: list

    def clone(self) -> Window:
        return Window(*(t.clone() for t in self.tensors()), self.frame_steps, self.frame_slots)

    def tensors(self) -> tuple:
        return self.observations, self.dones, self.privileged_actions, self.hidden, self.frame

    def schedule_key(self, start: int) -> tuple:
        """What the student pass's code path and shapes depend on: the window's place, its steps × envs
        (a last env group may be smaller) and which of its steps may bring a frame and share a slot (slots
        as the position of their first step: the env's slot ids grow)."""
        first = {}
        slots = tuple(None if s is None else first.setdefault(s, t) for t, s in enumerate(self.frame_slots))
        return start, tuple(self.dones.shape), tuple(self.frame_steps), slots


@dataclass
class StepInputs:
    """One control step's inputs to the student's and the teacher's pass: the observation and the recurrent
    state the student starts the step from."""

    observations: TensorDict
    hidden: torch.Tensor
    frame: torch.Tensor

    def clone(self) -> StepInputs:
        return StepInputs(*(t.clone() for t in self.tensors()))

    def tensors(self) -> tuple:
        return self.observations, self.hidden, self.frame


def dagger_loss(
    student_actions: torch.Tensor, teacher_actions: torch.Tensor, student_yaw: torch.Tensor, teacher_yaw: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """(L_a, L_ψ) = (mean_b ‖a_S − a_T‖₂, mean_b ‖Δψ_S − Δψ_T‖₂); the loss is L_a + L_ψ."""
    return (student_actions - teacher_actions).norm(dim=-1).mean(), (student_yaw - teacher_yaw).norm(dim=-1).mean()


class DAgger(Distillation):
    """rsl-rl ``Distillation`` with the paper's loss, the yaw target and truncated BPTT (module docstring)."""

    student: MultiViewStudent
    teacher: ParkourTeacher

    def __init__(
        self,
        student: MultiViewStudent,
        teacher: ParkourTeacher,
        storage: RolloutStorage,
        num_learning_epochs: int = 1,
        num_mini_batches: int = 1,
        gradient_length: int = 24,
        learning_rate: float = 1e-3,
        max_grad_norm: float = 1.0,
        optimizer: str = "adam",
        use_mixed_precision: bool = False,
        cuda_graph: bool = False,
        cuda_graph_act: bool = False,
        **kwargs,
    ) -> None:
        if not isinstance(student, MultiViewStudent):
            raise TypeError(f"DAgger needs a MultiViewStudent, got {type(student).__name__}")
        if not getattr(teacher, "use_history_latent", False):
            raise ValueError("DAgger labels with the teacher's deployable path: set teacher use_history_latent=True")
        if storage.num_transitions_per_env % gradient_length != 0:
            raise ValueError(
                f"gradient_length ({gradient_length}) must divide num_steps_per_env ({storage.num_transitions_per_env})"
            )
        if num_mini_batches < 1:
            raise ValueError(f"num_mini_batches must be ≥ 1, got {num_mini_batches}")
        super().__init__(
            student,
            teacher,
            storage,
            num_learning_epochs=num_learning_epochs,
            gradient_length=gradient_length,
            learning_rate=learning_rate,
            max_grad_norm=max_grad_norm,
            optimizer=optimizer,
            use_mixed_precision=use_mixed_precision,
            **kwargs,
        )
        self.cuda_graph = cuda_graph and torch.device(self.device).type == "cuda" and not self.is_multi_gpu
        self.cuda_graph_act = cuda_graph_act and torch.device(self.device).type == "cuda" and not self.is_multi_gpu
        # Distillation's optimiser holds every student parameter; leave the frozen estimator out. A captured
        # step needs its step count on the device (capturable).
        optimizer_class = resolve_optimizer(optimizer)
        if self.cuda_graph and "capturable" not in inspect.signature(optimizer_class).parameters:
            raise ValueError(f"algorithm.cuda_graph needs an optimiser with capturable steps (adam, adamw), "
                             f"got {optimizer!r}")
        capturable = {"capturable": True} if self.cuda_graph else {}
        self.optimizer = optimizer_class(student.trainable_parameters(), lr=learning_rate, **capturable)  # type: ignore
        self._graphed = self._new_graphed_update()
        self._graphed_act = self._new_graphed_act()
        self.num_mini_batches = num_mini_batches
        # The env's host-side frame schedule (extras["max_fresh"]) for the next observation, and per
        # stored step, so neither the rollout nor its replay reads depth_fresh back per step.
        self._next_max_fresh: int | None = None
        self._rollout_max_fresh: list = []
        # ... and extras["frame_slot"]: the frame steps that deliver one frame replay as one encoder step.
        self._next_frame_slot = None
        self._rollout_frame_slots: list = []
        self._stored_groups = list(storage.observations.keys())  # storage_template's

    def act(self, obs: TensorDict) -> torch.Tensor:
        max_fresh, state = self._next_max_fresh, self._raw_student.get_hidden_state()
        self._rollout_max_fresh.append(max_fresh)
        self._rollout_frame_slots.append(self._next_frame_slot)
        with self._raw_student.frames_hint(max_fresh):
            if self._graphed_act is None or max_fresh is None or state is None:  # (the first step encodes all)
                actions = super().act(obs)
            else:  # a graph's outputs are overwritten by its next replay: keep copies
                key = (max_fresh, self._raw_student.training)  # what the pass's code path depends on
                # A step between frames reads no image: none is copied into its graph (330 MB at 4,096 envs).
                step_obs = obs if max_fresh else obs.exclude(*IMAGE_GROUPS.values())
                outputs = self._graphed_act(key, StepInputs(step_obs, *state))
                actions, privileged, hidden, frame = (t.clone() for t in outputs)
                self.student.reset(hidden_state=(hidden, frame))
                self.transition.actions, self.transition.privileged_actions = actions, privileged
        self.transition.observations = obs.select(*self._stored_groups)
        return actions

    def _act_step(self, inputs: StepInputs) -> tuple[torch.Tensor, ...]:
        """The student's and the teacher's pass of one control step from the given recurrent state: (the
        actions, the teacher's, the state after). The fresh-world bound and the student's mode are its graph's
        key and it reads no host value, so it can be captured."""
        self.student.reset(hidden_state=(inputs.hidden, inputs.frame))
        actions = self.student(inputs.observations, stochastic_output=True).detach()
        privileged = self.teacher(inputs.observations).detach()
        return (actions, privileged, *self._raw_student.get_hidden_state())

    def _new_graphed_act(self) -> GraphedUpdate | None:
        """The rollout's step as CUDA graphs, one per bound on the fresh worlds (none, a render step's, all)
        and mode: the host issues one launch for the student's and the teacher's 161 torch ops
        (docs/performance.md)."""
        if not self.cuda_graph_act:
            return None
        return GraphedUpdate(self._act_step, lambda: None, self.device, clone=StepInputs.clone,
                             tensors=StepInputs.tensors, max_graphs=6)

    def process_env_step(self, obs: TensorDict, rewards: torch.Tensor, dones: torch.Tensor, extras: dict) -> None:
        self._next_max_fresh = extras.get("max_fresh")
        self._next_frame_slot = extras.get("frame_slot")
        super().process_env_step(obs, rewards, dones, extras)

    @staticmethod
    def storage_template(obs: TensorDict, cfg: dict) -> TensorDict:
        """The observation groups that ``obs_groups`` names (all without it), the ``float16_obs_groups``
        in float16: the storage's groups and dtypes."""
        half = cfg.get("float16_obs_groups", DEFAULT_FLOAT16_OBS_GROUPS)
        named = {g for groups in cfg.get("obs_groups", {}).values() for g in groups} or set(obs.keys())
        return TensorDict(
            {k: v.half() if k in half else v for k, v in obs.items() if k in named},
            batch_size=obs.batch_size, device=obs.device,
        )

    @staticmethod
    def construct_algorithm(obs: TensorDict, env: VecEnv, cfg: dict, device: str) -> DAgger:
        """rsl-rl's construction from the storage template (float16 image groups)."""
        return Distillation.construct_algorithm(DAgger.storage_template(obs, cfg), env, cfg, device)  # type: ignore

    def update(self) -> dict[str, float]:
        """Replay the rollout in order from its start state, per env group; one optimiser step per
        ``gradient_length`` steps of a group."""
        assert_finite_rollout(self.storage)
        if len(self._rollout_max_fresh) != self.storage.num_transitions_per_env:
            raise RuntimeError(f"DAgger.act ran {len(self._rollout_max_fresh)} times for a rollout of "
                               f"{self.storage.num_transitions_per_env} stored steps")
        self.num_updates += 1
        totals = torch.zeros(2, device=self.device)
        for _ in range(self.num_learning_epochs):
            groups = self._env_groups()
            end_states = [self._replay(group, totals) for group in groups]
            self.student.reset(hidden_state=self._merge_states(groups, end_states))
        self.last_hidden_states = (self.student.get_hidden_state(), None)
        self.storage.clear()
        self._rollout_max_fresh, self._rollout_frame_slots = [], []
        replays = self.num_learning_epochs * len(groups) * self.storage.num_transitions_per_env
        action, yaw = (totals / replays).tolist()
        return {"action": action, "yaw": yaw}

    def _env_groups(self) -> list:
        """[None] (all envs, in place) for one minibatch, else a random partition of the envs."""
        if self.num_mini_batches == 1:
            return [None]
        return list(torch.randperm(self.storage.num_envs, device=self.device).chunk(self.num_mini_batches))

    def _replay(self, group: torch.Tensor | None, totals: torch.Tensor):
        """Replay the rollout of the envs `group` (None: all) with TBPTT, one window of
        ``gradient_length`` steps per student pass; adds its per-step mean (L_a, L_ψ) to `totals`;
        returns the group's recurrent state at the rollout's end."""
        def pick(x):
            return x if group is None else x[:, group]

        storage, length = self.storage, self.gradient_length
        state = self._select_state(self.last_hidden_states[0], group)
        for start in range(0, storage.num_transitions_per_env, length):
            window = slice(start, start + length)
            obs = pick(storage.observations[window])
            batch = Window(obs, pick(storage.dones[window]), pick(storage.privileged_actions[window]),
                           *(state or (None, None)), self._frame_steps(window, obs), self._rollout_frame_slots[window])
            if self._graphed is None or state is None:  # the first update's start: no state to copy in
                terms, *state = self._window_step(batch)
            else:
                terms, *state = self._graphed(batch.schedule_key(start), batch)
            state = tuple(state)
            totals += length * terms  # each term is the mean over the window's steps
        # A graph's outputs are overwritten by its next replay (the next group's same window).
        return state if self._graphed is None else tuple(s.clone() for s in state)

    def _window_step(self, window: Window) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """One window's student pass from its start state, loss and Adam step: (the detached (L_a, L_ψ),
        the recurrent state after it, done worlds zeroed). Reads no host value, so it can be captured."""
        self.student.reset(hidden_state=None if window.hidden is None else (window.hidden, window.frame))
        obs, yaw_slice = window.observations, slice(*self._raw_student.layout.yaw_slice)
        with torch.amp.autocast(device_type=torch.device(self.device).type, dtype=torch.bfloat16,
                                enabled=self.use_mixed_precision):
            actions = self._raw_student.forward_sequence(obs, window.dones, window.frame_steps, window.frame_slots)
        terms = dagger_loss(  # in float32: the norms of bfloat16 differences would round the loss
            actions.float(), window.privileged_actions, self._raw_student.predicted_yaw.float(),
            obs["policy"][..., yaw_slice],
        )
        self._gradient_step(terms[0] + terms[1])
        # Nothing may keep this step's graph alive: it would keep the parameters' gradient accumulators of the
        # first (eager) window, and their stream, which a CUDA graph's backward may not wait on.
        self._raw_student.predicted_yaw = self._raw_student.predicted_yaw.detach()
        self.student.reset(window.dones[-1].view(-1))
        return (torch.stack(terms).detach(), *self.student.get_hidden_state())

    def _new_graphed_update(self) -> GraphedUpdate | None:
        """The window step as CUDA graphs keyed by the window's schedule (one per window position), which
        every env group's same window replays in turn: one memory pool for all."""
        if not self.cuda_graph:
            return None
        return GraphedUpdate(self._window_step, lambda: self.optimizer.zero_grad(set_to_none=True), self.device,
                             clone=Window.clone, tensors=Window.tensors, share_pool=True, max_graphs=16)

    def _frame_steps(self, window: slice, obs: TensorDict) -> list[bool]:
        """Whether a frame may arrive at each step of the window: the env's schedule as recorded in the
        rollout, with one host read of depth_fresh only where it gave none."""
        bounds = self._rollout_max_fresh[window]
        if None in bounds:
            return frame_steps_of(obs[FRESH_GROUP])
        return [bound > 0 for bound in bounds]

    @staticmethod
    def _select_state(state, group: torch.Tensor | None):
        """The student's state (h (1, N, H), frame (N, F)) of the envs `group`."""
        if state is None or group is None:
            return state
        hidden, frame = state
        return hidden[:, group], frame[group]

    @staticmethod
    def _merge_states(groups: list, states: list):
        """The full-batch state from the groups' states (in env order)."""
        if groups[0] is None:
            return states[0]
        order = torch.argsort(torch.cat(groups))
        return (torch.cat([h for h, _ in states], dim=1)[:, order], torch.cat([f for _, f in states])[order])

    def _gradient_step(self, loss: torch.Tensor) -> None:
        """Adam step on the window loss with clipped gradients, then cut the graph through the state."""
        self.optimizer.zero_grad()
        loss.backward()
        if self.is_multi_gpu:
            self.reduce_parameters()
        if self.max_grad_norm:
            nn.utils.clip_grad_norm_(self._raw_student.trainable_parameters(), self.max_grad_norm)
        self.optimizer.step()
        self.student.detach_hidden_state()

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """rsl-rl's load; a PPO checkpoint also seeds the student's head, estimator and history encoder."""
        load_iteration = super().load(loaded_dict, load_cfg, strict)
        if "actor_state_dict" in loaded_dict:
            self._raw_student.load_teacher_parts(loaded_dict["actor_state_dict"])
        for group in self.optimizer.param_groups:  # a loaded state dict brings its own flag and step places:
            if "capturable" in group:                # a capturable step counts on the device, an eager one on
                group["capturable"] = self.cuda_graph  # the host (else a host read per parameter and step)
                for param in group["params"]:
                    state = self.optimizer.state.get(param, {})
                    if torch.is_tensor(state.get("step")):
                        state["step"] = state["step"].to(param.device if self.cuda_graph else "cpu")
        self._graphed = self._new_graphed_update()  # the graphs held the replaced optimiser states
        self._graphed_act = self._new_graphed_act()
        return load_iteration
