"""Tests of rsl_rl_ext: teacher model, PPOROA, TeacherRunner, export (CPU, real rsl-rl objects).

The environment is a tiny random VecEnv with the 714-d teacher layout: a fixture for the learning
code only, the real env is tested elsewhere.
"""

import copy
import json
import os
from itertools import chain

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch
from tensordict import TensorDict

from rsl_rl_ext.algorithms.storage_size import planned_storage, storage_bytes
from rsl_rl_ext.modules.obs_layout import ObsLayout
from rsl_rl.env import VecEnv
from rsl_rl.utils.logger import Logger
from rsl_rl_ext import PPOROA, ParkourTeacher, TeacherRunner, export_teacher, latent_distance, priv_reg_coef
from rsl_rl_ext.runners.episode_logger import DeviceEpisodeLogger

LAYOUT = ObsLayout()
NUM_ACTIONS = 12


def train_cfg(dagger_update_freq: int = 20, num_steps_per_env: int = 24) -> dict:
    """The default teacher train config (EP values), with knobs to make the tests short."""
    return {
        "num_steps_per_env": num_steps_per_env,
        "save_interval": 2,
        "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "logger": "tensorboard",
        "algorithm": {
            "class_name": "rsl_rl_ext.algorithms.ppo_roa:PPOROA",
            "learning_rate": 2e-4,
            "schedule": "adaptive",
            "desired_kl": 0.01,
            "clip_param": 0.2,
            "use_clipped_value_loss": True,
            "value_loss_coef": 1.0,
            "entropy_coef": 0.01,
            "gamma": 0.99,
            "lam": 0.95,
            "max_grad_norm": 1.0,
            "num_learning_epochs": 5,
            "num_mini_batches": 4,
            "priv_reg_coef_schedule": [0.0, 0.1, 2000, 3000],
            "estimator_learning_rate": 1e-4,
            "adaptation_learning_rate": 2e-4,
            "dagger_update_freq": dagger_update_freq,
        },
        "actor": {
            "class_name": "rsl_rl_ext.modules.teacher:ParkourTeacher",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            "distribution_cfg": {"class_name": "rsl_rl.modules:GaussianDistribution", "init_std": 1.0},
            "use_history_latent": False,
        },
        "critic": {
            "class_name": "rsl_rl.models:MLPModel",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            "obs_normalization": False,
        },
    }


class RandomParkourEnv(VecEnv):
    """Random observations of the teacher layout, fixed-length episodes, reward −mean(a²)."""

    def __init__(self, num_envs: int = 8, episode_length: int = 10) -> None:
        self.num_envs = num_envs
        self.num_actions = NUM_ACTIONS
        self.max_episode_length = episode_length
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long)
        self.device = "cpu"
        self.cfg = {}
        self.probe = None  # optional callable run at every step (to observe the learner)
        self.probed = []
        self._gen = torch.Generator().manual_seed(0)
        self._obs = self._sample()

    def _sample(self) -> torch.Tensor:
        return torch.randn(self.num_envs, LAYOUT.num_obs, generator=self._gen)

    def get_observations(self) -> TensorDict:
        return TensorDict({"policy": self._obs}, batch_size=[self.num_envs])

    def step(self, actions: torch.Tensor):
        if self.probe is not None:
            self.probed.append(self.probe())
        self.episode_length_buf += 1
        dones = self.episode_length_buf >= self.max_episode_length
        self.episode_length_buf[dones] = 0
        self._obs = self._sample()
        rewards = -actions.pow(2).mean(dim=-1)
        extras = {"time_outs": dones.clone(), "log": {"/probe/reward": rewards.mean()}}
        return self.get_observations(), rewards, dones.long(), extras


def make_actor(num_envs: int = 6, **kwargs) -> ParkourTeacher:
    obs = TensorDict({"policy": torch.randn(num_envs, LAYOUT.num_obs)}, batch_size=[num_envs])
    return ParkourTeacher(obs, {"actor": ["policy"]}, "actor", NUM_ACTIONS, **kwargs)


def make_alg(dagger_update_freq: int = 20, num_steps: int = 8) -> tuple[PPOROA, RandomParkourEnv]:
    env = RandomParkourEnv()
    cfg = train_cfg(dagger_update_freq, num_steps)
    cfg["multi_gpu"] = None
    return PPOROA.construct_algorithm(env.get_observations(), env, cfg, "cpu"), env


