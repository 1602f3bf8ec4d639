"""Camera pose perturbations: the drone-carried exo camera (position in a sphere, roll/pitch/yaw) and
the ego camera's mounting pitch, written per world into MuJoCo Warp's batched camera fields.

Why through the model fields: the renderer reads `d.cam_xpos` / `d.cam_xmat`, which MuJoCo Warp's
`camlight` recomputes from `m.cam_*` in every forward pass. Writing the per-world fields once per
resample therefore moves the camera for the renderer and for anything else that reads the camera.
- exo (`mode="track"` on the base): cam_xpos = base position + `cam_pos0[w, exo]` (a world-frame
  offset), cam_xmat = `cam_mat0[w, exo]` (a world orientation). The camera follows the robot's
  position but never its rotation, like a drone holding station above it.
- ego (FIXED on the base): cam_xmat = base orientation · `cam_quat[w, ego]`.

Sampling is batched over worlds; resamples are masked `torch.where` writes so unmasked worlds keep
their values bit for bit and nothing syncs with the host.
"""

import math
from dataclasses import dataclass

import torch

from legged_gym.sensors.world_blocks import block_of_world, block_values
from legged_gym.utils.math import quat_from_euler_xyz, quat_to_mat


def sample_sphere_offsets(n: int, radius, law: str = "paper", generator=None, device="cpu") -> torch.Tensor:
    """(n, 3) displacements z of the exo camera around its nominal position; `radius` R in m, a float
    or an (n, 1) tensor of per-world radii.

    "paper" (eq. in the paper, Press et al. 21.5.11): z = R·cbrt(U)·X/‖X‖, X ~ N(0, I₃), U ~ U(0, 1):
    uniform in the ball of radius R (radius CDF (r/R)³).
    "reference" (the released code): z = cbrt(U(0, R))·X/‖X‖: radius CDF r³/R on [0, R^(1/3)], so the
    maximum radius is R^(1/3) (0.46 m for R = 0.1, 0.79 m for R = 0.5), not R.
    R = 0 gives exact zeros under both laws.
    """
    x = torch.randn(n, 3, generator=generator, device=device)
    direction = x / x.norm(dim=1, keepdim=True).clamp(min=1e-12)
    u = torch.rand(n, 1, generator=generator, device=device)
    if law == "paper":
        r = radius * torch.pow(u, 1.0 / 3.0)
    elif law == "reference":
        r = torch.pow(radius * u, 1.0 / 3.0)
    else:
        raise ValueError(f"sphere law must be 'paper' or 'reference', got {law!r}")
    return r * direction


def mean_offset_norm(radius: float, law: str = "paper") -> float:
    """E‖z‖ of sample_sphere_offsets, in m: the camera's mean actual displacement, which puts the two
    laws on one scale. Both draw the radius as cbrt of a uniform (E[cbrt(U)] = 3/4): 3R/4 under
    "paper", 3·R^(1/3)/4 under "reference" (0.35 m for R = 0.1)."""
    if law == "paper":
        return 0.75 * radius
    if law == "reference":
        return 0.75 * radius ** (1.0 / 3.0)
    raise ValueError(f"sphere law must be 'paper' or 'reference', got {law!r}")


def world_radii(sphere_radius, num_worlds: int, device) -> torch.Tensor:
    """(num_worlds, 1) R_s per world: one radius for all, or G radii over G equal blocks (world_blocks)."""
    radii = block_values(sphere_radius, num_worlds, "sphere_radius")
    if min(radii) < 0:
        raise ValueError(f"sphere_radius: {sphere_radius!r} must be ≥ 0 m")
    block = block_of_world(len(radii), num_worlds, device)
    return torch.tensor([float(r) for r in radii], device=device)[block].unsqueeze(1)


def _rot_x(a):
    c, s, o, z = torch.cos(a), torch.sin(a), torch.ones_like(a), torch.zeros_like(a)
    return torch.stack([o, z, z, z, c, -s, z, s, c], dim=-1).reshape(*a.shape, 3, 3)


