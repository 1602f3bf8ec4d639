"""Tests of the multi-view student, DAgger and StudentRunner, and the student export (CPU, real rsl-rl objects).

The environment is a tiny random VecEnv producing the student env's observation groups: a fixture for
the learning code only, the real env is tested elsewhere.
"""

import copy
import json
import os

import numpy as np
import onnxruntime as ort
import pytest
import torch
from tensordict import TensorDict
from torch.overrides import TorchFunctionMode

from legged_gym.sensors.frame_buffer import DelayedFrameBuffer
from rsl_rl_ext.algorithms.dagger import Window
from rsl_rl_ext.algorithms.storage_size import planned_storage, storage_bytes
from rsl_rl_ext.modules.obs_layout import ObsLayout
from rsl_rl.env import VecEnv
from rsl_rl_ext import (
    DAgger,
    MultiViewStudent,
    ParkourTeacher,
    StudentRunner,
    dagger_loss,
    export_student,
    storage_bytes_per_env,
)

LAYOUT = ObsLayout()
NUM_ACTIONS = 12
IMAGE = (1, 58, 87)
STUDENT_GROUPS = ["policy", "depth_ego", "depth_exo", "remote_flag", "depth_fresh"]
OBS_GROUPS = {"student": STUDENT_GROUPS, "teacher": ["policy"]}
FRAME_PERIOD = 5  # a new depth frame every 5th control step


def train_cfg(num_steps_per_env: int = 120, gradient_length: int = 24, **student) -> dict:
    """The StudentRunner train config (defaults of the real runs), with knobs to make the tests short."""
    return {
        "num_steps_per_env": num_steps_per_env,
        "save_interval": 1,
        "obs_groups": OBS_GROUPS,
        "logger": "tensorboard",
        "float16_obs_groups": ["depth_ego", "depth_exo"],
        "algorithm": {
            "class_name": "rsl_rl_ext.algorithms.dagger:DAgger",
            "num_learning_epochs": 1,
            "gradient_length": gradient_length,
            "learning_rate": 1e-3,
            "max_grad_norm": 1.0,
            "optimizer": "adam",
        },
        "student": {
            "class_name": "rsl_rl_ext.modules.student:MultiViewStudent",
            "cameras": "both",
            "use_remote_flag": True,
            "backbone": "compact",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            **student,
        },
        "teacher": {
            "class_name": "rsl_rl_ext.modules.teacher:ParkourTeacher",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            "distribution_cfg": {"class_name": "rsl_rl.modules:GaussianDistribution", "init_std": 1.0},
            "use_history_latent": True,
        },
    }


def random_obs(num_envs: int, gen: torch.Generator, fresh: bool = True) -> TensorDict:
    return TensorDict(
        {
            "policy": torch.randn(num_envs, LAYOUT.num_obs, generator=gen),
            "depth_ego": torch.rand(num_envs, *IMAGE, generator=gen) - 0.5,
            "depth_exo": torch.rand(num_envs, *IMAGE, generator=gen) - 0.5,
            "remote_flag": (torch.rand(num_envs, 1, generator=gen) > 0.3).float(),
            "depth_fresh": torch.full((num_envs, 1), float(fresh)),
        },
        batch_size=[num_envs],
    )


class RandomStudentEnv(VecEnv):
    """Student env groups with learnable privileged entries; a frame every 5th step; fixed-length episodes.

    Each frame draws per-world offsets o = (o_ego, o_exo) ~ U(−0.3, 0.3): the images are o + U(−0.1, 0.1)
    (held between frames), the scandots all 2·o_ego and Δψ = 2·o, so the student can learn both from
    the images. The rest of the policy observation is fresh noise every step.
    """

    def __init__(self, num_envs: int = 4, episode_length: int = 7) -> None:
        self.num_envs = num_envs
        self.num_actions = NUM_ACTIONS
        self.max_episode_length = episode_length
        self.episode_length_buf = torch.arange(num_envs) % episode_length  # staggered episodes
        self.device = "cpu"
        self.cfg = {}
        self.counter = 0
        self._gen = torch.Generator().manual_seed(0)
        self._obs = self._observe(fresh=True)

    def _observe(self, fresh: bool) -> TensorDict:
        obs = random_obs(self.num_envs, self._gen, fresh)
        if fresh:
            self._offsets = 0.6 * torch.rand(self.num_envs, 2, generator=self._gen) - 0.3
            noise = 0.2 * torch.rand(2, self.num_envs, *IMAGE, generator=self._gen) - 0.1
            self._images = [self._offsets[:, i].view(-1, 1, 1, 1) + noise[i] for i in range(2)]
        obs["depth_ego"], obs["depth_exo"] = self._images
        obs["policy"][:, LAYOUT.scan] = 2.0 * self._offsets[:, :1]
        obs["policy"][:, slice(*LAYOUT.yaw_slice)] = 2.0 * self._offsets
        return obs

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        self.counter += 1
        self.episode_length_buf += 1
        dones = self.episode_length_buf >= self.max_episode_length
        self.episode_length_buf[dones] = 0
        self._obs = self._observe(fresh=self.counter % FRAME_PERIOD == 0)
        rewards = -actions.pow(2).mean(dim=-1)
        return self._obs, rewards, dones.long(), {"time_outs": dones.clone()}


def make_teacher(gen_seed: int = 0, **kwargs) -> ParkourTeacher:
    torch.manual_seed(gen_seed)
    obs = random_obs(2, torch.Generator().manual_seed(0))
    kwargs.setdefault("use_history_latent", True)
    return ParkourTeacher(obs, {"teacher": ["policy"]}, "teacher", NUM_ACTIONS, **kwargs)


def make_student(teacher: ParkourTeacher | None = None, **kwargs) -> MultiViewStudent:
    obs = random_obs(2, torch.Generator().manual_seed(0))
    kwargs.setdefault("use_remote_flag", kwargs.get("cameras", "both") != "ego")
    student = MultiViewStudent(obs, OBS_GROUPS, "student", NUM_ACTIONS, **kwargs)
    student.load_teacher_parts((teacher or make_teacher()).state_dict())
    return student


def ppo_checkpoint(path, actor_state_dict: dict) -> str:
    """A checkpoint as TeacherRunner writes it (only the keys the student side reads matter)."""
    torch.save({"actor_state_dict": actor_state_dict, "iter": 7, "infos": None}, path)
    return str(path)


def step(student: MultiViewStudent, obs: TensorDict) -> torch.Tensor:
    with torch.no_grad():
        return student(obs)