def fill_storage(alg: PPOROA, env: RandomParkourEnv) -> None:
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(alg.storage.num_transitions_per_env):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)


# --- model -----------------------------------------------------------------------------------------
def test_subnetwork_and_output_shapes():
    actor = make_actor()
    b = 5
    scan = actor.scan_encoder(torch.randn(b, LAYOUT.n_scan) * 10)
    assert scan.shape == (b, 32) and isinstance(actor.scan_encoder[-1], torch.nn.Tanh)
    assert scan.abs().max() <= 1.0
    assert actor.priv_encoder(torch.randn(b, LAYOUT.n_priv_latent)).shape == (b, 20)
    assert isinstance(actor.priv_encoder[-1], torch.nn.ELU)
    history = torch.randn(b, LAYOUT.history_len * LAYOUT.n_proprio)
    frames = actor.history_encoder.embed(history.unflatten(-1, (10, 50)))
    assert frames.shape == (b, 10, 30)
    assert actor.history_encoder.temporal(frames.transpose(1, 2)).shape == (b, 10, 3)
    assert actor.history_encoder(history).shape == (b, 20)
    assert actor.estimator(torch.randn(b, LAYOUT.n_proprio)).shape == (b, 3)
    assert actor.mlp[0].in_features == 50 + 32 + 3 + 20
    assert [m.out_features for m in actor.mlp if isinstance(m, torch.nn.Linear)] == [512, 256, 128, 12]

    obs = TensorDict({"policy": torch.randn(b, LAYOUT.num_obs)}, batch_size=[b])
    assert actor(obs).shape == (b, NUM_ACTIONS)
    assert actor(obs, stochastic_output=True).shape == (b, NUM_ACTIONS)
    assert torch.allclose(actor.output_std, torch.ones(NUM_ACTIONS))  # init_std 1.0
    for source in (False, True):
        actor.use_history_latent = source
        assert actor.get_latent(obs).shape == (b, 105)


def test_the_flat_observation_of_one_group_is_that_group_uncopied():
    """observation(obs): the policy group itself where it is the only one (a minibatch's 70 MB not copied)."""
    actor = make_actor()
    policy = torch.randn(4, LAYOUT.num_obs)
    assert actor.observation(TensorDict({"policy": policy}, batch_size=[4])) is policy
    assert actor.observation(policy) is policy


def test_wrong_observation_size_is_rejected():
    obs = TensorDict({"policy": torch.randn(3, 700)}, batch_size=[3])
    with pytest.raises(ValueError):
        ParkourTeacher(obs, {"actor": ["policy"]}, "actor", NUM_ACTIONS)


@pytest.mark.parametrize("history_source", [False, True])
def test_action_ignores_true_velocity(history_source):
    actor = make_actor(use_history_latent=history_source)
    obs = torch.randn(7, LAYOUT.num_obs)
    perturbed = obs.clone()
    perturbed[:, LAYOUT.priv_explicit] += 5.0 * torch.randn(7, LAYOUT.n_priv_explicit)
    assert torch.equal(actor(TensorDict({"policy": obs}, [7])), actor(TensorDict({"policy": perturbed}, [7])))


def test_history_source_ignores_priv_latent():
    actor = make_actor()
    obs = torch.randn(7, LAYOUT.num_obs)
    perturbed = obs.clone()
    perturbed[:, LAYOUT.priv_latent] += 5.0 * torch.randn(7, LAYOUT.n_priv_latent)
    td, td_perturbed = TensorDict({"policy": obs}, [7]), TensorDict({"policy": perturbed}, [7])
    assert not torch.allclose(actor(td), actor(td_perturbed))  # the privileged source does read it
    actor.use_history_latent = True
    assert torch.equal(actor(td), actor(td_perturbed))


def test_act_inference_matches_history_source_forward():
    actor = make_actor(use_history_latent=True)
    obs = torch.randn(4, LAYOUT.num_obs)
    expected = actor(TensorDict({"policy": obs}, [4]))
    deployed = actor.act_inference(obs[:, LAYOUT.proprio], obs[:, LAYOUT.history], obs[:, LAYOUT.scan])
    assert torch.allclose(deployed, expected, atol=1e-6)


def test_rl_parameters_exclude_regressed_networks():
    actor = make_actor()
    rl = {id(p) for p in actor.rl_parameters()}
    assert not rl & {id(p) for p in actor.estimator.parameters()}
    assert not rl & {id(p) for p in actor.history_encoder.parameters()}
    assert {id(p) for p in actor.priv_encoder.parameters()} <= rl
    assert {id(p) for p in actor.scan_encoder.parameters()} <= rl
    assert id(actor.distribution.std_param) in rl


