"""Evaluation protocols and modes, as edits of a task's env config.

A protocol fixes everything that must be the same for every model of a comparison: the terrain
(the 5 × 5 evaluation grid, curriculum off so env i sits on tile i mod 25 for the whole run), the
domain randomisation, the camera perturbation laws, the number of parallel runs, the horizon and
the seed. It is applied over the run's own config, so a checkpoint is evaluated with its training
settings wherever the protocol says nothing (observation layout, action delay, backbone, ...).

- "paper" (default): the paper's Results section: 256 runs over 25 procedural tiles of hurdles,
  steps, gaps and parkours (0.25 each, difficulty U(0, 1) per tile), 1500 control steps, "trained
  and tested under the same domain-randomized conditions": pushes U(0, 0.5) m/s every 8 s, friction,
  added mass, CoM offset and motor strength on with the training ranges, ego pitch U(−5, 5)°, exo
  roll/pitch/yaw U(−5, 5)°, the paper's dropout and sphere laws.
- "reference": the released code's scripts/evaluate.py (extreme_parkour_facts.md §9–10): the same
  grid with the camera-mode tile settings that apply to it (10 cm raster, goals and obstacle bands
  within y ±0.1 m), pushes every 6 s, mass and CoM randomisation off, friction and motor strength on,
  ego pitch U(0, 1)°, and the reference's dropout toggle law and sphere law. The reference's terrain
  roughness has no counterpart here (the tiles are exact boxes).

Counting: as the reference's evaluate.py, every episode that finishes within the horizon counts and
the ones still running at its end are left out. With 20 s episodes and 1500 steps (30 s) the
second episodes that finish in time are mostly early falls, which lowers TSR and MXD against a
first-episode-only count; the numbers are comparable with the reference's, not with a
first-episode protocol.

An evaluation mode then picks the remote-camera condition of one table cell: RD mode ("off",
"rd" = random dropout, "full" = never connected; remote-camera students only) and R_s^e, the radius
of the exo camera's displacement sphere, with position and angles resampled at every depth frame.
"""

from dataclasses import asdict, dataclass, field

from legged_gym.sim.randomization import DomainRandCfg

# RD mode of the CLI and tables → `depth.dropout_mode` of the student env.
RD_MODES = {"off": "off", "rd": "random", "full": "full"}
DOMAIN_RAND_KEYS = tuple(DomainRandCfg.__dataclass_fields__)


@dataclass(frozen=True)
class Protocol:
    """What one protocol fixes for every model it evaluates (defaults: the paper's)."""

    name: str
    num_envs: int = 256
    steps: int = 1500  # control steps (50 Hz): 30 s, 1.5 episodes of 20 s
    seed: int = 1
    terrain_preset: str = "eval"
    horizontal_scale: float | None = None  # None: the preset's (5 cm)
    y_range: tuple | None = None  # None: the preset's
    # Domain randomisation: the training's (the paper's) unless a protocol says otherwise.
    randomization: DomainRandCfg = field(default_factory=DomainRandCfg)
    # Cameras (students only).
    ego_pitch_range_deg: tuple = (-5.0, 5.0)
    exo_angle_noise_deg: float = 5.0
    exo_angle_law: str = "paper"
    dropout_law: str = "paper"
    sphere_law: str = "paper"

    def domain_rand(self) -> dict:
        """The `domain_rand` config values this protocol sets."""
        return asdict(self.randomization)


PROTOCOLS = {
    "paper": Protocol("paper"),
    "reference": Protocol(
        "reference", horizontal_scale=0.1, y_range=(-0.1, 0.1),
        randomization=DomainRandCfg(push_interval_s=6.0, randomize_base_mass=False, randomize_base_com=False),
        ego_pitch_range_deg=(0.0, 1.0),
        exo_angle_law="reference", dropout_law="reference", sphere_law="reference",
    ),
}
# --quick: the same code path with CPU-sized numbers.
QUICK = {"num_envs": 8, "steps": 60}


def get_protocol(name) -> Protocol:
    """The named protocol; a Protocol passes through (a variant built by the caller, e.g. an ablation)."""
    if isinstance(name, Protocol):
        return name
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol '{name}'; choose from {sorted(PROTOCOLS)}")
    return PROTOCOLS[name]