# --- model -----------------------------------------------------------------------------------------
def test_camera_backbones_share_no_parameters():
    for backbone in ("compact", "pooled", "baseline"):
        student = make_student(backbone=backbone)
        ego, exo = student.depth_encoder.backbones["ego"], student.depth_encoder.backbones["exo"]
        ego_storage = {p.untyped_storage().data_ptr() for p in ego.parameters()}
        assert not ego_storage & {p.untyped_storage().data_ptr() for p in exo.parameters()}
        with torch.no_grad():
            assert ego(torch.zeros(3, *IMAGE)).shape == (3, 32)
    assert sum(p.numel() for p in ego.parameters()) == 8_010_784  # DepthOnlyFCBackbone58x87
    assert ego[6].in_features == 62_400  # [64, 25, 39] flattened
    compact = make_student().depth_encoder.backbones["ego"]
    assert sum(p.numel() for p in compact.parameters()) == 48_160
    pooled = make_student(backbone="pooled").depth_encoder.backbones["ego"]
    assert sum(p.numel() for p in pooled.parameters()) == 388_192
    assert pooled[10].in_features == 2_560  # [64, 5, 8] flattened


def test_actor_equals_teacher_at_initialisation():
    teacher = make_teacher()
    student = make_student(teacher)
    gen = torch.Generator().manual_seed(3)
    proprio, history = torch.randn(5, 50, generator=gen), torch.randn(5, 500, generator=gen)
    depth_latent, yaw = torch.randn(5, 32, generator=gen), torch.randn(5, 2, generator=gen)
    with torch.no_grad():
        p = proprio.clone()
        p[:, 5:7] = yaw
        head_input = torch.cat([p, depth_latent, teacher.estimator(p), teacher.history_encoder(history)], dim=-1)
        expected = teacher.distribution.deterministic_output(teacher.mlp(head_input))
        actual = student.mlp(student.actor_input(proprio, history, depth_latent, yaw))
    assert torch.equal(actual, expected)
    assert not any(p.requires_grad for p in student.actor_input.estimator.parameters())
    assert not any(p.requires_grad for p in student.actor_input.history_encoder.parameters())  # the default
    tuned = make_student(teacher, freeze_history_encoder=False)
    assert all(p.requires_grad for p in tuned.actor_input.history_encoder.parameters())


def test_a_true_velocity_head_reads_the_policy_observation_and_cannot_be_deployed():
    """head_velocity='true' (the released code's student): the head's velocity slot is the observation's
    priv_explicit, not v̂; the rest of the step is the estimated student's. Its export is refused."""
    estimated, true = make_student(), make_student(head_velocity="true")
    true.load_state_dict(estimated.state_dict())
    obs = random_obs(3, torch.Generator().manual_seed(4))
    seen = {}
    for name, student in (("estimated", estimated), ("true", true)):
        hook = student.mlp.register_forward_hook(lambda m, args, out, n=name: seen.setdefault(n, args[0]))
        step(student, obs)
        hook.remove()
    velocity = slice(LAYOUT.n_proprio + 32, LAYOUT.n_proprio + 32 + LAYOUT.n_priv_explicit)  # after p' and z
    assert torch.equal(seen["true"][:, velocity], obs["policy"][:, LAYOUT.priv_explicit])
    assert not torch.equal(seen["estimated"][:, velocity], obs["policy"][:, LAYOUT.priv_explicit])
    others = torch.ones(seen["true"].shape[-1], dtype=torch.bool)
    others[velocity] = False
    assert torch.equal(seen["true"][:, others], seen["estimated"][:, others])
    with pytest.raises(ValueError, match="reads the true base velocity cannot be deployed"):
        true.as_onnx()
    with pytest.raises(ValueError, match="head_velocity must be one of"):
        make_student(head_velocity="measured")


def test_hidden_state_is_zeroed_only_for_done_worlds():
    student = make_student()
    gen = torch.Generator().manual_seed(1)
    step(student, random_obs(4, gen))
    step(student, random_obs(4, gen))
    hidden, frame = student.get_hidden_state()
    assert hidden.shape == (1, 4, 512) and frame.shape == (4, 34)
    assert (hidden.abs().sum(-1) > 0).all()
    student.reset(torch.tensor([0, 1, 0, 1]))
    new_hidden, new_frame = student.get_hidden_state()
    assert torch.equal(new_hidden[:, [0, 2]], hidden[:, [0, 2]])
    assert (new_hidden[:, [1, 3]] == 0).all()
    assert torch.equal(new_frame, frame)  # held until the next frame
    assert (hidden.abs().sum(-1) > 0).all()  # the saved state itself is not modified


def test_latent_and_yaw_are_held_between_frames():
    student = make_student()
    gen = torch.Generator().manual_seed(2)
    fresh = random_obs(3, gen)
    step(student, fresh)
    hidden, frame = student.get_hidden_state()
    yaw = student.predicted_yaw.clone()
    held = random_obs(3, gen, fresh=False)  # new images, no new frame
    held["policy"] = fresh["policy"]
    action = step(student, held)
    assert torch.equal(student.get_hidden_state()[0], hidden) and torch.equal(student.get_hidden_state()[1], frame)
    assert torch.equal(student.predicted_yaw, yaw)
    replay = make_student()
    replay.load_state_dict(student.state_dict())
    assert torch.equal(step(replay, fresh), action)  # the held step acted on the fresh step's latent
    held["depth_fresh"][:] = 1.0
    step(student, held)
    assert not torch.equal(student.get_hidden_state()[0], hidden)


@pytest.mark.parametrize("fresh", [True, False])
def test_action_ignores_privileged_observations(fresh):
    student = make_student().eval()  # deployed
    gen = torch.Generator().manual_seed(4)
    first, obs = random_obs(3, gen), random_obs(3, gen, fresh=fresh)
    perturbed = obs.clone()
    for block in (LAYOUT.scan, slice(*LAYOUT.yaw_slice), LAYOUT.priv_explicit, LAYOUT.priv_latent):
        n = block.stop - block.start
        perturbed["policy"][:, block] += 5.0 * torch.randn(3, n, generator=gen)
    actions = []
    for x in (obs, perturbed):
        student.reset()
        step(student, first)
        actions.append(step(student, x))
    assert torch.equal(actions[0], actions[1])


