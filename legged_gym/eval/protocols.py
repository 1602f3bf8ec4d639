"""Evaluation protocols, as edits of a task's env config (layered by legged_gym.runs.Evaluation).

A protocol fixes everything that must be the same for every model of a comparison: the terrain
(the evaluation grid, curriculum off so every env keeps its tile for the whole run), the domain
randomisation, the camera perturbation laws, the number of parallel runs, the horizon and the seed.
It is applied over the run's own config, so a checkpoint is evaluated with its training settings
wherever the protocol says nothing (observation layout, action delay, backbone, ...). Each setting
and its source (the paper's sentence, the released code's file and line, or why we chose it where
neither says) is tabled in docs/protocols.md; tests/test_protocols.py checks the table against the
configs these protocols build.

- "paper": the paper's Results section (256 runs, 25 tiles of hurdles, steps, gaps and parkours,
  1,500 steps, "trained and tested under the same domain-randomized conditions"). Where the text
  is silent, each model keeps the conditions it was trained in: its terrain raster and obstacle band
  (a depth student's 10 cm and y ±0.1 m, the teacher's 5 cm and ±0.4 m), its exo pose law and its
  randomisation redrawn per episode; the tile types go by column and one command lasts the episode, as
  in the released evaluate.py that made the paper's numbers.
- "released": what the released evaluate.py runs without `--headless` (Remy-Rahem-UdeS/multiview-parkour,
  `scripts/evaluate.py` alone: `update_cfg_from_args` then changes only the obstacle band of a camera
  run): the paper's "256 runs across 25 terrains of 4 types", 5 × 5 tiles at 5 cm with the types by
  column (parkour on two of the five), envs by column, one command per episode, pushes every 6 s that
  set the base velocity, mass and CoM randomisation off, each env's randomisation drawn once, the exo
  pose held per env for the run, and the released dropout and sphere laws.
- "reference": what the released README's evaluate command runs (the same evaluate.py with the overrides
  of `utils/helpers.py: update_cfg_from_args` for a headless camera run): 96 envs with both cameras
  (192 with one), 10 × 20 tiles at 10 cm with six types assigned by column, and otherwise the settings
  of "released". Its 2 cm terrain roughness has no counterpart here (the tiles are exact boxes).

Counting: as the released evaluate.py, every episode that finishes within the horizon counts and
the ones still running at its end are left out. With 20 s episodes and 1500 steps (30 s) the
second episodes that finish in time are mostly early falls, which lowers TSR and MXD against a
first-episode-only count; the numbers are comparable with the released code's, not with a
first-episode protocol.

A condition (legged_gym.runs.Condition) then picks the remote-camera condition of one table cell: the
remote-dropout mode (sensors.dropout.DropoutMode: "off", "random", "full" = never connected;
remote-camera students only) and R_s^e, the radius of the exo camera's displacement sphere. An R_s^e
evaluation (the grid) draws the exo pose as the protocol's `exo_resample_at_radius` says: at every
depth frame under every protocol, as the released code's R_s models are run.

Runs: a protocol's `seed` draws the tiles; run k of an evaluation (evaluate.py --runs) steps the same
tiles with env seed `env_seed(seed, k)` (its randomisation, commands, pushes, dropout and resets), so
runs repeat the evaluation on one tile set and their episodes pool by tile.
"""

import dataclasses
from dataclasses import asdict, dataclass, field

import terrain as terrain_pkg
from legged_gym.sim.randomization import DomainRandCfg

DOMAIN_RAND_KEYS = tuple(DomainRandCfg.__dataclass_fields__)
TRAINED = "trained"  # a setting the protocol leaves to each model's training conditions
FOUR_TYPES = {"parkour": 0.25, "hurdle": 0.25, "step": 0.25, "gap": 0.25}
# The released evaluate.py's four 0.25 weights after update_cfg_from_args sets hurdle, flat, gap,
# step and demo to the camera terrain's (parkour keeps 0.25; TerrainCfg normalises the sum 1.05).
REFERENCE_TYPES = {"parkour": 0.25, "hurdle": 0.2, "flat": 0.05, "step": 0.2, "gap": 0.2, "demo": 0.15}
# Env seed of run k = seed + k·stride: run 0 is the single run (env and tile seeds equal), and no later
# run's env seed is another tile seed's run 0 (tile seeds below the stride).
RUN_SEED_STRIDE = 1000


