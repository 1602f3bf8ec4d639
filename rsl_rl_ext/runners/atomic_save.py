"""Checkpoint writes that an interruption (SIGTERM at a time limit, SIGKILL, a full disk) cannot tear,
and a checkpoint after every iteration, so that a killed run loses at most the iteration in progress."""

import os

import torch


def save_atomically(obj, path: str) -> None:
    """torch.save to ``path + ".tmp"``, then rename: an interrupted save never leaves a torn file."""
    tmp = path + ".tmp"
    torch.save(obj, tmp)
    os.replace(tmp, path)


class IterationCheckpoints:
    """Runner mixin: rsl-rl's learn() saves after every iteration (its ``save_interval`` set to 1), each
    save written atomically; of these, the ``save_interval`` multiples and the latest are kept (the one
    before is removed once the next is on disk). Checkpoints carry the algorithm's state, the iteration
    and, for our envs, every env's terrain level (``env_state``, for a resume)."""

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir, device)
        self.keep_interval = int(self.cfg["save_interval"])
        self.cfg["save_interval"] = 1
        self._latest: tuple[str, int] | None = None  # (path, iteration) of this process's last save

    def save(self, path: str, infos: dict | None = None) -> None:
        checkpoint = self.alg.save()
        checkpoint["iter"] = self.current_learning_iteration
        checkpoint["infos"] = infos
        if hasattr(self.env, "curriculum_state"):  # our envs: the terrain levels, for a resume
            checkpoint["env_state"] = self.env.curriculum_state()
        save_atomically(checkpoint, path)
        previous, self._latest = self._latest, (path, self.current_learning_iteration)
        kept = self.current_learning_iteration % self.keep_interval == 0
        if kept or (previous is not None and previous[0] == path):  # rsl-rl's final save repeats the last
            self.logger.save_model(path, self.current_learning_iteration)  # uploads (W&B) of kept ones only
        if previous is not None and previous[0] != path and previous[1] % self.keep_interval != 0:
            os.remove(previous[0])
