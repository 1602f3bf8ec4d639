"""Per-episode evaluation records, accumulated on the device without a host sync per step.

`EpisodeRecorder.step(...)` is called once per control step with the env's tensors. It keeps per-env
running sums of the current episode and, when an env's episode ends (`done`), writes that episode
into preallocated device buffers at a slot computed with a cumulative sum (no boolean indexing, so
no host sync). `finish()` copies everything to the host once and returns an `EpisodeSet`.

What belongs to which episode: every tensor fed at a step describes that step, before the env's
reset. At a `done` step the reward, goal index, edge contacts and connection state therefore belong
to the episode that ends there. The terrain type is latched at each episode's first step, so it does
not matter whether the caller passes the old or the new tile's type at a `done` step.

Episodes still running when `finish()` is called (unfinished at the evaluation horizon, 1500
steps in the paper) are left out of everything: their reward, goals, edge contacts and their
disconnection spells, including spells that completed before the horizon (`running()` reads them).
So are episodes the env reset because the simulation diverged (a NaN state): neither a success nor a
failure of the policy, they are counted (`num_diverged`) and kept out of every metric.
"""

from dataclasses import dataclass, field

import numpy as np
import torch

from terrain import NUM_GOALS

NUM_FEET = 4
# The released evaluate.py keeps its per-env edge counts in a deque(maxlen=1000), appended every step.
REFERENCE_EDGE_WINDOW = 1000


@dataclass
class EpisodeSet:
    """Finished episodes of one evaluation, as host numpy arrays.

    Per finished episode (length E, in the order the episodes ended, ties by env index):
      reward_sum           summed per-step reward as fed (the env's dt-scaled, clipped reward)
      failed               ended by a failure termination (fall / flip)
      goal_index           index of the current goal at the last step: goals reached, 0..num_goals
      terrain_type         TerrainType value of the episode's tile
      length_steps         control steps in the episode
      time_since_change    seconds since the remote stream's last connection change (or since the
                           episode's start if it never changed), read at the episode's last step:
                           the reference code's ADT quantity
      tile                 flat index of the episode's tile (row·cols + col): the bootstrap's cluster
      edge_contacts        summed feet in contact on an edge cell over the episode's steps
      edge_contacts_sq     the same of the squared per-step counts (MEV's spread over env-steps)
      spell_sum            seconds of the episode's disconnection spells, summed
      spell_sq             the same of their squares (ADT's spread over spells)
      spell_count          number of the episode's disconnection spells
      env                  the env (world) index the episode ran in
      distance             m from the tile's spawn point, in the plane, before the episode's last step
      friction             the sliding friction of the episode's robot-terrain contacts (NaN: not recorded)
    Per completed disconnection spell of a finished episode (length S):
      spell_duration       seconds the remote stream stayed disconnected; a spell still open at the
                           episode's end is cut there and counts up to that end
    num_unfinished         episodes still running at the end (left out of all the above)
    num_diverged           episodes ended by a simulation divergence (left out of all the above)
    diverged_tile          flat tile index of each of them (TSR_diverged_as_fall counts them as falls)
    diverged_terrain       TerrainType value of each of them
    reference_edge_window  the released evaluate.py's MEV buffer: feet in contact on one of its
                           x-edge cells, one value per env and step in env order, the last 1,000
                           of the run (every env, finished episode or not)
    """

    reward_sum: np.ndarray
    failed: np.ndarray
    goal_index: np.ndarray
    terrain_type: np.ndarray
    length_steps: np.ndarray
    time_since_change: np.ndarray
    tile: np.ndarray
    edge_contacts: np.ndarray
    edge_contacts_sq: np.ndarray
    spell_sum: np.ndarray
    spell_sq: np.ndarray
    spell_count: np.ndarray
    spell_duration: np.ndarray
    num_unfinished: int
    dt: float
    num_goals: int = NUM_GOALS
    reference_edge_window: np.ndarray | None = None
    env: np.ndarray | None = None
    distance: np.ndarray | None = None
    friction: np.ndarray | None = None
    num_diverged: int = 0
    diverged_tile: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    diverged_terrain: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    @property
    def num_episodes(self) -> int:
        return int(self.reward_sum.shape[0])