def test_training_head_takes_the_true_heading_only_where_it_is_far_off():
    """In training, worlds with |Δψ| ≥ 0.6 act on the true (Δψ, Δψ_next), the others on Δψ̂ (EP's
    distillation, both signs alike); in eval mode every world acts on Δψ̂, and Δψ̂ itself is unchanged."""
    student = make_student()
    obs = random_obs(4, torch.Generator().manual_seed(5))
    yaw = slice(*LAYOUT.yaw_slice)
    obs["policy"][:, yaw] = torch.tensor([[0.1, 2.0], [-0.5, 0.3], [0.7, -1.0], [-1.2, 0.2]])
    outputs = {}
    for mode in ("train", "eval"):
        getattr(student, mode)()
        student.reset()
        actions = step(student, obs)
        outputs[mode] = (actions, student.predicted_yaw.clone())
        if mode == "train":  # the same step with the head forced to Δψ̂ everywhere: what eval computes
            x = obs["policy"]
            head_input = student.actor_input(x[:, LAYOUT.proprio], x[:, LAYOUT.history],
                                             student.hidden_state[1][:, :-2], torch.where(
                                                 x[:, 5:6].abs() < 0.6, student.predicted_yaw, x[:, yaw]))
            with torch.no_grad():
                assert torch.allclose(student.mlp(head_input), actions, atol=1e-6)
    (train_a, train_yaw), (eval_a, eval_yaw) = outputs["train"], outputs["eval"]
    assert torch.equal(train_yaw, eval_yaw)
    near = torch.tensor([True, True, False, False])  # |Δψ| < 0.6
    assert torch.allclose(train_a[near], eval_a[near], atol=1e-6)
    assert (train_a[~near] - eval_a[~near]).abs().amax(dim=-1).min() > 1e-4


def test_dagger_loss_is_the_paper_formula():
    a_s = torch.tensor([[3.0, 4.0, 0.0], [1.0, 1.0, 1.0]])
    a_t = torch.tensor([[0.0, 0.0, 0.0], [1.0, 1.0, 3.0]])
    yaw_s = torch.tensor([[0.5, 0.0], [0.0, 0.0]])
    yaw_t = torch.tensor([[0.5, 1.0], [0.6, 0.8]])
    action, yaw = dagger_loss(a_s, a_t, yaw_s, yaw_t)
    assert action.item() == pytest.approx((5.0 + 2.0) / 2)  # L2 norms, not squared
    assert yaw.item() == pytest.approx((1.0 + 1.0) / 2)


# --- algorithm -------------------------------------------------------------------------------------
def make_alg(num_envs: int = 4, num_steps: int = 10, gradient_length: int = 5, **alg_cfg):
    env = RandomStudentEnv(num_envs)
    cfg = train_cfg(num_steps, gradient_length)
    cfg["algorithm"].update(alg_cfg)
    cfg["multi_gpu"] = None
    torch.manual_seed(0)
    alg = DAgger.construct_algorithm(env.get_observations(), env, cfg, "cpu")
    alg.load({"actor_state_dict": make_teacher().state_dict()}, None, True)
    return alg, env


def collect(alg: DAgger, env: RandomStudentEnv) -> None:
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(alg.storage.num_transitions_per_env):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)


def test_storage_keeps_images_in_float16():
    alg, env = make_alg(num_steps=10)
    obs = alg.storage.observations
    assert obs["depth_ego"].dtype == obs["depth_exo"].dtype == torch.float16
    assert obs["policy"].dtype == torch.float32
    # per env-step: policy 714·4 + images 2·5046·2 + flag, fresh 2·4 + actions, labels 2·12·4 + reward 4 + done 1
    assert storage_bytes_per_env(alg.storage) == 10 * (2856 + 20184 + 8 + 96 + 4 + 1)
    planned = planned_storage(env, {**train_cfg(10, 5), "multi_gpu": None})  # sized before allocating
    assert storage_bytes(planned) == storage_bytes(alg.storage) and planned.observations["policy"].is_meta


def test_update_loss_is_the_formula_over_the_replayed_rollout():
    alg, env = make_alg(learning_rate=0.0)  # no step: the replay sees the rollout's weights
    start = alg.student.get_hidden_state()
    collect(alg, env)
    storage = alg.storage
    expected = torch.zeros(2)
    with torch.no_grad():
        alg.student.reset(hidden_state=start)
        for t in range(storage.num_transitions_per_env):
            obs = storage.observations[t]
            actions = alg.student(obs)
            yaw = alg.student.predicted_yaw
            terms = dagger_loss(actions, storage.privileged_actions[t], yaw, obs["policy"][:, 5:7])
            expected += torch.stack(terms)
            alg.student.reset(storage.dones[t].view(-1))
    expected /= storage.num_transitions_per_env
    losses = alg.update()
    assert set(losses) == {"action", "yaw"}
    assert losses["action"] == pytest.approx(expected[0].item(), rel=1e-5)
    assert losses["yaw"] == pytest.approx(expected[1].item(), rel=1e-5)


def test_env_minibatches_replay_each_env_whole_and_step_per_group_window():
    """Without weight changes, a replay in 3 random env groups gives the full replay's losses and
    end state exactly (each env's sequence is replayed whole from its own start state); with them, one
    Adam step per group and window (3 groups × 10/5 windows = 6)."""
    results = []
    for groups in (1, 3):
        alg, env = make_alg(num_envs=6, learning_rate=0.0, num_mini_batches=groups)
        for _ in range(2):  # the second update starts from the first one's stored state
            collect(alg, env)
            losses = alg.update()
        results.append((losses, alg.student.get_hidden_state()))
    (full_losses, (full_h, full_frame)), (group_losses, (group_h, group_frame)) = results
    assert group_losses == pytest.approx(full_losses, rel=1e-5)
    assert torch.allclose(group_h, full_h, atol=1e-6) and torch.allclose(group_frame, full_frame, atol=1e-6)

    alg, env = make_alg(num_envs=6, num_mini_batches=3)
    steps = []
    alg.optimizer.step = lambda *a, step=alg.optimizer.step, **k: (steps.append(1), step(*a, **k))[1]
    collect(alg, env)
    alg.update()
    assert len(steps) == 6


def test_env_is_driven_by_the_student_and_labelled_by_the_deployable_teacher():
    alg, env = make_alg()
    obs = env.get_observations()
    with torch.inference_mode():
        actions = alg.act(obs)
        x = obs["policy"]
        expected = alg.teacher.act_inference(x[:, LAYOUT.proprio], x[:, LAYOUT.history], x[:, LAYOUT.scan])
        alg.student.reset()
        assert torch.equal(actions, alg.student(obs))  # DAgger: the student's (mean) action is applied
    assert torch.allclose(alg.transition.privileged_actions, expected, atol=1e-6)
    assert not torch.allclose(actions, expected, atol=1e-3)


