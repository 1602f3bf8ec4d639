"""Domain randomisation through per-world (batched) MuJoCo Warp model fields.

Each parameter is sampled per world when that world resets and written into the model field
that really governs it in the physics, so the randomisation cannot be a label only:
- friction: the terrain geoms' sliding friction. Robot geoms carry 0.4 (below the range) and
  MuJoCo combines two geoms' friction by max, so the terrain value is the contact's value. What the
  drawn coefficient μ means is `friction_law`'s: "contact", μ is the contact's friction; "average",
  μ is the robot's material, as Isaac Gym draws it, and the contact's is PhysX's default combination,
  the mean of μ and the terrain material's TERRAIN_FRICTION: (μ + 1)/2, 0.8–1.5 for μ in 0.6–2.0. The
  privileged observation carries μ either way, as the baseline's carries the robot's coefficient.
- added base mass and CoM offset: `body_mass` / `body_ipos` of the base, with
  `body_subtreemass` of the base and the world updated to match (the CoM computation uses it).
  `body_invweight0`, which only scales constraint softness, keeps the nominal value.
- motor strength s_p, s_d per joint: the position actuators' gains, kp·s_p and kd·s_d.
- pushes: "add" (the paper's "external velocity perturbations"): a horizontal kick of uniform
  direction and magnitude U(0, max) added to the base velocity; "set" (the released code): the base's
  horizontal velocity replaced by U(−max, max) per axis.
"""

import math
from dataclasses import dataclass

import torch

from legged_gym.sim.backend import WarpSim

FRICTION_LAWS = ("contact", "average")
# The terrain's material under "average": legged_gym's terrain static and dynamic friction.
TERRAIN_FRICTION = 1.0


@dataclass
class DomainRandCfg:
    randomize_friction: bool = True
    friction_range: tuple = (0.6, 2.0)
    friction_law: str = "contact"  # "contact" | "average", see the module docstring
    randomize_base_mass: bool = True
    added_mass_range: tuple = (0.0, 3.0)
    randomize_base_com: bool = True
    com_displacement_range: tuple = (-0.2, 0.2)
    randomize_motor: bool = True
    motor_strength_range: tuple = (0.8, 1.2)
    push_robots: bool = True
    push_interval_s: float = 8.0
    max_push_vel_xy: float = 0.5
    push_mode: str = "add"  # "add" | "set", see the module docstring
    resample: str = "episode"  # "episode" | "run", see DomainRandomizer.reset

    def __post_init__(self):
        self.check()

    def check(self):
        """ValueError for a mode this randomiser does not have."""
        if self.push_mode not in ("add", "set"):
            raise ValueError(f"push_mode must be 'add' or 'set', got {self.push_mode!r}")
        if self.friction_law not in FRICTION_LAWS:
            raise ValueError(f"friction_law must be one of {FRICTION_LAWS}, got {self.friction_law!r}")
        if self.resample not in ("episode", "run"):
            raise ValueError(f"resample must be 'episode' or 'run', got {self.resample!r}")


def _uniform(shape, low, high, generator, device):
    return low + (high - low) * torch.rand(shape, generator=generator, device=device)