def _rot_z(a):
    c, s, o, z = torch.cos(a), torch.sin(a), torch.ones_like(a), torch.zeros_like(a)
    return torch.stack([c, -s, z, s, c, z, z, z, o], dim=-1).reshape(*a.shape, 3, 3)


def exo_rotation(nominal: torch.Tensor, rpy: torch.Tensor, law: str = "paper") -> torch.Tensor:
    """World orientation (N, 3, 3) of the exo camera (MuJoCo camera frame: x right, y up, −z view).

    "paper": R = Rz(ψ)·Ry(θ)·Rx(φ)·R_nom: the drone's roll φ, pitch θ, yaw ψ about the WORLD x, y, z
      axes (applied in that order) composed on the left of the nominal look-down rotation. Roll tilts
      the view sideways (optical axis (0, sin φ, −cos φ)), pitch fore/aft ((−sin θ, 0, −cos θ)), yaw
      spins the image about the vertical.
    "reference": the released Isaac Gym code's euler ZYX (ψ, 90°+θ, φ) in Isaac's camera axes
      (x view, y left, z up), which is R = Rz(ψ)·R_nom·Rx_cam(−θ)·Rz_cam(−φ) in MuJoCo's camera axes:
      θ tilts the view fore/aft, but φ spins the image about the optical axis, i.e. (at nominal) about
      the same vertical axis as ψ. Nothing tilts the view sideways.
    `rpy` is (N, 3) = (φ, θ, ψ) in radians; `nominal` (3, 3).
    """
    roll, pitch, yaw = rpy.unbind(-1)
    if law == "paper":
        return quat_to_mat(quat_from_euler_xyz(roll, pitch, yaw)) @ nominal
    if law == "reference":
        return _rot_z(yaw) @ nominal @ _rot_x(-pitch) @ _rot_z(-roll)
    raise ValueError(f"angle law must be 'paper' or 'reference', got {law!r}")


def _uniform(shape, low, high, generator, device):
    return low + (high - low) * torch.rand(shape, generator=generator, device=device)


@dataclass
class ExoCameraCfg:
    offset: tuple = (0.27, 0.0, 1.03)  # nominal world-frame offset from the base (1 m above the ego camera)
    angle_range_deg: tuple = (5.0, 5.0, 5.0)  # roll, pitch, yaw ~ U(−a, a) each
    angle_law: str = "paper"  # "paper" | "reference", see exo_rotation
    # R_s (m); the paper trains R_s ∈ {0.0, 0.1, ..., 0.5}. A tuple of G radii splits the worlds into G
    # equal consecutive blocks, block g at radii[g]: one env evaluates a model at G radii at once.
    sphere_radius: float | tuple = 0.0
    sphere_law: str = "paper"  # "paper" | "reference", see sample_sphere_offsets
    # "frame": a new pose at every depth frame; "episode": one per episode; "run": one per world for the
    # whole run, drawn at creation (the released code's --third_person_fixed).
    resample: str = "frame"