def test_dagger_config_errors():
    env = RandomStudentEnv()
    for change, message in (({"teacher": {"use_history_latent": False}}, "use_history_latent"),
                            ({"algorithm": {"gradient_length": 7}}, "gradient_length"),
                            ({"algorithm": {"num_mini_batches": 0}}, "num_mini_batches")):
        cfg = train_cfg(10, 5)
        for section, values in change.items():
            cfg[section].update(values)
        cfg["multi_gpu"] = None
        with pytest.raises(ValueError, match=message):
            DAgger.construct_algorithm(env.get_observations(), env, cfg, "cpu")


def test_iterations_lower_the_loss_on_a_fixed_teacher():
    alg, env = make_alg(num_envs=8, num_steps=10, gradient_length=5)
    teacher_before = {k: v.clone() for k, v in alg.teacher.state_dict().items()}
    estimator_before = [p.clone() for p in alg.student.actor_input.estimator.parameters()]
    losses = []
    for _ in range(12):
        collect(alg, env)
        loss = alg.update()
        losses.append(loss["action"] + loss["yaw"])
    assert np.mean(losses[-3:]) < 0.8 * np.mean(losses[:3])
    assert all(torch.equal(v, alg.teacher.state_dict()[k]) for k, v in teacher_before.items())
    assert all(torch.equal(a, b) for a, b in zip(estimator_before, alg.student.actor_input.estimator.parameters()))


def test_a_frozen_history_encoder_keeps_the_teachers_weights_through_updates():
    """freeze_history_encoder: φ stays the teacher's copy while the head and the encoder learn."""
    env = RandomStudentEnv(8)
    cfg = train_cfg(10, 5)
    cfg["student"]["freeze_history_encoder"] = True
    cfg["multi_gpu"] = None
    torch.manual_seed(0)
    alg = DAgger.construct_algorithm(env.get_observations(), env, cfg, "cpu")
    alg.load({"actor_state_dict": make_teacher().state_dict()}, None, True)
    phi = alg.student.actor_input.history_encoder
    before = [p.clone() for p in phi.parameters()]
    head_before = [p.clone() for p in alg.student.mlp.parameters()]
    for _ in range(2):
        collect(alg, env)
        alg.update()
    assert not any(p.requires_grad for p in phi.parameters())
    assert all(torch.equal(a, b) for a, b in zip(before, phi.parameters(), strict=True))
    assert not all(torch.equal(a, b) for a, b in zip(head_before, alg.student.mlp.parameters(), strict=True))


class HintedStudentEnv(RandomStudentEnv):
    """RandomStudentEnv that also reports its frame schedule on the host, as MultiViewParkour does."""

    def step(self, actions: torch.Tensor):
        obs, rewards, dones, extras = super().step(actions)
        extras["max_fresh"] = self.num_envs if self.counter % FRAME_PERIOD == 0 else 0
        return obs, rewards, dones, extras


def test_env_frame_hints_skip_host_reads_without_changing_the_training(monkeypatch):
    """With the env's hint, rollout and replay never read depth_fresh back but for the run's very first
    observation (which no step reported), and the losses and weights are those of the unhinted run;
    no hint outlives its step."""
    import rsl_rl_ext.algorithms.dagger as dagger_module
    import rsl_rl_ext.modules.student as student_module

    reads = []

    def counted(fresh, read=student_module.frame_steps_of):
        reads.append(fresh.shape[0])
        return read(fresh)

    monkeypatch.setattr(student_module, "frame_steps_of", counted)
    monkeypatch.setattr(dagger_module, "frame_steps_of", counted)
    results = []
    for env_class in (RandomStudentEnv, HintedStudentEnv):
        reads.clear()
        alg, _ = make_alg()
        env = env_class(4)
        losses = []
        for _ in range(2):
            collect(alg, env)
            losses.append(alg.update())
        assert alg.student.max_fresh is None
        results.append((losses, [p.clone() for p in alg.student.parameters()], list(reads)))
    (plain_losses, plain_weights, plain_reads), (hinted_losses, hinted_weights, hinted_reads) = results
    assert hinted_losses == plain_losses
    assert all(torch.equal(a, b) for a, b in zip(plain_weights, hinted_weights))
    # Unhinted: each rollout step after the first (one step each), each replayed window (5 steps each).
    assert plain_reads == [1] * 9 + [5, 5] + [1] * 10 + [5, 5]
    assert hinted_reads == [5]  # the first window of the first replay, whose first step no env step reported


class BufferedStudentEnv(RandomStudentEnv):
    """RandomStudentEnv whose images reach the worlds as MultiViewParkour's do: through a DelayedFrameBuffer
    (a frame every 5th step, 1 step of latency, a new episode's first frame at once), with its host-side
    schedule in extras; `slots=False` leaves extras["frame_slot"] out; `max_first_frames` bounds the worlds a
    frame starts at once."""

    def __init__(self, num_envs: int = 6, episode_length: int = 7, slots: bool = True,
                 max_first_frames: int | None = None) -> None:
        self.slots = slots
        self.buffer = DelayedFrameBuffer(num_envs, (2, *IMAGE), update_interval=FRAME_PERIOD, delay=1,
                                         max_first_frames=max_first_frames)
        super().__init__(num_envs, episode_length)

    def _observe(self, fresh: bool) -> TensorDict:
        obs = super()._observe(fresh)
        delivered = self.buffer.step(self.counter, torch.stack(self._images, 1) if fresh else None)
        obs["depth_ego"], obs["depth_exo"] = delivered[:, 0].clone(), delivered[:, 1].clone()
        obs["depth_fresh"] = self.buffer.fresh.float().unsqueeze(1)
        return obs

    def step(self, actions: torch.Tensor):
        self.counter += 1
        self.episode_length_buf += 1
        dones = self.episode_length_buf >= self.max_episode_length
        self.episode_length_buf[dones] = 0
        self.buffer.reset(dones)
        self._obs = self._observe(fresh=self.counter % FRAME_PERIOD == 0)
        extras = {"time_outs": dones.clone(), "max_fresh": self.buffer.max_fresh}
        if self.slots:
            extras["frame_slot"] = self.buffer.arrival_slot
        return self._obs, -actions.pow(2).mean(dim=-1), dones.long(), extras


