"""The variants of a run's configuration, as data: what training, playing and evaluating change on
the run's configs (layer 3 of `compose`). A variant's `apply(env_cfg)` edits env_cfg in place and
returns what the provenance records about it."""

from dataclasses import dataclass

from legged_gym.eval.protocols import Protocol, apply_protocol, has_remote_camera
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.utils.config import assignment_text


@dataclass(frozen=True)
class Train:
    """The run as configured: the registered task (train.py), or a saved run as it was trained (sim2sim)."""

    def apply(self, env_cfg) -> dict:
        return {"variant": "train"}


TRAIN = Train()


@dataclass(frozen=True)
class Play:
    """play.py's variant: one env by default, the evaluation's fixed 5 × 5 tile set without curriculum
    (env i stays on tile i), optionally every tile of one type at one difficulty, and no randomisation
    or pushes, so a rollout shows the policy, not the perturbations."""

    only_type: str | None = None
    difficulty: float | None = None

    def apply(self, env_cfg) -> dict:
        env_cfg.env.num_envs = 1
        t = env_cfg.terrain
        t.preset, t.curriculum = "eval", False
        t.only_type, t.difficulty = self.only_type, self.difficulty
        dr = env_cfg.domain_rand
        dr.randomize_friction = dr.randomize_base_mass = dr.randomize_base_com = dr.randomize_motor = False
        dr.push_robots = False
        return {"variant": "play"}


@dataclass(frozen=True)
class Condition:
    """One remote-camera condition of an evaluation (a table cell): the remote-dropout mode and R_s^e, the
    radius of the exo camera's position sphere (None: the run's own radius and exo pose law). A radius
    given also switches the exo pose to the protocol's `exo_resample_at_radius` (every depth frame)."""

    rd_mode: str = DropoutMode.OFF.value
    sphere_radius: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "rd_mode", DropoutMode.parse(self.rd_mode).value)
        if self.sphere_radius is not None and not float(self.sphere_radius) >= 0:
            raise ValueError(f"R_s^e must be >= 0 m, got {self.sphere_radius}")


@dataclass(frozen=True)
class Evaluation:
    """An evaluation: the protocol over the run's configs, then its conditions, one equal block of
    `num_envs` worlds each (None: the protocol's count for the model's cameras), evaluated in one env
    on the same tiles (drawn with `seed`, None: the protocol's); the env seeded for run `run`
    (protocols.env_seed). tiles = (terrain type, difficulty) puts every tile at that type and difficulty
    (the teacher check). assignments: (SECTION.KEY, value) pairs set on the run's training config before
    its policy is built, as train.py's --set (e.g. student.head_velocity=true: a probe, not the
    deployable policy); compose applies them with the command line's."""

    protocol: Protocol
    conditions: tuple = (Condition(),)
    num_envs: int | None = None
    seed: int | None = None
    run: int = 0
    tiles: tuple | None = None
    assignments: tuple = ()

    def apply(self, env_cfg) -> dict:
        if not self.conditions:
            raise ValueError("an evaluation needs at least one condition")
        apply_protocol(env_cfg, self.protocol, num_envs=self.num_envs, seed=self.seed, run=self.run)
        block_envs = env_cfg.env.num_envs
        self._apply_conditions(env_cfg)
        env_cfg.terrain.condition_blocks = len(self.conditions)
        env_cfg.env.num_envs = block_envs * len(self.conditions)
        if self.tiles is not None:
            env_cfg.terrain.only_type, env_cfg.terrain.difficulty = self.tiles
        return {"variant": "evaluation", "protocol": self.protocol.name, "block_envs": block_envs,
                "conditions": [(c.rd_mode, c.sphere_radius) for c in self.conditions],
                "assignments": [assignment_text(key, value) for key, value in self.assignments]}

    def _apply_conditions(self, env_cfg):
        """The conditions' RD modes and radii on the sensors' configs: one value, or one per block of
        worlds (legged_gym/sensors/world_blocks.py). ValueError for a condition the model cannot have
        (RD or R_s^e without a remote camera: the teacher, the onboard-only baseline)."""
        modes = tuple(c.rd_mode for c in self.conditions)
        radii = tuple(c.sphere_radius for c in self.conditions)
        if not has_remote_camera(env_cfg):
            if set(modes) != {DropoutMode.OFF.value} or set(radii) != {None}:
                raise ValueError(f"remote dropout {', '.join(modes)} and R_s^e need a remote camera; this model has "
                                 "none")
            return
        if None in radii and set(radii) != {None}:
            raise ValueError(f"R_s^e for every condition or for none: {list(self.conditions)}")
        one = len(self.conditions) == 1
        env_cfg.remote_dropout.mode = modes[0] if one else modes
        if radii[0] is not None:
            env_cfg.exo_camera.sphere_radius = float(radii[0]) if one else tuple(map(float, radii))
            env_cfg.exo_camera.resample = self.protocol.exo_resample_at_radius
