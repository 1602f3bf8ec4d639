"""The vectorised Go2 parkour env (rsl-rl VecEnv) on MuJoCo Warp.

Every env-side quantity is a torch tensor on the sim device. Resets are masked writes, so the
step path has no per-env Python loop, no `nonzero()` and no host round trip.
"""

import math
from dataclasses import dataclass

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

import terrain as terrain_pkg
from legged_gym.envs.base import parkour
from rsl_rl_ext.modules.obs_layout import ObsLayout
from legged_gym.envs.base.rewards import RewardState, check_scales, total_reward
from legged_gym.sensors.scandots import SCAN_CLIP, SCAN_HEIGHT_OFFSET, ScandotSensor
from legged_gym.sim.scene import JOINTS, Go2Scene
from legged_gym.utils.config import class_to_dict
from legged_gym.utils.math import euler_xyz_from_quat, quat_rotate_inverse
from legged_gym.utils.step_graph import GraphedStep


@dataclass(frozen=True)
class StepInfo:
    """What one step did to each env, published as `extras["step"]` for evaluation and play. The
    env resets finished envs inside `step()`; these values are the step's own, kept across that
    reset (the env's state after `step()` already belongs to the next episode)."""

    fell: torch.Tensor  # (N,) bool: the episode ended in a fall this step
    diverged: torch.Tensor  # (N,) bool: reset because the simulation diverged (no one's failure)
    goal_index: torch.Tensor  # (N,) long: goals reached by the end of this step
    feet_on_edge: torch.Tensor  # (N,) long: feet in contact on an edge cell (our MEV)
    feet_on_reference_edge: torch.Tensor  # (N,) long: ... on the released code's x-edge cells (its MEV)


# The proprioceptive observation, term by term (name, size), as `_proprio` concatenates it; exported in
# the policy metadata, which a deploy runtime builds the vector from (legged_gym/deploy/).
PROPRIO_TERMS = (("ang_vel", 3), ("roll", 1), ("pitch", 1), ("delta_yaw", 1), ("delta_next_yaw", 1), ("command", 1),
                 ("not_flat", 1), ("flat", 1), ("dof_pos", 12), ("dof_vel", 12), ("last_action", 12), ("contact", 4))
CONTACT_FORCE_N = 2.0  # a foot touches above this contact force (the baseline's filter)
FALL_ANGLE = 1.5  # rad of roll or pitch: a fall
FALL_HEIGHT = -0.25  # m: a base below this has fallen into a gap
# The post-physics phases sim.compile_env_step hands to torch.compile: those that draw no random numbers
# (dynamo cannot trace a torch.Generator's draws, so the reset and the command sampling stay eager).
COMPILED_PHASES = ("_refresh_state", "_update_contacts", "_update_goals", "_check_termination", "_compute_reward",
                   "_compute_observations")