def test_frames_of_one_slot_replay_as_one_gru_step_with_the_same_training():
    """With the env's frame slots the replay encodes a frame's render and delivery steps together (half
    the GRU steps of a rollout with 1 step of latency): the same actions and end state from the same start,
    and the same training up to float rounding (Adam steps on gradients summed in another order)."""
    results = []
    for slots in (False, True):
        alg, _ = make_alg(num_envs=6, num_steps=20, gradient_length=10)
        env = BufferedStudentEnv(6, slots=slots)
        gru_steps = []
        hook = alg.student.depth_encoder.gru.register_forward_hook(lambda m, a, o, steps=gru_steps: steps.append(1))
        losses = []
        for _ in range(2):
            collect(alg, env)
            gru_steps.clear()
            losses.append(alg.update())
        hook.remove()
        results.append((losses, [p.detach().clone() for p in alg.student.parameters()], len(gru_steps)))
    (plain_losses, plain_weights, plain_steps), (slot_losses, slot_weights, slot_steps) = results
    assert plain_steps == 8 and slot_steps == 4  # 2 windows × (4 frame steps | 2 slots) of 10 steps
    for plain, slotted in zip(plain_losses, slot_losses):
        assert slotted == pytest.approx(plain, rel=1e-5)
    for a, b in zip(plain_weights, slot_weights):
        assert torch.allclose(a, b, atol=1e-5)

    collect(alg, env)  # the last (slotted) run's next rollout, replayed both ways from its start state
    storage, student = alg.storage, alg.student
    obs, dones = storage.observations[:10], storage.dones[:10]
    hints, slots = [bound > 0 for bound in alg._rollout_max_fresh[:10]], alg._rollout_frame_slots[:10]
    assert slots[0] == slots[1] and slots[0] is not None and (storage.observations["depth_fresh"][:2].sum(1) > 0).all()
    replays = []
    with torch.no_grad():
        for frame_slots in (None, slots):
            student.reset(hidden_state=alg.last_hidden_states[0])
            replays.append((student.forward_sequence(obs, dones, hints, frame_slots), *student.get_hidden_state()))
    for plain, slotted in zip(*replays):
        assert torch.allclose(plain, slotted, atol=1e-6)


def test_a_render_step_encodes_only_the_worlds_it_may_reach_with_the_same_actions():
    """Given the env's bound (max_fresh: at a render step, the most worlds it starts at once), the pass
    encodes a batch of that size, gathered and scattered on the device: the actions and the state are
    those of the pass over every world, also where more worlds start an episode than the bound."""
    env = BufferedStudentEnv(8, episode_length=3, max_first_frames=2)
    compact, full = make_student().eval(), make_student().eval()
    obs, sizes, started = env.get_observations(), [], []
    hook = compact.depth_encoder.gru.register_forward_hook(lambda m, a, o: sizes.append(a[0].shape[1]))
    bound = None
    with torch.no_grad():
        for _ in range(30):
            with compact.frames_hint(bound):
                actions = compact(obs)
            with full.frames_hint(None if bound is None else 8 * (bound > 0)):
                expected = full(obs)
            torch.testing.assert_close(actions, expected, rtol=0, atol=1e-6)
            for a, b in zip(compact.get_hidden_state(), full.get_hidden_state(), strict=True):
                torch.testing.assert_close(a, b, rtol=0, atol=1e-6)
            obs, _, dones, extras = env.step(actions)
            started.append(int(dones.sum()))
            bound = extras["max_fresh"]
            compact.reset(dones)
            full.reset(dones)
    hook.remove()
    assert 2 in sizes and 8 in sizes  # render steps in batches of 2, deliveries of all 8
    assert max(sum(started[k:k + FRAME_PERIOD]) for k in range(len(started))) > 2  # more starts than the bound


def test_windowed_replay_takes_the_steps_of_a_step_by_step_tbptt():
    """The update (each window in one student pass) moves the weights as the algorithm's definition,
    written step by step: per window of K steps one clipped Adam step on (1/K)·Σ_t L_t, h reset after
    each done. Windows of 10 steps hold 2 frames and episode ends between and after them."""
    alg, env = make_alg(num_steps=20, gradient_length=10, learning_rate=1e-3)
    collect(alg, env)
    alg.update()  # the second update starts from a stored recurrent state
    collect(alg, env)
    storage = alg.storage
    rollout = [(storage.observations[t].clone(), storage.privileged_actions[t].clone(), storage.dones[t].clone())
               for t in range(storage.num_transitions_per_env)]
    start = alg.last_hidden_states[0]
    student = alg.student
    weights = {k: v.clone() for k, v in student.state_dict().items()}
    optimizer_state = copy.deepcopy(alg.optimizer.state_dict())
    alg.update()
    updated = [p.detach().clone() for p in student.trainable_parameters()]

    student.load_state_dict(weights)
    alg.optimizer.load_state_dict(optimizer_state)
    student.reset(hidden_state=start)
    window = []
    for obs, labels, dones in rollout:
        actions = student(obs)
        window.append(sum(dagger_loss(actions, labels, student.predicted_yaw, obs["policy"][:, 5:7])))
        if len(window) == 10:
            alg.optimizer.zero_grad()
            torch.stack(window).mean().backward()
            torch.nn.utils.clip_grad_norm_(student.trainable_parameters(), 1.0)
            alg.optimizer.step()
            student.detach_hidden_state()
            window = []
        student.reset(dones.view(-1))
    assert sum(d.sum() for _, _, d in rollout) > 0
    for reference, windowed in zip(student.trainable_parameters(), updated):
        assert torch.allclose(reference, windowed, atol=1e-6)


class ReplayLike:
    """A captured graph's replay as the CPU can run it (no graphs there): `step` on copies of its inputs, the
    student's recurrent state poisoned before (a replay reads only its inputs) and after (it runs no Python:
    the student keeps what the capture left), into the same output tensors at every replay of a key."""

    def __init__(self, alg, step):
        self.alg, self.step, self.keys, self.outputs = alg, step, [], {}

    def poison(self, hidden, frame):
        self.alg.student.reset(hidden_state=(hidden * float("nan"), frame * float("nan")))

    def __call__(self, key, inputs):
        self.keys.append(key)
        self.poison(inputs.hidden, inputs.frame)
        new = self.step(inputs.clone())
        self.poison(*new[-2:])
        static = self.outputs.setdefault(key, tuple(torch.empty_like(t) for t in new))
        for out, value in zip(static, new):
            out.copy_(value)
        return static


