"""Checkpoint writes that an interruption (SIGTERM at a time limit, SIGKILL, a full disk) cannot tear,
and a latest checkpoint written once ``latest_save_interval_s`` seconds have passed since the last
write, so that a killed run loses about that much training besides the iteration in progress."""

import math
import os
import time

import torch


def save_atomically(obj, path: str) -> None:
    """torch.save to ``path + ".tmp"``, then rename: an interrupted save never leaves a torn file."""
    tmp = path + ".tmp"
    torch.save(obj, tmp)
    os.replace(tmp, path)


class IterationCheckpoints:
    """Runner mixin: rsl-rl's learn() asks for a save after every iteration (its ``save_interval`` set to
    1). The ``save_interval`` multiples are written and kept; of the other iterations the latest is
    written when ``runner.latest_save_interval_s`` (0: every iteration) have passed since the last
    write, and the one before is removed once the next is on disk. A save asked twice for the same
    path (rsl-rl's final save) or with ``now=True`` (train.py keeping a stopped run's iteration) is
    always written. Each write is atomic. A write costs about 30 ms per teacher iteration of 0.23 s on
    an H200 (9.7 MB), so writing every iteration cost the teacher 12% of its throughput. Checkpoints
    carry the algorithm's state, the iteration and, for our envs, every env's terrain level
    (``env_state``, for a resume)."""

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir, device)
        self.keep_interval = int(self.cfg["save_interval"])
        self.latest_interval_s = float(self.cfg.get("latest_save_interval_s", 0.0))
        self.cfg["save_interval"] = 1
        self._latest: tuple[str, int] | None = None  # (path, iteration) of this process's last write
        self._asked: str | None = None  # the path of the last save asked for
        self._written_at = -math.inf  # time.monotonic() of the last write: the first is written

    def save(self, path: str, infos: dict | None = None, now: bool = False) -> None:
        repeated, self._asked = self._asked == path, path
        kept = self.current_learning_iteration % self.keep_interval == 0
        forced = now or kept or repeated
        if not forced and time.monotonic() - self._written_at < self.latest_interval_s:
            return
        checkpoint = self.alg.save()
        checkpoint["iter"] = self.current_learning_iteration
        checkpoint["infos"] = infos
        if hasattr(self.env, "curriculum_state"):  # our envs: the terrain levels, for a resume
            checkpoint["env_state"] = self.env.curriculum_state()
        save_atomically(checkpoint, path)
        self._written_at = time.monotonic()
        previous, self._latest = self._latest, (path, self.current_learning_iteration)
        if forced:  # uploads (W&B) of the kept ones and the last only
            self.logger.save_model(path, self.current_learning_iteration)
        if previous is not None and previous[0] != path and previous[1] % self.keep_interval != 0:
            os.remove(previous[0])
