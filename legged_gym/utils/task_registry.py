"""Task registry, as in legged_gym: a name maps to an env class, its env config and train config.

    from legged_gym.utils.task_registry import task_registry
    task_registry.register("go2_parkour_teacher", LeggedRobot, Go2ParkourCfg(), Go2ParkourCfgPPO())
    env, env_cfg = task_registry.make_env("go2_parkour_teacher", args)
"""

import copy


class UnknownTaskError(KeyError):
    def __str__(self):
        return str(self.args[0])


class TaskRegistry:
    def __init__(self):
        self.task_classes = {}
        self.env_cfgs = {}
        self.train_cfgs = {}

    def register(self, name: str, task_class, env_cfg, train_cfg):
        if name in self.task_classes:
            raise ValueError(f"task '{name}' is already registered")
        self.task_classes[name] = task_class
        self.env_cfgs[name] = env_cfg
        self.train_cfgs[name] = train_cfg

    def _check(self, name: str):
        if name not in self.task_classes:
            known = ", ".join(sorted(self.task_classes)) or "(none)"
            raise UnknownTaskError(f"unknown task '{name}'; registered tasks: {known}")

    def get_task_class(self, name: str):
        self._check(name)
        return self.task_classes[name]

    def get_cfgs(self, name: str):
        """Fresh copies of the task's env and train configs (edits never leak between runs)."""
        self._check(name)
        env_cfg = copy.deepcopy(self.env_cfgs[name])
        train_cfg = copy.deepcopy(self.train_cfgs[name])
        env_cfg.seed = train_cfg.seed
        return env_cfg, train_cfg

    def make_env(self, name: str, env_cfg=None, device: str = "cpu"):
        """Build the env of task `name` (its registered config unless `env_cfg` is given)."""
        task_class = self.get_task_class(name)
        if env_cfg is None:
            env_cfg, _ = self.get_cfgs(name)
        return task_class(env_cfg, device=device), env_cfg


task_registry = TaskRegistry()