# --- algorithm -------------------------------------------------------------------------------------
def test_priv_reg_coef_schedule():
    schedule = (0.0, 0.1, 2000, 3000)  # ramp 0 → 0.1 over counters 2000 … 5000
    assert priv_reg_coef(0, schedule) == 0.0
    assert priv_reg_coef(2000, schedule) == 0.0
    assert priv_reg_coef(2500, schedule) == pytest.approx(0.1 * 500 / 3000)
    assert priv_reg_coef(3000, schedule) == pytest.approx(0.1 / 3)
    assert priv_reg_coef(5000, schedule) == pytest.approx(0.1)
    assert priv_reg_coef(9000, schedule) == pytest.approx(0.1)


def test_latent_distance_on_hand_built_batch():
    target = torch.tensor([[3.0, 4.0], [1.0, 1.0]])
    prediction = torch.tensor([[0.0, 0.0], [1.0, 2.0]])
    assert latent_distance(target, prediction).item() == pytest.approx((5.0 + 1.0) / 2)


def test_priv_reg_loss_is_the_formula_and_only_trains_the_priv_encoder():
    alg, _ = make_alg()
    actor = alg.actor
    obs = torch.randn(9, LAYOUT.num_obs)
    z_priv = actor.priv_encoder(obs[:, LAYOUT.priv_latent])
    z_hist = actor.history_encoder(obs[:, LAYOUT.history])
    expected = torch.sqrt(((z_priv - z_hist) ** 2).sum(dim=1)).mean()
    loss = alg.priv_reg_loss(obs)
    assert loss.item() == pytest.approx(expected.item(), rel=1e-6)
    actor.zero_grad(set_to_none=True)
    loss.backward()
    assert all(p.grad is None for p in actor.history_encoder.parameters())
    assert all(p.grad is not None for p in actor.priv_encoder.parameters())


def test_adaptation_update_lowers_latent_gap():
    alg, env = make_alg()
    fill_storage(alg, env)
    obs = alg.storage.observations["policy"].flatten(0, 1)
    priv_before = [p.clone() for p in alg.actor.priv_encoder.parameters()]

    def gap() -> float:
        with torch.no_grad():
            return latent_distance(alg.actor.privileged_latent(obs), alg.actor.history_latent(obs)).item()

    before = gap()
    losses = [alg.update_adaptation() for _ in range(5)]
    assert gap() < before
    assert losses[-1] < losses[0]
    assert all(torch.equal(a, b) for a, b in zip(priv_before, alg.actor.priv_encoder.parameters()))