def test_a_windows_graph_is_keyed_by_its_schedule_not_by_its_frame_ids():
    """algorithm.cuda_graph replays one graph per window position: the env's slot ids grow from rollout to
    rollout, so the key holds where each slot first occurs in the window, with the window's start and
    which of its steps may bring a frame and its steps × envs (what shapes the student pass)."""
    def key(start, frame_steps, slots, envs=4):
        dones = torch.zeros(len(frame_steps), envs)
        return Window(None, dones, None, None, None, frame_steps, slots).schedule_key(start)

    steps = [False, True, True, False, True]
    assert key(0, steps, [None, 7, 7, None, 8]) == key(0, steps, [None, 31, 31, None, 32])
    assert key(0, steps, [None, 7, 7, None, 8]) == (0, (5, 4), tuple(steps), (None, 1, 1, None, 4))
    assert key(0, steps, [None, 7, 7, None, 8], envs=3) != key(0, steps, [None, 7, 7, None, 8])  # a smaller group
    assert key(0, steps, [None, 7, 8, None, 8]) != key(0, steps, [None, 7, 7, None, 8])  # other slot groups
    assert key(5, steps, [None, 7, 7, None, 8]) != key(0, steps, [None, 7, 7, None, 8])
    assert key(0, [True, *steps[1:]], [6, 7, 7, None, 8]) != key(0, steps, [None, 7, 7, None, 8])


def test_a_graphed_window_step_reads_only_its_window_and_trains_as_the_eager_replay():
    """What a captured window's replay computes, on the CPU (no graphs there): the window step on copies
    of the window's tensors, with none of the student's Python state carried over from the window before
    (a replay runs no Python), into the same output tensors at every replay of a key. Routed so, an update
    moves the weights exactly as the eager replay, and the second update's windows take one key each, the
    same for every env group."""
    eager, env = make_alg(num_envs=8, num_steps=20, gradient_length=10, num_mini_batches=2)
    for _ in range(2):
        collect(eager, env)
        graphed = copy.deepcopy(eager)
        graphed._graphed = ReplayLike(graphed, graphed._window_step)
        losses = []
        for alg in (eager, graphed):
            torch.manual_seed(1)  # the same env groups
            losses.append(alg.update())
        assert losses[0] == losses[1]
        for a, b in zip(eager.student.trainable_parameters(), graphed.student.trainable_parameters()):
            assert torch.equal(a, b)
        assert all(torch.equal(a, b) for a, b in zip(eager.last_hidden_states[0], graphed.last_hidden_states[0]))
    keys = graphed._graphed.keys
    assert len(keys) == 4 and len(set(keys)) == 2 and keys[:2] == keys[2:]  # 2 groups × windows at 0 and 10


def test_a_graphed_rollout_step_reads_only_its_inputs_and_acts_as_the_eager_one():
    """What a captured rollout step's replay computes, on the CPU (no graphs there): the student's and the
    teacher's pass on copies of the observation and recurrent state, with none of the student's Python state
    carried over (a replay runs no Python), into the same output tensors at every replay of a key. Routed so,
    two rollouts store the eager run's actions, labels and states, one key per bound on the fresh worlds (none,
    a render step's, all), the first step (no state yet) eager."""
    runs = []
    for graphed in (False, True):
        alg, _ = make_alg(num_envs=4, num_steps=10, gradient_length=5)
        env = BufferedStudentEnv(4, episode_length=3, max_first_frames=1)
        if graphed:
            alg._graphed_act = ReplayLike(alg, alg._act_step)
        stored = []
        for _ in range(2):
            collect(alg, env)
            storage = alg.storage
            stored.append((storage.actions.clone(), storage.privileged_actions.clone(),
                           [t.clone() for t in alg.student.get_hidden_state()]))
            alg.update()
        runs.append(stored)
    for (actions, labels, state), (graphed_actions, graphed_labels, graphed_state) in zip(*runs):
        assert torch.equal(actions, graphed_actions) and torch.equal(labels, graphed_labels)
        assert all(torch.equal(a, b) for a, b in zip(state, graphed_state))
    keys = alg._graphed_act.keys
    assert len(keys) == 19 and {bound for bound, _ in keys} == {0, 1, 4}  # 20 steps, the first eager


def test_mixed_precision_runs_the_replay_in_bfloat16_and_trains_as_float32_does():
    """use_mixed_precision (rsl-rl's name): the replay's student pass under bfloat16 autocast, the loss, the
    gradients and the weights in float32. Over the same rollout from the same weights (a learning rate of
    0 keeps them, so every window sees the same student) the losses are within 1% of float32's and the last
    window's gradient points the same way (cosine above 0.99)."""
    alg, env = make_alg(num_steps=20, gradient_length=10, learning_rate=0.0)
    collect(alg, env)
    student, storage = alg.student, alg.storage
    start, rollout = alg.last_hidden_states, {k: v.clone() for k, v in storage.observations.items()}
    labels, hints, slots = storage.privileged_actions.clone(), alg._rollout_max_fresh, alg._rollout_frame_slots
    runs = []
    for mixed in (False, True):
        storage.step = storage.num_transitions_per_env  # the same rollout again (update clears the storage)
        for key, value in rollout.items():
            storage.observations[key].copy_(value)
        storage.privileged_actions.copy_(labels)
        alg._rollout_max_fresh, alg._rollout_frame_slots, alg.last_hidden_states = list(hints), list(slots), start
        alg.use_mixed_precision = mixed
        dtypes = []
        hook = student.depth_encoder.backbones["ego"][0].register_forward_hook(
            lambda m, a, o, seen=dtypes: seen.append(o.dtype))
        losses = alg.update()
        hook.remove()
        runs.append((losses, torch.cat([p.grad.flatten() for p in student.trainable_parameters()]), set(dtypes)))
    (full, full_grad, full_dtypes), (mixed, mixed_grad, mixed_dtypes) = runs
    assert full_dtypes == {torch.float32} and mixed_dtypes == {torch.bfloat16}
    assert all(p.dtype == torch.float32 and p.grad.dtype == torch.float32 for p in student.trainable_parameters())
    assert mixed == pytest.approx(full, rel=1e-2) and mixed != full
    assert torch.nn.functional.cosine_similarity(full_grad, mixed_grad, dim=0) > 0.99