def env_seed(seed: int, run: int) -> int:
    """The env seed of run `run` (0-based) of an evaluation whose tiles are drawn with `seed`."""
    return seed + RUN_SEED_STRIDE * run


@dataclass(frozen=True)
class Protocol:
    """What one protocol fixes for every model it evaluates (defaults: the paper's). A setting given
    as a dict has one value per camera set of the model ("both", "one", "none")."""

    name: str
    num_envs: int | dict = 256  # parallel runs
    steps: int = 1500  # control steps (50 Hz): 30 s, 1.5 episodes of 20 s
    seed: int = 1  # the tiles' seed and run 0's env seed
    episode_length_s: float = 20.0
    command_resampling_s: float = 60.0  # ≥ the episode: one command per episode
    # Terrain: curriculum off, a (rows, cols) grid of tiles of these types at difficulty U(0, 1).
    grid: tuple = (5, 5)
    proportions: dict = field(default_factory=lambda: dict(FOUR_TYPES))
    types_by_column: bool = True  # False: a type drawn per tile by the proportions
    env_assignment: str = "in_turn"  # see the `terrain` config of legged_robot_config.py
    horizontal_scale: float | dict | str = TRAINED
    y_range: tuple | dict | str = TRAINED
    # Domain randomisation: the training's (the paper's) unless a protocol says otherwise.
    randomization: DomainRandCfg = field(default_factory=DomainRandCfg)
    # Cameras (students only).
    ego_pitch_range_deg: tuple = (-5.0, 5.0)
    exo_angle_noise_deg: float = 5.0
    exo_angle_law: str = "paper"
    exo_resample: str = TRAINED  # table evaluations: when the exo pose is drawn
    exo_resample_at_radius: str = "frame"  # an evaluation at a given R_s^e (the grid): at every depth frame
    dropout_law: str = "paper"
    sphere_law: str = "paper"
    depth_latency_steps: int | str = TRAINED  # control steps from a frame's render to the policy (probes set it)

    def domain_rand(self) -> dict:
        """The `domain_rand` config values this protocol sets."""
        return asdict(self.randomization)

    def envs_for(self, env_cfg) -> int:
        """The number of parallel runs for a model of this env config (by its cameras)."""
        return per_model(self.num_envs, env_cfg)


def per_model(value, env_cfg):
    """A protocol setting's value for this model: the entry of its camera set where the setting is a dict."""
    return value[camera_set(env_cfg)] if isinstance(value, dict) else value


# The released evaluate.py's own settings (scripts/evaluate.py lines 102-144), which `released` runs as
# they are and `reference` runs under update_cfg_from_args's headless camera overrides.
_RELEASED = dict(
    randomization=DomainRandCfg(push_interval_s=6.0, push_mode="set", randomize_base_mass=False,
                                randomize_base_com=False, resample="run", friction_law="average"),
    env_assignment="by_column", exo_angle_law="reference", exo_resample="run", dropout_law="reference",
    sphere_law="reference",
)
PROTOCOLS = {
    "paper": Protocol("paper"),
    "released": Protocol("released", horizontal_scale=0.05,
                         y_range={"both": (-0.1, 0.1), "one": (-0.1, 0.1), "none": (-0.4, 0.4)}, **_RELEASED),
    "reference": Protocol("reference", num_envs={"both": 96, "one": 192, "none": 256}, grid=(10, 20),
                          proportions=dict(REFERENCE_TYPES), horizontal_scale=0.1, y_range=(-0.1, 0.1), **_RELEASED),
}
# --quick: the same code path with CPU-sized numbers, and episodes short enough to end in the run.
QUICK = {"num_envs": 8, "steps": 100, "episode_length_s": 1.0}


def quick(protocol: "Protocol") -> "Protocol":
    """The protocol at --quick size: 8 envs, 100 steps, 1 s episodes (two per env)."""
    return dataclasses.replace(protocol, name=f"{protocol.name} (quick)", **QUICK)


def get_protocol(name) -> Protocol:
    """The named protocol; a Protocol passes through (a variant built by the caller, e.g. an ablation)."""
    if isinstance(name, Protocol):
        return name
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol '{name}'; choose from {sorted(PROTOCOLS)}")
    return PROTOCOLS[name]


def has_remote_camera(env_cfg) -> bool:
    """A student env whose policy sees the exo camera (combined or remote-only vision)."""
    return env_cfg.env.kind == "student" and env_cfg.depth.cameras in ("both", "exo")