def test_full_update_with_rsl_rl_storage():
    alg, env = make_alg(dagger_update_freq=2)
    estimator_before = [p.clone() for p in alg.actor.estimator.parameters()]
    head_before = [p.clone() for p in alg.actor.mlp.parameters()]
    expected = {"value", "surrogate", "entropy", "estimator", "priv_reg", "priv_reg_coef"}

    assert alg.iteration == 0 and alg.actor.use_history_latent  # iteration 0 is a history iteration
    fill_storage(alg, env)
    losses = alg.update()
    assert set(losses) == expected | {"adaptation"}
    assert all(np.isfinite(v) for v in losses.values())
    assert losses["priv_reg_coef"] == 0.0
    assert alg.iteration == 1 and not alg.actor.use_history_latent

    fill_storage(alg, env)
    losses = alg.update()
    assert set(losses) == expected
    assert alg.iteration == 2 and alg.actor.use_history_latent
    assert any(not torch.equal(a, b) for a, b in zip(estimator_before, alg.actor.estimator.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(head_before, alg.actor.mlp.parameters()))


@pytest.mark.parametrize("kl_ratio, factor", [(3.0, 1 / 1.5), (0.25, 1.5), (1.0, 1.0), (0.0, 1.0)])
def test_adaptive_learning_rate_rule_on_device(kl_ratio, factor):
    """rsl-rl's rule (÷1.5 above 2·KL*, ×1.5 in (0, KL*/2)) applied to the tensor the optimiser reads."""
    alg, env = make_alg()
    alg.learning_rate = 1e-3
    alg.actor(env.get_observations(), stochastic_output=True)
    alg.actor.get_kl_divergence = lambda old, new: torch.full((4,), kl_ratio * alg.desired_kl)
    alg._adapt_learning_rate(alg.actor.output_distribution_params)
    assert alg.learning_rate == pytest.approx(1e-3 * factor, rel=1e-6)
    assert all(group["lr"] is alg._lr for group in alg.optimizer.param_groups)


def test_learning_rate_stays_shared_after_load():
    alg, _ = make_alg()
    alg.learning_rate = 3e-4
    saved = alg.save()
    other, _ = make_alg()
    other.load(saved, None, strict=True)
    assert other.learning_rate == pytest.approx(3e-4)
    assert all(group["lr"] is other._lr for group in other.optimizer.param_groups)


def test_minibatch_update_reads_beta_from_the_device_and_leaves_the_storage_unchanged():
    """The update is replayed on a GPU (``cuda_graph``), each replay gathering its rows from the rollout
    storage, so it must not write the storage (here with per-minibatch advantage normalisation) and must
    take β from a tensor. On the CPU it runs eagerly."""
    alg, env = make_alg()
    assert alg._graphed is None and not alg.cuda_graph
    alg.normalize_advantage_per_mini_batch = True
    fill_storage(alg, env)
    st = alg.storage

    def stored():
        return (st.observations["policy"], st.actions, st.values, st.advantages, st.returns, st.actions_log_prob,
                *st.distribution_params)

    before = [t.clone() for t in stored()]
    alg._advantages = st.advantages.clone()  # what update() keeps
    alg._update_stored_minibatch(next(alg._minibatch_indices()))
    for after, saved in zip(stored(), before):
        assert torch.equal(after, saved)
    alg.set_iteration(3500)
    alg.update()  # on the rollout already stored
    assert float(alg._coef) == pytest.approx(priv_reg_coef(3500, alg.priv_reg_coef_schedule))


def test_the_update_learns_rsl_rls_minibatches():
    """The rows of each minibatch are gathered inside the update (inside its graph on a GPU): on the CPU
    the update equals, to the bit, one over rsl-rl's mini_batch_generator with the same random state."""
    alg, env = make_alg()
    alg.set_iteration(1)  # no adaptation update (it draws its own minibatches)
    fill_storage(alg, env)
    saved, rng = copy.deepcopy(alg.save()), torch.get_rng_state()
    before = [p.detach().clone() for p in chain(alg.actor.parameters(), alg.critic.parameters())]
    alg.update()
    gathered = [p.detach().clone() for p in chain(alg.actor.parameters(), alg.critic.parameters())]
    alg.load(saved, None, strict=True)
    torch.set_rng_state(rng)
    for batch in alg.storage.mini_batch_generator(alg.num_mini_batches, alg.num_learning_epochs):
        alg._update_minibatch(batch)
    reference = list(chain(alg.actor.parameters(), alg.critic.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(gathered, reference))
    assert any(not torch.equal(a, b) for a, b in zip(gathered, before))


def test_nan_in_the_rollout_stops_the_update_with_its_name():
    alg, env = make_alg()
    fill_storage(alg, env)
    alg.storage.observations["policy"][3, 1, 5] = float("nan")
    with pytest.raises(ValueError, match="observation group 'policy'"):
        alg.update()


def test_device_logger_keeps_rsl_rl_episode_statistics():
    """The same last-100 finished episodes as rsl-rl's Logger, also when more finish in one step."""
    n = 300
    kwargs = dict(log_dir=None, cfg=train_cfg(), env_cfg={}, num_envs=n, is_distributed=False,
                  gpu_world_size=1, gpu_global_rank=0, device="cpu")
    ours, reference = DeviceEpisodeLogger(**kwargs), Logger(**kwargs)
    ours.writer = reference.writer = "writing"  # both book episodes only while a writer exists
    gen = torch.Generator().manual_seed(0)
    for step in range(40):
        rewards = torch.randn(n, generator=gen)
        dones = (torch.rand(n, generator=gen) < (0.9 if step == 7 else 0.05)).long()
        ours.process_env_step(rewards, dones, {})
        reference.process_env_step(rewards, dones, {})
        kept = min(int(ours._finished), ours.capacity)
        assert sorted(ours._returns[:kept].tolist()) == pytest.approx(sorted(reference.rewbuffer))
        assert sorted(ours._lengths[:kept].tolist()) == sorted(reference.lenbuffer)
    assert int(ours._finished) > 2 * ours.capacity


class RecordingWriter:
    """Stands in for TensorBoard's SummaryWriter: the last value logged under each tag."""

    def __init__(self) -> None:
        self.scalars = {}

    def add_scalar(self, tag, value, step) -> None:
        self.scalars[tag] = float(value)


def test_device_logger_logs_rsl_rl_episode_extras_means():
    """Each episode extra logged as rsl-rl's Logger logs it (the mean over every value the steps gave,
    scalars, 0-d and 1-d tensors, keys some steps lack), the other scalars alike, the device kept."""
    n = 8
    kwargs = dict(log_dir=None, cfg=train_cfg(), env_cfg={}, num_envs=n, is_distributed=False,
                  gpu_world_size=1, gpu_global_rank=0, device="cpu")
    ours, reference = DeviceEpisodeLogger(**kwargs), Logger(**kwargs)
    gen = torch.Generator().manual_seed(1)
    for logger in (ours, reference):
        logger.writer = RecordingWriter()
    for step in range(6):
        rewards, dones = torch.randn(n, generator=gen), (torch.rand(n, generator=gen) < 0.3).long()
        episode = {"rew_torques": torch.randn((), generator=gen), "terrain_level": torch.rand(3, generator=gen),
                   "goals_reached": 0.25 * step}
        if step % 2:
            episode["Sim/diverged_worlds_reset"] = torch.tensor(float(step))
        for logger in (ours, reference):
            logger.process_env_step(rewards, dones, {"episode": dict(episode)})
    for logger in (ours, reference):
        logger.log(it=0, start_it=0, total_it=1, collect_time=1.0, learn_time=0.5, loss_dict={"value": 0.5},
                   learning_rate=1e-3, action_std=torch.ones(12), rnd_weight=None)
    assert ours.writer.scalars == reference.writer.scalars
    assert {"Episode/terrain_level", "Sim/diverged_worlds_reset"} <= set(ours.writer.scalars)
    assert ours.device == "cpu" and not ours.ep_extras


def test_roa_coefficient_follows_iteration():
    alg, _ = make_alg()
    alg.set_iteration(3500)
    assert alg.priv_reg_coef() == pytest.approx(0.05)


# --- runner ----------------------------------------------------------------------------------------
def test_runner_schedule_logging_save_and_resume(tmp_path):
    env = RandomParkourEnv()
    runner = TeacherRunner(env, train_cfg(dagger_update_freq=2, num_steps_per_env=4), str(tmp_path), "cpu")
    env.probe = lambda: runner.alg.actor.use_history_latent
    runner.learn(4)
    # iterations 0 and 2 roll out with z_hist, 1 and 3 with z_priv (4 steps each)
    assert env.probed == [True] * 4 + [False] * 4 + [True] * 4 + [False] * 4
    assert not runner.alg.actor.use_history_latent
    assert any(name.startswith("events.out.tfevents") for name in os.listdir(tmp_path))
    assert not [n for n in os.listdir(tmp_path) if n.endswith(".tmp")]
    # the save_interval (2) multiples and the latest stay (no latest_save_interval_s: written every iteration)
    assert sorted(n for n in os.listdir(tmp_path) if n.endswith(".pt")) == ["model_0.pt", "model_2.pt", "model_3.pt"]
    # the storage as sized before allocating: PPO's, with the action distribution rsl-rl adds at the first step
    assert storage_bytes(planned_storage(env, runner.cfg)) == storage_bytes(runner.alg.storage)
    assert isinstance(runner.logger, DeviceEpisodeLogger)
    assert len(runner.logger.rewbuffer) == env.num_envs  # episodes of 10 steps ended at step 10 of 16

    checkpoint = torch.load(tmp_path / "model_3.pt", weights_only=False)
    assert {
        "actor_state_dict",
        "critic_state_dict",
        "optimizer_state_dict",
        "estimator_optimizer_state_dict",
        "adaptation_optimizer_state_dict",
        "iter",
        "infos",
    } <= set(checkpoint)

    resumed = TeacherRunner(RandomParkourEnv(), train_cfg(2, 4), None, "cpu")
    resumed.load(str(tmp_path / "model_3.pt"))
    assert resumed.current_learning_iteration == 3
    for name in ("optimizer", "estimator_optimizer", "adaptation_optimizer"):
        saved = getattr(runner.alg, name).state_dict()["state"]
        loaded = getattr(resumed.alg, name).state_dict()["state"]
        assert saved.keys() == loaded.keys() and len(saved) > 0
        for key in saved:
            assert all(torch.equal(saved[key][k], loaded[key][k]) for k in saved[key])
    resumed.learn(1)  # resumes at iteration 3 (rsl-rl redoes the saved index): a z_priv iteration
    assert resumed.alg.iteration == 4


# --- export ----------------------------------------------------------------------------------------
def test_export_matches_act_inference(tmp_path):
    actor = make_actor()
    metadata = {"joint_order": ["FL_hip_joint"], "action_scale": 0.25, "clip_actions": 4.8}
    paths = export_teacher(actor, tmp_path, metadata)
    assert set(os.listdir(tmp_path)) == {"teacher.pt", "teacher.onnx", "teacher.json"}

    gen = torch.Generator().manual_seed(1)
    proprio, history, scandots = (torch.randn(1, n, generator=gen) for n in (50, 500, 132))
    with torch.no_grad():
        expected = actor.act_inference(proprio, history, scandots)
    assert expected.shape == (1, NUM_ACTIONS)

    scripted = torch.jit.load(str(paths["jit"]))
    assert torch.allclose(scripted(proprio, history, scandots), expected, atol=1e-5)

    graph = onnx.load(str(paths["onnx"])).graph
    assert [i.name for i in graph.input] == ["proprio", "history", "scandots"]
    assert [o.name for o in graph.output] == ["actions"]
    session = ort.InferenceSession(str(paths["onnx"]), providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["proprio", "history", "scandots"]
    feeds = {"proprio": proprio.numpy(), "history": history.numpy(), "scandots": scandots.numpy()}
    (actions,) = session.run(None, feeds)
    np.testing.assert_allclose(actions, expected.numpy(), atol=1e-5)

    written = json.loads(paths["metadata"].read_text())
    assert written["action_scale"] == 0.25 and written["joint_order"] == ["FL_hip_joint"]
    assert written["inputs"] == {"proprio": [1, 50], "history": [1, 500], "scandots": [1, 132]}
    assert written["outputs"] == {"actions": [1, 12]}


def test_runner_jit_export_uses_deployable_policy(tmp_path):
    env = RandomParkourEnv()
    runner = TeacherRunner(env, train_cfg(num_steps_per_env=4), None, "cpu")
    runner.export_policy_to_jit(str(tmp_path))
    scripted = torch.jit.load(str(tmp_path / "policy.pt"))
    inputs = [torch.randn(2, n) for n in (50, 500, 132)]
    with torch.no_grad():
        assert torch.allclose(scripted(*inputs), runner.alg.actor.act_inference(*inputs), atol=1e-5)


def test_sync_free_gaussian_samples_the_distributions_law():
    from rsl_rl_ext.modules.distribution import SyncFreeGaussianDistribution

    dist = SyncFreeGaussianDistribution(3, init_std=0.5)
    mean = torch.tensor([-1.0, 0.0, 2.0]).expand(200_000, 3)
    dist.update(mean)
    torch.manual_seed(0)
    x = dist.sample()
    torch.testing.assert_close(x.mean(0), mean[0], atol=0.01, rtol=0)  # 5 standard errors
    torch.testing.assert_close(x.std(0), torch.full((3,), 0.5), atol=0.005, rtol=0)
    torch.testing.assert_close(dist.log_prob(x), torch.distributions.Normal(mean, 0.5).log_prob(x).sum(-1))
    assert isinstance(make_actor().distribution, SyncFreeGaussianDistribution)  # the teacher's default


def test_a_state_dict_that_does_not_fit_is_one_line():
    """torch lists every mismatch on a line of its own; a script's error keeps the head, the first three,
    each cut short, and the count of the rest."""
    from rsl_rl_ext.runners.load_errors import ITEM_CHARS, state_dict_mismatch

    model = torch.nn.Sequential(*(torch.nn.Linear(4, 4) for _ in range(4)))
    saved = {k: torch.zeros(5, *v.shape[1:]) for k, v in model.state_dict().items()}
    saved["x" * 400] = torch.zeros(1)
    with pytest.raises(RuntimeError) as err:
        model.load_state_dict(saved)
    line = state_dict_mismatch(err.value)
    assert "\n" not in line and line.startswith("Error(s) in loading state_dict for Sequential:")
    assert "size mismatch for" in line and line.endswith("; and 6 more")
    assert len(line) < 60 + 3 * (ITEM_CHARS + 2) + 20