# The columns an EpisodeRecorder keeps per finished episode, and per disconnection spell.
EPISODE_COLUMNS = dict(reward_sum=torch.float64, failed=torch.bool, goal_index=torch.long, terrain_type=torch.long,
                       length_steps=torch.long, since_change=torch.long, tile=torch.long, edge_contacts=torch.long,
                       edge_contacts_sq=torch.long, env=torch.long, serial=torch.long, diverged=torch.bool,
                       distance=torch.float32, friction=torch.float32)
SPELL_COLUMNS = dict(steps=torch.long, env=torch.long, serial=torch.long)


class _Buffer:
    """Preallocated device columns plus one spare slot that absorbs the writes of non-ending rows."""

    def __init__(self, capacity: int, device, **dtypes):
        self.capacity = capacity
        self.columns = {k: torch.zeros(capacity + 1, dtype=d, device=device) for k, d in dtypes.items()}
        self.count = torch.zeros((), dtype=torch.long, device=device)

    def append(self, mask: torch.Tensor, **values: torch.Tensor):
        """Append the rows where `mask` holds, in env order; rows past the capacity are dropped
        (into the spare slot) and reported by `finish`."""
        slot = self.count + torch.cumsum(mask.long(), 0) - 1
        slot = torch.where(mask, slot.clamp(max=self.capacity), torch.full_like(slot, self.capacity))
        for name, value in values.items():
            self.columns[name].index_copy_(0, slot, value.to(self.columns[name].dtype))
        self.count += mask.sum()

    def finish(self, what: str) -> dict:
        n = int(self.count)
        if n > self.capacity:
            raise OverflowError(f"{n} {what} ended but the recorder holds {self.capacity}: raise `capacity`")
        return {k: v[:n].cpu().numpy() for k, v in self.columns.items()}