class HostReads(TorchFunctionMode):
    """Counts the tensor operations that make a GPU host wait: reads to the host (item, tolist, bool)
    and indices taken from the host (a Python list or bool, copied to the device before the gather)."""

    READS = {"item", "tolist", "__bool__", "__int__", "__float__", "nonzero", "cpu", "numpy"}

    def __init__(self) -> None:
        super().__init__()
        self.count = 0

    def __torch_function__(self, func, types, args=(), kwargs=None):
        name = getattr(func, "__name__", "")
        if name == "__getitem__":
            index = args[1] if isinstance(args[1], tuple) else (args[1],)
            self.count += any(isinstance(i, (list, bool)) for i in index)
        self.count += name in self.READS
        return func(*args, **(kwargs or {}))


def test_the_rollout_and_the_replay_take_nothing_from_the_host():
    """With the env's frame schedule, neither a rollout step nor a window's replay reads a tensor back or
    indexes with host data: on a GPU each would wait for the queued physics and render (issue #44)."""
    alg, _ = make_alg(num_envs=6, num_steps=20, gradient_length=10)
    env = BufferedStudentEnv(6)
    collect(alg, env)
    alg.update()
    reads = HostReads()
    with reads:
        collect(alg, env)
    assert reads.count == 0
    forward_sequence = alg._raw_student.forward_sequence

    def counted(*args, **kwargs):
        with reads:
            return forward_sequence(*args, **kwargs)

    alg._raw_student.forward_sequence = counted
    alg.update()
    assert reads.count == 0
    reads.count = 0
    with reads:  # the control: a frame step's images taken with a host list, as the replay once did
        alg.storage.observations["depth_ego"][[0, 1]]
    assert reads.count == 1


# --- runner ----------------------------------------------------------------------------------------
def test_runner_logs_saves_atomically_and_resumes(tmp_path):
    teacher_path = ppo_checkpoint(tmp_path / "teacher.pt", make_teacher().state_dict())
    run = tmp_path / "run"
    runner = StudentRunner(RandomStudentEnv(), train_cfg(10, 5), str(run), "cpu")
    assert runner.load(teacher_path) is None
    assert runner.current_learning_iteration == 0
    runner.learn(2)
    files = os.listdir(run)
    assert {"model_0.pt", "model_1.pt"} <= set(files) and not [f for f in files if f.endswith(".tmp")]
    assert any(f.startswith("events.out.tfevents") for f in files)

    checkpoint = torch.load(run / "model_1.pt", weights_only=False)
    assert {"student_state_dict", "teacher_state_dict", "optimizer_state_dict", "iter"} <= set(checkpoint)
    resumed = StudentRunner(RandomStudentEnv(), train_cfg(10, 5), None, "cpu")
    resumed.load(str(run / "model_1.pt"))
    assert resumed.current_learning_iteration == 1
    saved, loaded = runner.alg.optimizer.state_dict()["state"], resumed.alg.optimizer.state_dict()["state"]
    assert saved.keys() == loaded.keys() and len(saved) > 0
    assert all(torch.equal(saved[i][k], loaded[i][k]) for i in saved for k in saved[i])
    student_state = runner.alg.student.state_dict()
    assert all(torch.equal(v, resumed.alg.student.state_dict()[k]) for k, v in student_state.items())
    resumed.learn(1)


def test_default_checkpoint_is_under_16_mb(tmp_path):
    runner = StudentRunner(RandomStudentEnv(), train_cfg(10, 5), str(tmp_path), "cpu")
    runner.load(ppo_checkpoint(tmp_path / "teacher.pt", make_teacher().state_dict()))
    runner.learn(1)  # Adam state exists after the first step
    assert len(runner.alg.optimizer.state_dict()["state"]) == len(runner.alg.student.trainable_parameters())
    assert os.path.getsize(tmp_path / "model_0.pt") < 16e6


def test_incompatible_teacher_checkpoint_is_a_clear_error(tmp_path):
    runner = StudentRunner(RandomStudentEnv(), train_cfg(10, 5), None, "cpu")
    other_head = make_teacher(hidden_dims=[256, 128]).state_dict()
    with pytest.raises(ValueError, match="does not fit"):
        runner.load(ppo_checkpoint(tmp_path / "other_head.pt", other_head))
    other_task = make_teacher().state_dict()
    other_task["mlp.0.weight"] = torch.zeros(512, 114)  # EP's 753-d layout: 53 + 32 + 9 + 20 head inputs
    with pytest.raises(ValueError, match="does not fit"):
        runner.load(ppo_checkpoint(tmp_path / "other_task.pt", other_task))
    torch.save({"model": {}}, tmp_path / "junk.pt")
    with pytest.raises(ValueError, match="neither a PPO teacher checkpoint"):
        runner.load(str(tmp_path / "junk.pt"))
    with pytest.raises(ValueError, match="Teacher model parameters not loaded"):
        runner.learn(1)


# --- variants --------------------------------------------------------------------------------------
@pytest.mark.parametrize("cameras, ignored", [("ego", "depth_exo"), ("exo", "depth_ego")])
def test_single_camera_variants_ignore_the_other_camera(cameras, ignored):
    student = make_student(cameras=cameras)
    assert list(student.depth_encoder.backbones) == [cameras]
    gen = torch.Generator().manual_seed(5)
    obs = random_obs(3, gen)
    perturbed = obs.clone()
    perturbed[ignored] = torch.rand(3, *IMAGE, generator=gen) - 0.5
    used = "depth_ego" if cameras == "ego" else "depth_exo"
    changed = obs.clone()
    changed[used] = torch.rand(3, *IMAGE, generator=gen) - 0.5
    actions = []
    for x in (obs, perturbed, changed):
        student.reset()
        actions.append(step(student, x))
    assert torch.equal(actions[0], actions[1])
    assert not torch.allclose(actions[0], actions[2])


def test_remote_flag_is_read_only_by_the_aware_model():
    gen = torch.Generator().manual_seed(6)
    obs = random_obs(3, gen)
    flipped = obs.clone()
    flipped["remote_flag"] = 1.0 - obs["remote_flag"]
    for aware in (True, False):
        student = make_student(use_remote_flag=aware)
        assert student.depth_encoder.fusion[0].in_features == 32 + 32 + 50 + int(aware)
        actions = []
        for x in (obs, flipped):
            student.reset()
            actions.append(step(student, x))
        assert torch.equal(actions[0], actions[1]) != aware
    with pytest.raises(ValueError, match="exo"):
        make_student(cameras="ego", use_remote_flag=True)


def test_missing_observation_group_is_a_clear_error():
    obs = random_obs(2, torch.Generator().manual_seed(0))
    with pytest.raises(ValueError, match="depth_exo"):
        MultiViewStudent(obs, {"student": ["policy", "depth_ego", "depth_fresh"]}, "student", NUM_ACTIONS)


