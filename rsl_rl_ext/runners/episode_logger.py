"""rsl-rl's Logger without a host read per env step.

rsl-rl's ``Logger.process_env_step`` finds finished episodes with ``nonzero()`` and copies their returns
to a host deque every step: two host syncs per step, which stall the GPU pipeline. This logger keeps
the last ``capacity`` finished episodes' return and length in device ring buffers and hands them to
rsl-rl's deques once per iteration, at ``log()``; the printed and logged means are the same statistic
(mean over the last 100 finished episodes).

Its ``log()`` averages each episode extra (the reward terms, terrain level, ...) over the iteration's
steps with a ``cat`` per key and step and two host reads per key: ~400 small ops while the GPU waits
for the next iteration. This logger takes the same means in one pass and one host read and hands
them to rsl-rl's loop as host numbers.
"""

from __future__ import annotations

from collections import deque

import torch

from rsl_rl.utils.logger import Logger

from rsl_rl_ext.runners.graceful_stop import StopRequest


class DeviceEpisodeLogger(Logger):
    """Logger whose per-step bookkeeping is a few device ops; one host read per ``log()``.

    A pending stop request (``stop_request``, see graceful_stop.py) ends the run at the next call of
    ``process_env_step`` (every control step of the rollout) or ``log()`` (rsl-rl's one call per
    finished iteration, after the update), naming the last iteration that finished.
    """

    capacity = 100  # rsl-rl's deque length

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if self.cfg["algorithm"].get("rnd_cfg"):
            raise NotImplementedError("DeviceEpisodeLogger does not log RND's intrinsic rewards.")
        # One extra slot takes the writes of envs that did not finish (a scatter needs an index for all).
        self._returns = torch.zeros(self.capacity + 1, device=self.device)
        self._lengths = torch.zeros(self.capacity + 1, device=self.device)
        self._finished = torch.zeros((), dtype=torch.long, device=self.device)
        self.stop_request = StopRequest()
        self.last_complete_iteration: int | None = None  # in this process

    def process_env_step(self, rewards, dones, extras, intrinsic_rewards=None) -> None:
        self.stop_request.check(self.last_complete_iteration)
        if self.writer is None:
            return
        if "episode" in extras:
            self.ep_extras.append(extras["episode"])
        elif "log" in extras:
            self.ep_extras.append(extras["log"])
        self.cur_reward_sum += rewards
        self.cur_episode_length += 1
        done = dones > 0
        order = torch.cumsum(done.long(), 0)  # 1..k over this step's finished envs, by env index
        count = order[-1]
        # Of more than `capacity` finishing at once, the last `capacity` (by env index) are kept.
        keep = done & (order > count - self.capacity)
        slot = torch.where(keep, (self._finished + order - 1) % self.capacity, self.capacity)
        self._returns.scatter_(0, slot, self.cur_reward_sum)
        self._lengths.scatter_(0, slot, self.cur_episode_length)
        self._finished += count
        self.cur_reward_sum.masked_fill_(done, 0.0)
        self.cur_episode_length.masked_fill_(done, 0.0)

    def log(self, *args, **kwargs) -> None:
        if self.writer is not None:
            n = min(int(self._finished), self.capacity)  # a host read, as are the extras' means
            self.rewbuffer = deque(self._returns[:n].tolist(), maxlen=self.capacity)
            self.lenbuffer = deque(self._lengths[:n].tolist(), maxlen=self.capacity)
            self.ep_extras = self._episode_extras_means()
        device, self.device = self.device, "cpu"  # where rsl-rl's log averages the (now host) extras
        try:
            super().log(*args, **kwargs)
        finally:
            self.device = device
        self.last_complete_iteration = kwargs["it"]
        self.stop_request.check(self.last_complete_iteration)

    def _episode_extras_means(self) -> list[dict]:
        """rsl-rl's statistic of each episode extra, its mean over every value the iteration's steps gave,
        as one step's extras of (1,) host tensors (rsl-rl's mean of it is the value itself)."""
        keys = list(dict.fromkeys(k for info in self.ep_extras for k in info))
        if not keys:
            return []
        means = torch.stack([
            torch.cat([torch.as_tensor(info[k], dtype=torch.float, device=self.device).reshape(-1)
                       for info in self.ep_extras if k in info]).mean()
            for k in keys
        ])
        return [dict(zip(keys, means.cpu().unsqueeze(1), strict=True))]


class DeviceLogging:
    """Runner mixin: rsl-rl's runner with its Logger replaced by a DeviceEpisodeLogger (same arguments)."""

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir, device)
        self.logger = DeviceEpisodeLogger(
            log_dir=log_dir,
            cfg=self.cfg,
            env_cfg=self.env.cfg,
            num_envs=self.env.num_envs,
            is_distributed=self.is_distributed,
            gpu_world_size=self.gpu_world_size,
            gpu_global_rank=self.gpu_global_rank,
            device=self.device,
        )