class EpisodeRecorder:
    """Accumulates an evaluation's finished episodes on the device; see the module docstring.

    capacity: most finished episodes (and, separately, most disconnection spells) kept; the default,
    64 per env, covers 1500 steps unless episodes end on average within 23 steps. An overflow is
    detected in `finish()` (OverflowError), never silently truncated.
    """

    def __init__(self, num_envs: int, dt: float, device="cpu", capacity: int | None = None,
                 num_goals: int = NUM_GOALS):
        self.num_envs, self.dt, self.num_goals = num_envs, float(dt), num_goals
        self.device = torch.device(device)
        capacity = 64 * num_envs if capacity is None else capacity
        n, dev = num_envs, self.device
        zl = lambda: torch.zeros(n, dtype=torch.long, device=dev)  # noqa: E731
        self._reward = torch.zeros(n, dtype=torch.float64, device=dev)
        self._length, self._terrain, self._tile, self._serial, self._goal = zl(), zl(), zl(), zl(), zl()
        self._distance = torch.zeros(n, device=dev)
        self._no_friction = torch.full((n,), float("nan"), device=dev)
        self._spell_len, self._since_change = zl(), zl()
        self._prev_connected = torch.ones(n, dtype=torch.bool, device=dev)
        self._fresh = torch.ones(n, dtype=torch.bool, device=dev)  # next step starts an episode
        self._edge_hist = torch.zeros(n, NUM_FEET + 1, dtype=torch.long, device=dev)
        self._feet = torch.arange(NUM_FEET + 1, device=dev)  # the histogram's bins: 0..4 feet on an edge
        self._env_ids = torch.arange(n, device=dev)
        # The reference's MEV window: the last ⌈1000 / n⌉ steps' per-env counts, a ring of rows.
        self._reference_edges = torch.zeros(-(-REFERENCE_EDGE_WINDOW // n), n, dtype=torch.long, device=dev)
        self._steps = 0
        self._episodes = _Buffer(capacity, dev, **EPISODE_COLUMNS)
        self._spells = _Buffer(capacity, dev, **SPELL_COLUMNS)

    @staticmethod
    def bytes_for(num_episodes: int) -> int:
        """The device memory of a recorder whose capacity is `num_episodes` (its episode and spell columns,
        each with its spare slot): what a caller checks against the free memory before allocating one."""
        per_slot = sum(dtype.itemsize for dtype in (*EPISODE_COLUMNS.values(), *SPELL_COLUMNS.values()))
        return per_slot * (num_episodes + 1)

    @torch.no_grad()
    def step(self, reward, done, failed, goal_index, feet_on_edge_contact, feet_on_reference_edge, connected,
             terrain_type, tile, diverged=None, distance=None, friction=None):
        """Feed one control step; all arguments are (num_envs,) tensors on the recorder's device.

        reward: float, the step's reward; done: bool, the episode ends at this step; failed: bool,
        fall/flip termination (read only where done); goal_index: long, current goal index before
        the reset; feet_on_edge_contact: int, feet in contact on an edge cell (clamped to 0..4);
        feet_on_reference_edge: int, the same on the released code's x-edge cells (its MEV);
        connected: bool, remote stream available (all True without a remote camera);
        terrain_type: int, TerrainType value of the env's tile; tile: long, the tile's flat index;
        diverged: bool, the env reset a diverged simulation at this step (read only where done; None:
        never); distance: float, m from the spawn point before the step (None: not recorded, 0);
        friction: float, the contacts' sliding friction during the step, i.e. before the env's reset
        (None: not recorded, NaN).
        """
        done, connected, fresh = done.bool(), connected.bool(), self._fresh
        self._terrain = torch.where(fresh, terrain_type.long(), self._terrain)
        self._tile = torch.where(fresh, tile.long(), self._tile)
        self._reward += reward.double()
        self._length += 1
        edge = feet_on_edge_contact.long().clamp(0, NUM_FEET)
        self._edge_hist[self._env_ids, edge] += 1
        self._reference_edges[self._steps % len(self._reference_edges)] = feet_on_reference_edge.long()
        self._steps += 1

        # Time since the last connection change, counted in steps including this one.
        changed = (connected != self._prev_connected) & ~fresh
        self._since_change = torch.where(changed | fresh, torch.ones_like(self._since_change),
                                         self._since_change + 1)
        self._prev_connected = connected.clone()

        # Disconnection spells: a spell ends when the stream is back, or is cut by the episode's end.
        self._spell_len += (~connected).long()
        spell_ends = (self._spell_len > 0) & (connected | done)
        self._spells.append(spell_ends, steps=self._spell_len, env=self._env_ids, serial=self._serial)
        self._spell_len = torch.where(spell_ends, torch.zeros_like(self._spell_len), self._spell_len)

        self._goal = goal_index.long().clamp(0, self.num_goals)
        if distance is not None:
            self._distance = distance.float()
        diverged = torch.zeros_like(done) if diverged is None else diverged.bool() & done
        self._episodes.append(done, reward_sum=self._reward, failed=failed.bool() & done,
                              goal_index=self._goal, terrain_type=self._terrain, length_steps=self._length,
                              since_change=self._since_change, tile=self._tile,
                              edge_contacts=(self._edge_hist * self._feet).sum(dim=1),
                              edge_contacts_sq=(self._edge_hist * self._feet ** 2).sum(dim=1), env=self._env_ids,
                              serial=self._serial, diverged=diverged, distance=self._distance,
                              friction=self._no_friction if friction is None else friction)
        self._close(done)

    def _close(self, done):
        """Clear the running sums of the envs whose episode ended; their next step starts a new one."""
        keep = ~done
        self._reward = self._reward * keep
        self._length = self._length * keep
        self._spell_len = self._spell_len * keep
        self._edge_hist = self._edge_hist * keep.long().unsqueeze(1)
        self._serial = self._serial + done.long()
        self._fresh = done.clone()

    def running(self) -> dict:
        """The episodes still running, one per env that has stepped since its last end, as host arrays:
        env, length_steps, goal_index (at the last step) and distance (m, before the last step)."""
        env = torch.nonzero(self._length > 0).flatten()
        return {"env": env.cpu().numpy(), "length_steps": self._length[env].cpu().numpy(),
                "goal_index": self._goal[env].cpu().numpy(), "distance": self._distance[env].cpu().numpy()}

    def finish(self) -> EpisodeSet:
        """Copy the finished episodes to the host (the one sync); unfinished and diverged episodes are
        left out."""
        ep = self._episodes.finish("episodes")
        sp = self._spells.finish("disconnection spells")
        diverged = ep.pop("diverged")
        num_diverged = int(diverged.sum())
        # A diverged episode's spells go with it.
        gone = _episode_key(ep["serial"][diverged], ep["env"][diverged], self.num_envs)
        diverged_tile, diverged_terrain = ep["tile"][diverged], ep["terrain_type"][diverged]
        ep = {k: v[~diverged] for k, v in ep.items()}
        # A spell belongs to a finished episode iff that env's episode counter moved past it.
        serial_now = self._serial.cpu().numpy()
        spell_episode = _episode_key(sp["serial"], sp["env"], self.num_envs)
        kept = (sp["serial"] < serial_now[sp["env"]]) & ~np.isin(spell_episode, gone)
        spell_sum, spell_sq, spell_count = _per_episode_spells(ep, {k: v[kept] for k, v in sp.items()},
                                                               self.num_envs)
        return EpisodeSet(
            reward_sum=ep["reward_sum"], failed=ep["failed"], goal_index=ep["goal_index"],
            terrain_type=ep["terrain_type"], length_steps=ep["length_steps"],
            time_since_change=ep["since_change"] * self.dt, tile=ep["tile"], edge_contacts=ep["edge_contacts"],
            edge_contacts_sq=ep["edge_contacts_sq"], spell_sum=spell_sum * self.dt,
            spell_sq=spell_sq * self.dt ** 2, spell_count=spell_count, spell_duration=sp["steps"][kept] * self.dt,
            num_unfinished=int((self._length > 0).sum()), dt=self.dt, num_goals=self.num_goals,
            reference_edge_window=self._reference_window(), env=ep["env"], distance=ep["distance"],
            friction=ep["friction"], num_diverged=num_diverged, diverged_tile=diverged_tile,
            diverged_terrain=diverged_terrain,
        )

    def _reference_window(self) -> np.ndarray:
        """The last 1000 per-env values of the run, oldest first, in the order the released code appends."""
        rows = self._reference_edges.cpu().numpy()
        kept = min(self._steps, len(rows))
        order = [(self._steps - kept + i) % len(rows) for i in range(kept)]
        return rows[order].reshape(-1)[-REFERENCE_EDGE_WINDOW:]


@dataclass
class Episode:
    """One episode as play.py prints it."""

    env: int
    steps: int
    goals: int
    distance: float  # m from the spawn point, in the plane, before the last step
    outcome: str  # fell | all goals | time-out | running (cut by the rollout's end)


def episode_outcomes(finished: EpisodeSet, running: dict) -> list[Episode]:
    """The finished episodes in the order they ended, then each env's episode still running
    (`EpisodeRecorder.finish()` and `.running()`)."""
    def outcome(i):
        if finished.failed[i]:
            return "fell"
        return "all goals" if finished.goal_index[i] >= finished.num_goals else "time-out"

    done = [Episode(int(finished.env[i]), int(finished.length_steps[i]), int(finished.goal_index[i]),
                    float(finished.distance[i]), outcome(i)) for i in range(finished.num_episodes)]
    return done + [Episode(int(e), int(n), int(g), float(d), "running")
                   for e, n, g, d in zip(running["env"], running["length_steps"], running["goal_index"],
                                         running["distance"])]


def _episode_key(serial: np.ndarray, env: np.ndarray, num_envs: int) -> np.ndarray:
    """One integer per (env, the env's episode serial): how spells are matched to their episode."""
    return serial * num_envs + env


def _per_episode_spells(ep: dict, sp: dict, num_envs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Summed steps, summed squared steps and count of the disconnection spells of each finished episode
    (matched by env and the env's episode serial)."""
    episode_key = _episode_key(ep["serial"], ep["env"], num_envs)
    slot = {int(k): i for i, k in enumerate(episode_key)}
    index = np.array([slot[int(k)] for k in _episode_key(sp["serial"], sp["env"], num_envs)], dtype=np.int64)
    steps = sp["steps"].astype(np.float64)
    total = np.bincount(index, weights=steps, minlength=len(episode_key))
    squares = np.bincount(index, weights=steps ** 2, minlength=len(episode_key))
    return total, squares, np.bincount(index, minlength=len(episode_key))

