"""Domain randomisation through per-world (batched) MuJoCo Warp model fields.

Each parameter is sampled per world when that world resets and written into the model field
that really governs it in the physics, so the randomisation cannot be a label only:
- friction: the terrain geoms' sliding friction. Robot geoms carry 0.4 (below the range) and
  MuJoCo combines two geoms' friction by max, so the terrain value is the contact's value.
- added base mass and CoM offset: `body_mass` / `body_ipos` of the base, with
  `body_subtreemass` of the base and the world updated to match (the CoM computation uses it).
  `body_invweight0`, which only scales constraint softness, keeps the nominal value.
- motor strength s_p, s_d per joint: the position actuators' gains, kp·s_p and kd·s_d.
- pushes: a horizontal velocity kick of uniform direction and magnitude U(0, max).
"""

import math
from dataclasses import dataclass

import torch

from legged_gym.sim.backend import WarpSim


@dataclass
class DomainRandCfg:
    randomize_friction: bool = True
    friction_range: tuple = (0.6, 2.0)
    randomize_base_mass: bool = True
    added_mass_range: tuple = (0.0, 3.0)
    randomize_base_com: bool = True
    com_displacement_range: tuple = (-0.2, 0.2)
    randomize_motor: bool = True
    motor_strength_range: tuple = (0.8, 1.2)
    push_robots: bool = True
    push_interval_s: float = 8.0
    max_push_vel_xy: float = 0.5


class DomainRandomizer:
    """Holds each world's sampled parameters and writes them into the simulator's model.

    The parameters live in one (N, 29) tensor in the order of the privileged observation (added
    mass, CoM offset (3), friction, s_p (12), s_d (12)), so that a reset draws them in one call and
    the observation reads them in one op; `friction`, `added_mass`, `com_offset`, `kp_scale` and
    `kd_scale` are views of its columns. A parameter that is not randomised is drawn from the
    one-point range of its nominal value.
    """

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
        c = cfg
        ranges = ([c.added_mass_range if c.randomize_base_mass else (0.0, 0.0)]
                  + [c.com_displacement_range if c.randomize_base_com else (0.0, 0.0)] * 3
                  + [c.friction_range if c.randomize_friction else (1.0, 1.0)]
                  + [c.motor_strength_range if c.randomize_motor else (1.0, 1.0)] * (2 * nu))
        self.low, high = torch.tensor(ranges, device=dev).T
        self.span = high - self.low
        self.params = torch.tensor([0.0] * 4 + [1.0] * (1 + 2 * nu), device=dev).repeat(n, 1)
        self.added_mass, self.com_offset, self.friction = self.params[:, 0], self.params[:, 1:4], self.params[:, 4]
        self.kp_scale, self.kd_scale = self.params[:, 5:5 + nu], self.params[:, 5 + nu:]
        self._privileged_offset = torch.tensor([0.0] * 5 + [1.0] * (2 * nu), device=dev)

    def resample(self, mask: torch.Tensor):
        """Draw new parameters for the masked worlds and write every world's values to the model."""
        draw = self.low + self.span * torch.rand(self.params.shape, generator=self.gen, device=self.params.device)
        self.params.copy_(torch.where(mask.unsqueeze(1), draw, self.params))
        self.apply()

    def apply(self):
        sim = self.sim
        sim.geom_friction[:, self.terrain_geom_ids, 0] = self.friction.unsqueeze(1)
        sim.body_mass[:, self.base] = self.nominal_base_mass + self.added_mass
        sim.body_subtreemass[:] = self.nominal_subtreemass
        sim.body_subtreemass[:, self.mass_carriers] += self.added_mass.unsqueeze(1)
        sim.body_ipos[:, self.base] = self.nominal_base_ipos + self.com_offset
        kp = self.nominal_kp * self.kp_scale
        sim.actuator_gainprm[:, :, 0] = kp
        sim.actuator_biasprm[:, :, 1] = -kp
        sim.actuator_biasprm[:, :, 2] = -self.nominal_kd * self.kd_scale

    def push_velocity(self) -> torch.Tensor:
        """Horizontal kick per world: uniform direction, magnitude U(0, max_push_vel_xy)."""
        n, dev = self.sim.num_worlds, self.sim.device
        angle = 2 * math.pi * torch.rand(n, generator=self.gen, device=dev)
        speed = self.cfg.max_push_vel_xy * torch.rand(n, generator=self.gen, device=dev)
        return torch.stack([speed * torch.cos(angle), speed * torch.sin(angle)], dim=1)

    def privileged_params(self) -> torch.Tensor:
        """(N, 29): added mass, CoM offset (3), friction, s_p − 1 (12), s_d − 1 (12), as the baseline."""
        return self.params - self._privileged_offset