def camera_set(env_cfg) -> str:
    """"both", "one" (onboard or remote only) or "none" (the scandot teacher)."""
    if env_cfg.env.kind != "student":
        return "none"
    return "both" if env_cfg.depth.cameras == "both" else "one"


def apply_protocol(env_cfg, protocol: Protocol, num_envs: int | None = None, seed: int | None = None, run: int = 0):
    """Set the protocol's terrain, randomisation, camera laws, env count and seeds on env_cfg (in place):
    the tiles drawn with `seed` (None: the protocol's), the env seeded for run `run` (`env_seed`).
    env_cfg holds the run's training config, whose terrain gives the raster and band the protocol
    leaves to training (TRAINED)."""
    trained = terrain_pkg.task_terrain_cfg(env_cfg.terrain, env_cfg.seed)
    tile_seed = protocol.seed if seed is None else seed
    env_cfg.env.num_envs = protocol.envs_for(env_cfg) if num_envs is None else num_envs
    env_cfg.env.episode_length_s = protocol.episode_length_s
    env_cfg.commands.resampling_time = protocol.command_resampling_s
    env_cfg.seed = env_seed(tile_seed, run)
    t = env_cfg.terrain
    t.preset, t.curriculum, t.seed = "eval", False, tile_seed
    t.num_rows, t.num_cols = protocol.grid
    t.proportions = dict(protocol.proportions)
    t.types_by_column, t.env_assignment = protocol.types_by_column, protocol.env_assignment
    scale, band = per_model(protocol.horizontal_scale, env_cfg), per_model(protocol.y_range, env_cfg)
    t.horizontal_scale = trained.horizontal_scale if scale == TRAINED else scale
    t.y_range = tuple(trained.y_range) if band == TRAINED else tuple(band)
    t.only_type = t.difficulty = None  # the evaluation's type mix at random difficulty
    for key, value in protocol.domain_rand().items():
        setattr(env_cfg.domain_rand, key, value)
    if env_cfg.env.kind == "student":
        exo = env_cfg.exo_camera
        env_cfg.ego_camera.pitch_range_deg = protocol.ego_pitch_range_deg
        exo.angle_range_deg, exo.angle_law = (protocol.exo_angle_noise_deg,) * 3, protocol.exo_angle_law
        env_cfg.remote_dropout.law, exo.sphere_law = protocol.dropout_law, protocol.sphere_law
        if protocol.exo_resample != TRAINED:
            exo.resample = protocol.exo_resample
        if protocol.depth_latency_steps != TRAINED:
            env_cfg.depth.latency_steps = protocol.depth_latency_steps
    return env_cfg


def eval_settings(env_cfg) -> dict:
    """The settings an evaluation ran with, as recorded in its results."""
    t, dr = env_cfg.terrain, env_cfg.domain_rand
    out = {"terrain_preset": t.preset, "grid": [t.num_rows, t.num_cols], "proportions": t.proportions,
           "types_by_column": t.types_by_column, "env_assignment": t.env_assignment,
           "horizontal_scale": t.horizontal_scale, "y_range": t.y_range,
           "curriculum": t.curriculum, "only_type": t.only_type, "difficulty": t.difficulty,
           "num_envs": env_cfg.env.num_envs, "seed": env_cfg.seed, "terrain_seed": t.seed,
           "episode_length_s": env_cfg.env.episode_length_s,
           "command_resampling_s": env_cfg.commands.resampling_time,
           "domain_rand": {k: getattr(dr, k) for k in DOMAIN_RAND_KEYS}}
    if env_cfg.env.kind == "student":  # under the names the results have always used
        depth, exo, rd = env_cfg.depth, env_cfg.exo_camera, env_cfg.remote_dropout
        out["depth"] = {"cameras": depth.cameras, "dropout_mode": rd.mode, "dropout_law": rd.law,
                        "sphere_radius": exo.sphere_radius, "sphere_law": exo.sphere_law,
                        "exo_resample": exo.resample, "ego_pitch_range_deg": env_cfg.ego_camera.pitch_range_deg,
                        "exo_angle_noise_deg": exo.angle_range_deg[0], "exo_angle_law": exo.angle_law,
                        "use_remote_flag": depth.use_remote_flag, "training_laws": env_cfg.env.training_laws,
                        "latency_steps": depth.latency_steps}
    return out