class ExoCameraPose:
    """Per-world pose of the exo camera: `offset` (N, 3) world frame, `rpy` (N, 3), `rotation` (N, 3, 3).

    The nominal look-down orientation is the compiled model's (`mjm.cam_mat0` of the exo camera: view
    −z world, image up +x world); the nominal offset is `cfg.offset`.
    """

    def __init__(self, sim, camera_id: int, cfg: ExoCameraCfg, generator: torch.Generator):
        if cfg.resample not in ("frame", "episode", "run"):
            raise ValueError(f"resample must be 'frame', 'episode' or 'run', got {cfg.resample!r}")
        self.sim, self.cam, self.cfg, self.gen = sim, camera_id, cfg, generator
        n, dev = sim.num_worlds, sim.device
        self.radius = world_radii(cfg.sphere_radius, n, dev)
        self.nominal_offset = torch.tensor(cfg.offset, dtype=torch.float32, device=dev)
        # From the compiled model, not the (possibly already perturbed) batched field.
        nominal = torch.as_tensor(sim.mjm.cam_mat0[camera_id], dtype=torch.float32, device=dev)
        self.nominal_rotation = nominal.view(3, 3)
        self.offset = self.nominal_offset.expand(n, 3).clone()
        self.rpy = torch.zeros(n, 3, device=dev)
        self.rotation = self.nominal_rotation.expand(n, 3, 3).clone()
        self._limits = torch.tensor([math.radians(a) for a in cfg.angle_range_deg], device=dev)
        self._everyone = torch.ones(n, dtype=torch.bool, device=dev)
        if cfg.resample == "run":
            self.resample(self._everyone)
        else:
            self.write()

    def resample(self, mask: torch.Tensor):
        """New offset and angles for the masked worlds, then write every world's pose to the model."""
        c, n, dev = self.cfg, self.sim.num_worlds, self.sim.device
        rpy = self._limits * (2.0 * torch.rand(n, 3, generator=self.gen, device=dev) - 1.0)
        offset = self.nominal_offset + sample_sphere_offsets(n, self.radius, c.sphere_law, self.gen, dev)
        m = mask.unsqueeze(1)
        self.rpy = torch.where(m, rpy, self.rpy)
        self.offset = torch.where(m, offset, self.offset)
        self.rotation = exo_rotation(self.nominal_rotation, self.rpy, c.angle_law)
        self.write()

    def set_radius(self, radius: float):
        """R_s = `radius` m for every world (the web viewer's control, live): in place, so a captured
        env step reads it, and every world draws a new pose now, whatever the resample mode."""
        if not 0.0 <= radius < float("inf"):
            raise ValueError(f"sphere_radius: {radius!r} must be ≥ 0 m")
        self.radius.fill_(radius)
        self.cfg.sphere_radius = radius
        self.resample(self._everyone)

    def write(self):
        self.sim.cam_pos0[:, self.cam] = self.offset
        self.sim.cam_mat0[:, self.cam] = self.rotation

    def reset(self, mask: torch.Tensor):
        """Episode start of the masked worlds: a new pose in "episode" mode. In "frame" mode every
        world draws one before each rendered frame anyway, so a draw here would never be seen."""
        if self.cfg.resample == "episode":
            self.resample(mask)

    def on_frame(self):
        """Before rendering a depth frame: every world draws a new pose in "frame" mode."""
        if self.cfg.resample == "frame":
            self.resample(self._everyone)


@dataclass
class EgoCameraCfg:
    pitch_range_deg: tuple = (-5.0, 5.0)  # U(lo, hi) per world per episode; positive = looking more downward


class EgoCameraPitch:
    """Per-world mounting pitch of the ego camera: cam_quat = q_y(θ)⊗q_nom in the base frame.

    A positive rotation about the base's +y axis turns its +x (the view direction) towards −z, so
    positive θ looks down, as the baseline's convention.
    """

    def __init__(self, sim, camera_id: int, cfg: EgoCameraCfg, generator: torch.Generator):
        self.sim, self.cam, self.cfg, self.gen = sim, camera_id, cfg, generator
        n, dev = sim.num_worlds, sim.device
        w, x, y, z = torch.as_tensor(sim.mjm.cam_quat[camera_id], dtype=torch.float32, device=dev)
        # (cos θ/2, 0, sin θ/2, 0) ⊗ q_nom = cos θ/2 · q_nom + sin θ/2 · (−y, z, w, −x)
        self.nominal_quat = torch.stack([w, x, y, z])
        self._turned_quat = torch.stack([-y, z, w, -x])
        self.pitch = torch.zeros(n, device=dev)
        self.write()

    def resample(self, mask: torch.Tensor):
        lo, hi = (math.radians(a) for a in self.cfg.pitch_range_deg)
        n, dev = self.sim.num_worlds, self.sim.device
        self.pitch = torch.where(mask, _uniform(n, lo, hi, self.gen, dev), self.pitch)
        self.write()

    def write(self):
        half = (0.5 * self.pitch).unsqueeze(1)
        self.sim.cam_quat[:, self.cam] = torch.cos(half) * self.nominal_quat + torch.sin(half) * self._turned_quat

    def reset(self, mask: torch.Tensor):
        self.resample(mask)