# --- export ----------------------------------------------------------------------------------------
def test_export_matches_the_checkpoint(tmp_path):
    runner = StudentRunner(RandomStudentEnv(), train_cfg(10, 5), str(tmp_path / "run"), "cpu")
    runner.load(ppo_checkpoint(tmp_path / "teacher.pt", make_teacher().state_dict()))
    runner.learn(1)
    loaded = StudentRunner(RandomStudentEnv(), train_cfg(10, 5), None, "cpu")
    loaded.load(str(tmp_path / "run" / "model_0.pt"))
    student = loaded.alg.get_policy().eval()
    metadata = {"action_scale": 0.25, "joint_order": ["FL_hip_joint"]}
    paths = export_student(student, tmp_path / "export", metadata)
    assert set(os.listdir(tmp_path / "export")) == {
        f"student{s}.{e}" for s in ("", "_encoder", "_actor") for e in ("pt", "onnx")
    } | {"student.json"}

    # reference: the training-path student on one world, over three steps with a new frame each
    gen = torch.Generator().manual_seed(7)
    frames = [random_obs(1, gen) for _ in range(3)]
    student.reset()
    expected = []
    for obs in frames:
        action = step(student, obs)
        hidden, frame = student.get_hidden_state()
        expected.append((action, hidden.clone(), frame[:, :32].clone(), frame[:, 32:].clone()))

    policy, encoder, actor = (torch.jit.load(str(paths[k])) for k in ("policy", "encoder", "actor"))
    sessions = {
        k: ort.InferenceSession(str(paths[f"{k}_onnx"]), providers=["CPUExecutionProvider"])
        for k in ("policy", "encoder", "actor")
    }
    h_jit = h_onnx = h_split = h_prev = torch.zeros(1, 1, 512)
    for obs, (action, hidden, depth_latent, yaw) in zip(frames, expected):
        x = obs["policy"]
        proprio, history = x[:, :50], x[:, LAYOUT.history]
        ego, exo, flag = obs["depth_ego"], obs["depth_exo"], obs["remote_flag"]
        with torch.no_grad():
            a_jit, h_jit = policy(proprio, history, ego, exo, flag, h_jit)
            z, y, h_split = encoder(ego, exo, proprio, flag, h_split)
            a_split = actor(proprio, history, z, y)
        for got, want in ((a_jit, action), (h_jit, hidden), (z, depth_latent), (y, yaw), (a_split, action)):
            assert torch.allclose(got, want, atol=1e-5)
        feeds = {"proprio": proprio, "history": history, "ego": ego, "exo": exo, "remote_flag": flag, "hidden": h_onnx}
        a_onnx, h_out = sessions["policy"].run(None, {k: v.numpy() for k, v in feeds.items()})
        np.testing.assert_allclose(a_onnx, action.numpy(), atol=1e-5)
        np.testing.assert_allclose(h_out, hidden.numpy(), atol=1e-5)
        h_onnx = torch.from_numpy(h_out)
        enc_feeds = {"ego": ego, "exo": exo, "proprio": proprio, "remote_flag": flag, "hidden": h_prev}
        z_onnx, y_onnx, _ = sessions["encoder"].run(None, {k: v.numpy() for k, v in enc_feeds.items()})
        np.testing.assert_allclose(z_onnx, depth_latent.numpy(), atol=1e-5)
        np.testing.assert_allclose(y_onnx, yaw.numpy(), atol=1e-5)
        h_prev = hidden
        actor_feeds = {"proprio": proprio, "history": history, "depth_latent": depth_latent, "yaw": yaw}
        (a_actor,) = sessions["actor"].run(None, {k: v.numpy() for k, v in actor_feeds.items()})
        np.testing.assert_allclose(a_actor, action.numpy(), atol=1e-5)

    # a 50 Hz step between frames: the exported actor on the held (z, Δψ̂) is the student's action
    between = random_obs(1, gen, fresh=False)
    x = between["policy"]
    held_action = step(student, between)
    with torch.no_grad():
        assert torch.allclose(actor(x[:, :50], x[:, LAYOUT.history], z, y), held_action, atol=1e-5)

    written = json.loads(paths["metadata"].read_text())
    assert written["action_scale"] == 0.25
    assert written["student"] == {"cameras": ["ego", "exo"], "use_remote_flag": True}
    policy_io = written["modules"]["policy"]
    assert policy_io["inputs"] == {
        "proprio": [1, 50], "history": [1, 500], "ego": [1, 1, 58, 87], "exo": [1, 1, 58, 87],
        "remote_flag": [1, 1], "hidden": [1, 1, 512],
    }
    assert policy_io["outputs"] == {"actions": [1, 12], "hidden_out": [1, 1, 512]}
    encoder_outputs = {"depth_latent": [1, 32], "yaw": [1, 2], "hidden_out": [1, 1, 512]}
    assert written["modules"]["encoder"]["outputs"] == encoder_outputs


def live_graph_tensors(alg: DAgger) -> list[str]:
    """Names of the tensors the algorithm and the student's modules hold that still carry an autograd graph."""
    def walk(name, value, depth=0):
        if isinstance(value, torch.Tensor):
            return [name] if value.grad_fn is not None else []
        if depth < 2 and isinstance(value, (tuple, list)):
            return [n for i, v in enumerate(value) for n in walk(f"{name}[{i}]", v, depth + 1)]
        if depth < 2 and isinstance(value, dict):
            return [n for k, v in value.items() for n in walk(f"{name}.{k}", v, depth + 1)]
        return []
    holders = [("alg", alg)] + [(f"student.{n}" if n else "student", m) for n, m in alg.student.named_modules()]
    return [n for prefix, obj in holders for k, v in vars(obj).items() for n in walk(f"{prefix}.{k}", v)]


def test_an_update_leaves_no_autograd_graph_alive():
    """After each window's step nothing the algorithm or the student keeps refers to that step's autograd graph.
    A graph kept alive keeps the parameters' gradient accumulators of the first, eager window, which belong to
    the stream that window ran on; a CUDA graph's backward then waits on that stream, which a capture refuses
    ("operation would make the legacy stream depend on a capturing blocking stream", as the first capture on
    an H100 failed)."""
    alg, env = make_alg(num_envs=4, num_steps=10, gradient_length=5)
    steps, window_step = [], alg._window_step

    def step_and_look(window):
        out = window_step(window)
        steps.append(live_graph_tensors(alg))
        return out

    alg._window_step = step_and_look
    collect(alg, env)
    alg.update()
    assert steps == [[], []]