def has_remote_camera(env_cfg) -> bool:
    """A student env whose policy sees the exo camera (combined or remote-only vision)."""
    depth = getattr(env_cfg, "depth", None)
    return depth is not None and depth.cameras in ("both", "exo")


def apply_protocol(env_cfg, protocol: Protocol, num_envs: int | None = None, seed: int | None = None):
    """Set the protocol's terrain, randomisation, camera laws, env count and seed on env_cfg (in place)."""
    env_cfg.env.num_envs = protocol.num_envs if num_envs is None else num_envs
    env_cfg.seed = protocol.seed if seed is None else seed
    t = env_cfg.terrain
    t.preset, t.curriculum = protocol.terrain_preset, False
    t.horizontal_scale, t.y_range = protocol.horizontal_scale, protocol.y_range
    t.num_rows = t.num_cols = None  # the preset's 5 × 5
    t.only_type = t.difficulty = None  # the evaluation's type mix at random difficulty
    for key, value in protocol.domain_rand().items():
        setattr(env_cfg.domain_rand, key, value)
    depth = getattr(env_cfg, "depth", None)
    if depth is not None:
        depth.ego_pitch_range_deg = protocol.ego_pitch_range_deg
        depth.exo_angle_noise_deg, depth.exo_angle_law = protocol.exo_angle_noise_deg, protocol.exo_angle_law
        depth.dropout_law, depth.sphere_law = protocol.dropout_law, protocol.sphere_law
    return env_cfg


def apply_eval_mode(env_cfg, rd_mode="off", rs=None):
    """Set the remote-camera condition on env_cfg (in place): RD mode and R_s^e (None: the run's own).
    Either may be a tuple, one value per equal block of worlds (legged_gym/sensors/world_blocks.py):
    one env then evaluates every block's condition at once.

    Raises ValueError for a condition the model cannot have: RD or R_s^e without a remote camera
    (the teacher, the onboard-only baseline).
    """
    per_block_modes = isinstance(rd_mode, (list, tuple))
    modes = tuple(rd_mode) if per_block_modes else (rd_mode,)
    if not modes or any(m not in RD_MODES for m in modes):
        raise ValueError(f"unknown RD mode {rd_mode!r}; choose from {list(RD_MODES)}")
    if not has_remote_camera(env_cfg):
        if set(modes) != {"off"} or rs is not None:
            raise ValueError(f"RD mode {rd_mode!r} and R_s^e need a remote camera; this model has none")
        return env_cfg
    depth = env_cfg.depth
    dropout_modes = tuple(RD_MODES[m] for m in modes)
    depth.dropout_mode = dropout_modes if per_block_modes else dropout_modes[0]
    if rs is not None:
        per_block_radii = isinstance(rs, (list, tuple))
        radii = tuple(map(float, rs)) if per_block_radii else (float(rs),)
        if not radii or min(radii) < 0:
            raise ValueError(f"R_s^e must be >= 0 m, got {rs}")
        depth.sphere_radius = radii if per_block_radii else radii[0]
    depth.exo_resample = "frame"  # position and angles drawn anew at every depth frame
    return env_cfg


def eval_settings(env_cfg) -> dict:
    """The settings an evaluation ran with, as recorded in its results."""
    t, dr = env_cfg.terrain, env_cfg.domain_rand
    out = {"terrain_preset": t.preset, "horizontal_scale": t.horizontal_scale, "y_range": t.y_range,
           "curriculum": t.curriculum, "only_type": t.only_type, "difficulty": t.difficulty,
           "num_envs": env_cfg.env.num_envs,
           "seed": env_cfg.seed, "episode_length_s": env_cfg.env.episode_length_s,
           "domain_rand": {k: getattr(dr, k) for k in DOMAIN_RAND_KEYS}}
    depth = getattr(env_cfg, "depth", None)
    if depth is not None:
        out["depth"] = {k: getattr(depth, k) for k in (
            "cameras", "dropout_mode", "dropout_law", "sphere_radius", "sphere_law", "exo_resample",
            "ego_pitch_range_deg", "exo_angle_noise_deg", "exo_angle_law", "use_remote_flag")}
    return out