class DomainRandomizer:
    """Holds each world's sampled parameters and writes them into the simulator's model."""

    def __init__(self, sim: WarpSim, cfg: DomainRandCfg, terrain_geom_ids, base_body_id: int, generator):
        self.sim, self.cfg, self.gen = sim, cfg, generator
        n, dev = sim.num_worlds, sim.device
        self.terrain_geom_ids = torch.as_tensor(terrain_geom_ids, device=dev, dtype=torch.long)
        self.base = base_body_id
        self.nominal_kp = sim.actuator_gainprm[0, :, 0].clone()
        self.nominal_kd = -sim.actuator_biasprm[0, :, 2].clone()
        self.nominal_base_mass = sim.body_mass[0, base_body_id].clone()
        self.nominal_base_ipos = sim.body_ipos[0, base_body_id].clone()
        self.nominal_subtreemass = sim.body_subtreemass[0].clone()
        # The world body and the base are the bodies whose subtree holds the base.
        self.mass_carriers = torch.tensor([0, base_body_id], device=dev)
        nu = sim.actuator_gainprm.shape[1]
        self.friction = torch.ones(n, device=dev)
        self.added_mass = torch.zeros(n, device=dev)
        self.com_offset = torch.zeros(n, 3, device=dev)
        self.kp_scale = torch.ones(n, nu, device=dev)
        self.kd_scale = torch.ones(n, nu, device=dev)

    def reset(self, mask: torch.Tensor, initial: bool):
        """At an env reset: new parameters for the masked worlds at every reset ("episode", as we train),
        or only at the env's first ("run": each world keeps its draw, as the released code, which draws
        them when it creates the envs)."""
        if initial or self.cfg.resample == "episode":
            self.resample(mask)

    def resample(self, mask: torch.Tensor):
        """Draw new parameters for the masked worlds and write every world's values to the model."""
        c, n, dev, g = self.cfg, self.sim.num_worlds, self.sim.device, self.gen
        nu = self.kp_scale.shape[1]
        m1, m2 = mask, mask.unsqueeze(1)
        if c.randomize_friction:
            self.friction = torch.where(m1, _uniform(n, *c.friction_range, g, dev), self.friction)
        if c.randomize_base_mass:
            self.added_mass = torch.where(m1, _uniform(n, *c.added_mass_range, g, dev), self.added_mass)
        if c.randomize_base_com:
            self.com_offset = torch.where(m2, _uniform((n, 3), *c.com_displacement_range, g, dev), self.com_offset)
        if c.randomize_motor:
            self.kp_scale = torch.where(m2, _uniform((n, nu), *c.motor_strength_range, g, dev), self.kp_scale)
            self.kd_scale = torch.where(m2, _uniform((n, nu), *c.motor_strength_range, g, dev), self.kd_scale)
        self.apply()

    def contact_friction(self) -> torch.Tensor:
        """(N,) the sliding friction of each world's robot-terrain contacts under `friction_law`."""
        if self.cfg.friction_law == "average":
            return 0.5 * (self.friction + TERRAIN_FRICTION)
        return self.friction

    def apply(self):
        sim = self.sim
        sim.geom_friction[:, self.terrain_geom_ids, 0] = self.contact_friction().unsqueeze(1)
        sim.body_mass[:, self.base] = self.nominal_base_mass + self.added_mass
        sim.body_subtreemass[:] = self.nominal_subtreemass
        sim.body_subtreemass[:, self.mass_carriers] += self.added_mass.unsqueeze(1)
        sim.body_ipos[:, self.base] = self.nominal_base_ipos + self.com_offset
        kp = self.nominal_kp * self.kp_scale
        sim.actuator_gainprm[:, :, 0] = kp
        sim.actuator_biasprm[:, :, 1] = -kp
        sim.actuator_biasprm[:, :, 2] = -self.nominal_kd * self.kd_scale

    def pushed_velocity(self, velocity_xy: torch.Tensor) -> torch.Tensor:
        """(N, 2) base velocity after a push of every world, by `push_mode` (module docstring)."""
        n, dev, top = self.sim.num_worlds, self.sim.device, self.cfg.max_push_vel_xy
        if self.cfg.push_mode == "set":
            return _uniform((n, 2), -top, top, self.gen, dev)
        angle = _uniform(n, 0.0, 2 * math.pi, self.gen, dev)
        speed = _uniform(n, 0.0, top, self.gen, dev)
        return velocity_xy + torch.stack([speed * torch.cos(angle), speed * torch.sin(angle)], dim=1)

    def privileged_params(self) -> torch.Tensor:
        """(N, 29): added mass, CoM offset (3), friction, s_p − 1 (12), s_d − 1 (12), as the baseline."""
        return torch.cat(
            [self.added_mass.unsqueeze(1), self.com_offset, self.friction.unsqueeze(1), self.kp_scale - 1,
             self.kd_scale - 1],
            dim=1,
        )