class LeggedRobot(VecEnv):
    KIND = "teacher"  # the `env.kind` of the configs this env class runs

    def __init__(self, cfg, device: str = "cpu"):
        if cfg.env.kind != self.KIND:
            raise ValueError(f"{type(self).__name__} runs {self.KIND} tasks; this config's env.kind is "
                             f"{cfg.env.kind!r}")
        check_scales(class_to_dict(cfg.rewards.scales))  # before anything is built
        self.cfg = cfg
        self.device = torch.device(device)
        self.num_envs = cfg.env.num_envs
        self.num_actions = cfg.env.num_actions
        self.dt = cfg.sim.dt * cfg.sim.decimation
        self.max_episode_length = int(math.ceil(cfg.env.episode_length_s / self.dt))

        self.terrain = terrain_pkg.build_terrain(terrain_pkg.task_terrain_cfg(cfg.terrain, cfg.seed))
        cfg.domain_rand.check()  # the protocol or the command line may have set a field after construction
        self.scene = Go2Scene(self.terrain, self.num_envs, device, cfg.sim, cfg.domain_rand, seed=cfg.seed)
        self.sim = self.scene.sim
        self.gen = self.scene.generator
        self._set_nominal_gains()
        self.scandots = ScandotSensor(cfg.scandots, self.scene.heights, self.scene.origin_xy,
                                      self.scene.horizontal_scale)
        self.layout = ObsLayout(n_scan=self.scandots.num_points, history_len=cfg.env.history_len)
        self._init_buffers()
        self._init_sensors()
        if cfg.sim.compile_env_step:
            for name in COMPILED_PHASES:  # instance attributes: the methods stay the eager reference
                setattr(self, name, torch.compile(getattr(self, name)))
        self._post_physics = self._post_physics_step
        if self.device.type == "cuda" and cfg.sim.graph_env_step:
            self._post_physics = GraphedStep(self._post_physics_step, self.state_holders, self.device, [self.gen],
                                             homed_warmup=cfg.sim.compile_env_step)
        self.reset()

    def state_holders(self) -> list:
        """The objects and dicts whose tensors the post-physics step reads or rebinds (see
        legged_gym/utils/step_graph.py): a subclass adds its sensors'."""
        scene = self.scene
        return [self, self.last_episode, self.sim, scene, scene.randomizer, scene.layout, self.scandots]

    # ---- setup -------------------------------------------------------------------------------
    def _set_nominal_gains(self):
        """Write the config's Kp/Kd as the actuators' nominal gains (before motor randomisation)."""
        r = self.scene.randomizer
        r.nominal_kp[:] = self.cfg.control.stiffness
        r.nominal_kd[:] = self.cfg.control.damping
        r.apply()

    def _init_buffers(self):
        n, dev = self.num_envs, self.device
        z = lambda *shape, dtype=torch.float32: torch.zeros(*shape, device=dev, dtype=dtype)  # noqa: E731
        self.default_dof_pos = torch.tensor([self.cfg.init_state.default_joint_angles[j] for j in JOINTS], device=dev)
        self.hip_ids = torch.tensor([0, 3, 6, 9], device=dev)
        tiles_shape = self.terrain.tile_types.shape
        self.num_levels = tiles_shape[0]
        self.level, self.column = parkour.assign_tiles(n, tiles_shape, self.cfg.terrain, self.gen, dev)
        self.episode_length_buf = z(n, dtype=torch.long)
        self.common_step_counter = 0
        self.reset_buf = z(n, dtype=torch.bool)
        self.time_out_buf = z(n, dtype=torch.bool)
        self.commands = z(n)
        self.goal_idx = z(n, dtype=torch.long)
        self.reach_timer = z(n, dtype=torch.long)
        self.actions = z(n, self.num_actions)
        self.last_actions = z(n, self.num_actions)
        self.action_history = z(n, 2, self.num_actions)
        self.last_dof_vel = z(n, 12)
        self.last_torques = z(n, 12)
        self.last_contact = z(n, 4, dtype=torch.bool)
        self.obs_history = z(n, self.layout.history_len, self.layout.n_proprio)
        self.obs_buf = z(n, self.layout.num_obs)
        self.rew_buf = z(n)
        self.bad_world_count = z((), dtype=torch.long)
        scales = class_to_dict(self.cfg.rewards.scales)
        self.reward_scales = {k: w for k, w in scales.items() if w != 0}
        names = list(self.reward_scales)
        # Per-term sums as one (N, T) matrix (one op per step, not one per term); the logged dict
        # holds views of its columns, so in-place updates reach the logger.
        self.episode_sums = z(n, len(names))
        self.last_episode_rewards = z(n, len(names))
        self.last_episode = {f"rew_{k}": self.last_episode_rewards[:, i] for i, k in enumerate(names)}
        self.last_episode.update(goals_reached=z(n), terrain_level=z(n))
        self.last_episode["Sim/diverged_worlds_reset"] = self.bad_world_count  # read at the log interval only
        self.push_interval = int(math.ceil(self.cfg.domain_rand.push_interval_s / self.dt))
        self.command_interval = int(math.ceil(self.cfg.commands.resampling_time / self.dt))
        self.goal_delay_steps = int(round(self.cfg.env.reach_goal_delay / self.dt))
        self._spawn_offset = torch.tensor([0.0, 0.0, self.cfg.init_state.base_height], device=dev)

    def _init_sensors(self):
        """Hook for sensors beyond the scandots (the student's cameras), built before the first reset."""

    def _update_sensors(self):
        """Hook run after each step's observations, outside the graphed post-physics step: for
        sensors with host-side schedules (the student's 10 Hz frames and their latency)."""

    # ---- VecEnv ------------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        """A copy: the graphed step overwrites `obs_buf` in place, and rsl-rl stores the observation an
        action was taken on only after the next step. (Rewards and flags are read at once, not copied.)"""
        return TensorDict({"policy": self.obs_buf.clone()}, batch_size=[self.num_envs], device=self.device)

    def reset(self):
        self._reset(torch.ones(self.num_envs, dtype=torch.bool, device=self.device), initial=True)
        self.commands = self._sample_commands()
        self._refresh_state()
        self._update_contacts()
        self._compute_observations()
        self._update_sensors()
        return self.get_observations()

    def step(self, actions: torch.Tensor):
        self._apply_actions(actions)
        self.sim.step()
        self.common_step_counter += 1
        self._post_physics(self._push_due())
        self._update_sensors()
        # A copy of the dict: rsl-rl's logger rebinds its 0-d entries (unsqueeze) at log time.
        extras = {"time_outs": self.time_out_buf, "episode": {**self.last_episode},
                  "step": StepInfo(self.fell_buf, self.diverged_buf, self.goal_idx_at_step, self.feet_on_edge_count,
                                   self.feet_on_reference_edge_count)}
        return self.get_observations(), self.rew_buf, self.reset_buf.long(), extras

    def _apply_actions(self, actions: torch.Tensor):
        """Clip, delay (the action history) and write the joint targets q0 + scale·a."""
        clip = self.cfg.control.clip_actions
        self.actions = torch.clamp(actions, -clip, clip)
        self.action_history = torch.cat([self.action_history[:, 1:], self.actions.unsqueeze(1)], dim=1)
        applied = self.action_history[:, -1 - self.action_delay()]
        self.sim.ctrl.copy_(self.default_dof_pos + self.cfg.control.action_scale * applied)

    def _push_due(self) -> bool:
        return self.cfg.domain_rand.push_robots and self.common_step_counter % self.push_interval == 0

    def action_delay(self) -> int:
        """Control steps between a policy action and its use: the configured delay, or 1 once the
        run has made `delay_switch_env_steps` steps per env (the baseline's teacher schedule)."""
        c = self.cfg.control
        switch = c.delay_switch_env_steps
        return 1 if switch is not None and self.common_step_counter >= switch else c.action_delay

    # ---- step internals ----------------------------------------------------------------------
    def _post_physics_step(self, push: bool):
        """Everything after the physics: pure tensor work whose Python branches depend on `push`
        alone, so that on a GPU it can be replayed as a CUDA graph (legged_gym/utils/step_graph.py)."""
        self.episode_length_buf += 1
        self._refresh_state()
        self._update_contacts()
        self._update_goals()
        bad = self.sim.unhealthy_worlds()
        self._check_termination(bad)
        self._compute_reward(bad)
        self.goal_idx_at_step = self.goal_idx.clone()  # what this step reached, kept across the reset
        self.last_actions = self.actions.clone()
        self.last_dof_vel = self.dof_vel.clone()
        self.last_torques = self.torques.clone()
        self._reset(self.reset_buf)
        # A reset world's contacts are those of its last step until the next physics step: drop them.
        self.contact_filt = self.contact_filt & ~self.reset_buf.unsqueeze(1)
        if push:
            self.sim.qvel[:, 0:2] = self.scene.randomizer.pushed_velocity(self.sim.qvel[:, 0:2])
        resample = (self.episode_length_buf % self.command_interval) == 0  # also every env just reset
        self.commands = torch.where(resample, self._sample_commands(), self.commands)
        self._refresh_state()
        self._compute_observations()

    def _refresh_state(self):
        sim, scene = self.sim, self.scene
        self.base_pos = sim.qpos[:, 0:3]
        self.base_quat = sim.qpos[:, 3:7]
        self.base_lin_vel_world = sim.qvel[:, 0:3]
        self.base_lin_vel = quat_rotate_inverse(self.base_quat, self.base_lin_vel_world)
        self.base_ang_vel = sim.qvel[:, 3:6]  # MuJoCo's free-joint angular velocity is in the body frame
        self.roll, self.pitch, self.yaw = euler_xyz_from_quat(self.base_quat)
        self.dof_pos = sim.qpos[:, scene.joint_qpos]
        self.dof_vel = sim.qvel[:, scene.joint_dof]
        self.torques = sim.actuator_force
        self.foot_force = sim.body_contact_force[:, scene.foot_bodies]
        self.foot_pos = sim.xpos[:, scene.foot_bodies]
        self.tile_ids = scene.tile_index(self.level, self.column)
        self.env_goals = scene.goals[self.tile_ids]
        self.is_flat = scene.tile_types[self.tile_ids] == int(terrain_pkg.TerrainType.FLAT)

    def _update_contacts(self):
        """Foot contact = force above CONTACT_FORCE_N now or at the previous step (the baseline's filter)."""
        contact = self.foot_force.norm(dim=-1) > CONTACT_FORCE_N
        self.contact_filt = contact | self.last_contact
        self.last_contact = contact

    def _update_goals(self):
        cur = parkour.goal_at(self.env_goals, self.goal_idx)
        dist = (cur[:, :2] - self.base_pos[:, :2]).norm(dim=1)
        self.goal_idx, self.reach_timer = parkour.advance_goals(
            self.goal_idx, self.reach_timer, dist, self.cfg.env.next_goal_threshold, self.goal_delay_steps,
            self.cfg.env.num_goals,
        )
        self._update_heading()

    def _update_heading(self):
        cur = parkour.goal_at(self.env_goals, self.goal_idx)[:, :2]
        nxt = parkour.goal_at(self.env_goals, self.goal_idx + 1)[:, :2]
        base_xy = self.base_pos[:, :2]
        to_goal = cur - base_xy
        self.goal_dir = to_goal / to_goal.norm(dim=1, keepdim=True).clamp(min=1e-5)
        self.delta_yaw = parkour.heading_error(cur, base_xy, self.yaw)
        self.delta_next_yaw = parkour.heading_error(nxt, base_xy, self.yaw)

    def _check_termination(self, bad: torch.Tensor):
        fell = (self.roll.abs() > FALL_ANGLE) | (self.pitch.abs() > FALL_ANGLE) | (self.base_pos[:, 2] < FALL_HEIGHT)
        timed_out = self.episode_length_buf > self.max_episode_length
        finished = self.goal_idx >= self.cfg.env.num_goals
        self.fell_buf = fell & ~bad
        self.diverged_buf = bad
        # A diverged world is reset without blame; like a time-out it is not a policy failure.
        self.time_out_buf = timed_out | finished | bad
        self.reset_buf = self.fell_buf | self.time_out_buf
        self.bad_world_count += bad.sum()

    def _reward_state(self, on_edge: torch.Tensor) -> RewardState:
        return RewardState(
            base_lin_vel_world=self.base_lin_vel_world, base_lin_vel_body=self.base_lin_vel,
            base_ang_vel_body=self.base_ang_vel, goal_dir_xy=self.goal_dir, command_vel=self.commands,
            delta_yaw=self.delta_yaw, dof_pos_error=self.dof_pos - self.default_dof_pos, dof_vel=self.dof_vel,
            last_dof_vel=self.last_dof_vel, dt=self.dt, hip_ids=self.hip_ids,
            penalised_contact_force=self.sim.body_contact_force[:, self.scene.penalised_bodies],
            actions=self.actions, last_actions=self.last_actions, torques=self.torques,
            last_torques=self.last_torques, foot_contact_force=self.foot_force, foot_contact=self.contact_filt,
            foot_on_edge=on_edge,
        )

    def _compute_reward(self, bad: torch.Tensor):
        ix, iy = self.scene.cell_index(self.foot_pos[..., :2])
        tiles = self.tile_ids.unsqueeze(1).expand_as(ix)
        state = self._reward_state(self.scene.edge_mask[tiles, ix, iy])
        # Feet in contact on an edge cell: ours (the MEV metric) and the released code's x-edges (its MEV).
        self.feet_on_edge_count = (state.foot_contact & state.foot_on_edge).sum(dim=1)
        on_reference_edge = self.scene.reference_edge_mask[tiles, ix, iy]
        self.feet_on_reference_edge_count = (self.contact_filt & on_reference_edge).sum(dim=1)
        reward, terms = total_reward(state, self.reward_scales, self.cfg.rewards.only_positive_rewards)
        self.rew_buf = reward.masked_fill(bad, 0.0)
        self.episode_sums += terms.masked_fill(bad.unsqueeze(1), 0.0)

    def _sample_commands(self):
        return parkour.sample_commands(self.num_envs, self.cfg.commands.lin_vel_x, self.gen, self.device)

    # ---- checkpoint state --------------------------------------------------------------------
    def curriculum_state(self) -> dict:
        """Every env's terrain level, saved with a checkpoint: a resumed run continues the curriculum
        where it stopped instead of restarting it from levels 0…max_init_terrain_level."""
        return {"terrain_level": self.level.cpu()}

    def restore_curriculum(self, state: dict):
        """Take the saved levels (parkour.restored_levels) and reset every env onto its tile."""
        if not self.cfg.terrain.curriculum:
            return
        self.level = parkour.restored_levels(state["terrain_level"], self.num_envs, self.num_levels, self.device)
        self.reset()

    # ---- reset -------------------------------------------------------------------------------
    def _reset(self, mask: torch.Tensor, initial: bool = False):
        """Reset the masked envs: curriculum, tile, randomisation, state and buffers."""
        n, dev = self.num_envs, self.device
        m1 = mask.unsqueeze(1)
        if not initial:
            self._record_episode(mask)
            if self.cfg.terrain.curriculum:
                distance = (self.base_pos[:, :2] - self.scene.spawn[self.tile_ids, :2]).norm(dim=1)
                new_level = parkour.update_levels(
                    self.level, distance, self.commands, self.cfg.env.episode_length_s,
                    self.cfg.terrain.move_up_ratio, self.cfg.terrain.move_down_ratio, self.num_levels, self.gen,
                )
                self.level = torch.where(mask, new_level, self.level)
        tile_ids = self.scene.tile_index(self.level, self.column)
        self.scene.layout.place(tile_ids, mask)
        self.scene.randomizer.reset(mask, initial)

        spawn = self.scene.spawn[tile_ids] + self._spawn_offset
        noise = self.cfg.init_state.joint_noise
        joints = self.default_dof_pos + noise * (2 * torch.rand(n, 12, generator=self.gen, device=dev) - 1)
        joints = torch.maximum(torch.minimum(joints, self.scene.joint_range[:, 1]), self.scene.joint_range[:, 0])
        qpos = self.scene.default_qpos(spawn, joints)
        self.sim.reset_worlds(mask, qpos, torch.zeros_like(self.sim.qvel))
        self.sim.ctrl.copy_(torch.where(m1, self.default_dof_pos.expand(n, -1), self.sim.ctrl))

        zero = lambda buf: buf.masked_fill(mask.view(-1, *([1] * (buf.dim() - 1))), 0)  # noqa: E731
        self.episode_length_buf = zero(self.episode_length_buf)
        self.goal_idx = zero(self.goal_idx)
        self.reach_timer = zero(self.reach_timer)
        self.actions, self.last_actions = zero(self.actions), zero(self.last_actions)
        self.action_history = zero(self.action_history)
        self.last_dof_vel, self.last_torques = zero(self.last_dof_vel), zero(self.last_torques)
        self.last_contact = zero(self.last_contact)
        self.obs_history = zero(self.obs_history)
        self.episode_sums = zero(self.episode_sums)

    def _record_episode(self, done: torch.Tensor):
        """Keep each env's last finished episode's statistics (logged without a host sync)."""
        ep = self.last_episode
        per_second = self.episode_sums / self.cfg.env.episode_length_s
        self.last_episode_rewards.copy_(torch.where(done.unsqueeze(1), per_second, self.last_episode_rewards))
        reached = self.goal_idx.clamp(max=self.cfg.env.num_goals - 1).float() / (self.cfg.env.num_goals - 1)
        ep["goals_reached"] = torch.where(done, reached, ep["goals_reached"])
        ep["terrain_level"] = self.level.float()

    # ---- observations ------------------------------------------------------------------------
    def _proprio(self) -> torch.Tensor:
        s = self.cfg.normalization
        flat = self.is_flat.float().unsqueeze(1)
        return torch.cat(
            [
                self.base_ang_vel * s.ang_vel,
                self.roll.unsqueeze(1), self.pitch.unsqueeze(1),
                self.delta_yaw.unsqueeze(1), self.delta_next_yaw.unsqueeze(1),
                self.commands.unsqueeze(1),
                1.0 - flat, flat,
                self.dof_pos - self.default_dof_pos,
                self.dof_vel * s.dof_vel,
                self.action_history[:, -1],
                self.contact_filt.float() - 0.5,
            ],
            dim=1,
        )

    def _compute_observations(self):
        self._update_heading()
        proprio = self._proprio()
        heights = self.scandots.measure(self.tile_ids, self.base_pos[:, :2], self.yaw)
        scan = torch.clamp(self.base_pos[:, 2:3] - SCAN_HEIGHT_OFFSET - heights, -SCAN_CLIP, SCAN_CLIP)
        priv_explicit = self.base_lin_vel * self.cfg.normalization.lin_vel
        priv_latent = self.scene.randomizer.privileged_params()
        obs = torch.cat([proprio, scan, priv_explicit, priv_latent, self.obs_history.flatten(1)], dim=1)
        clip = self.cfg.normalization.clip_observations
        self.obs_buf = torch.clamp(obs, -clip, clip)
        y0, y1 = self.layout.yaw_slice
        hist_frame = proprio.clone()
        hist_frame[:, y0:y1] = 0.0
        fresh = (self.episode_length_buf <= 1).view(-1, 1, 1)
        rolled = torch.cat([self.obs_history[:, 1:], hist_frame.unsqueeze(1)], dim=1)
        self.obs_history = torch.where(fresh, hist_frame.unsqueeze(1).expand_as(self.obs_history), rolled)
