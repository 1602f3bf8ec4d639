"""MuJoCo Warp simulation of `num_worlds` worlds, exposed to torch through zero-copy views.

One `step()` is one control step: `decimation` physics steps plus the per-body contact forces,
captured as a single CUDA graph on the GPU. The PD law runs inside MuJoCo as position
actuators whose per-world gains carry the motor-strength randomisation, so no torch work is
needed between physics substeps (see legged_gym/sim/README.md for the measurement).
"""

from dataclasses import dataclass

import mujoco
import mujoco_warp as mjw
import torch
import warp as wp

from legged_gym.sim.contacts import body_contact_forces

wp.config.log_level = wp.LOG_WARNING  # one line per kernel module load drowns the training output

# Overflows after which a world's physics can no longer be trusted: its contacts or constraint
# rows were cut. Solver iteration limits are not among them (the step is still valid).
FATAL_OVERFLOWS = int(
    mjw.OverflowType.NEFC
    | mjw.OverflowType.NJMAX_NNZ
    | mjw.OverflowType.BROADPHASE
    | mjw.OverflowType.NARROWPHASE
    | mjw.OverflowType.CCD
)

# Model fields that every world holds its own copy of (domain randomisation, terrain, cameras).
BATCHED_MODEL_FIELDS = (
    "geom_friction",
    "geom_size",
    "geom_aabb",
    "geom_rbound",
    "body_mass",
    "body_ipos",
    "body_subtreemass",
    "actuator_gainprm",
    "actuator_biasprm",
    "cam_quat",
    "cam_pos0",
    "cam_mat0",
)


@dataclass
class SimCfg:
    dt: float = 0.005  # 200 Hz physics
    decimation: int = 4  # 50 Hz control
    nconmax: int = 32  # expected contacts per world (pool = nconmax * num_worlds)
    njmax: int = 128  # constraint rows per world (elliptic condim-3 contact = 3 rows)
    use_cuda_graph: bool = True
    max_qvel: float = 1e3  # a world moving faster than this has diverged


def warp_device(device: str) -> str:
    dev = torch.device(device)
    if dev.type == "cuda":
        return f"cuda:{dev.index if dev.index is not None else torch.cuda.current_device()}"
    return "cpu"


class WarpSim:
    """MJWarp model + data for many worlds with torch views of the state and batched fields."""

    def __init__(self, mjm: mujoco.MjModel, num_worlds: int, device: str, cfg: SimCfg):
        self.cfg = cfg
        self.mjm = mjm
        self.num_worlds = num_worlds
        self.device = torch.device(device)
        self.wp_device = wp.get_device(warp_device(device))
        mjm.opt.timestep = cfg.dt
        with wp.ScopedDevice(self.wp_device):
            self.m = mjw.put_model(mjm, batch_sizes={f: num_worlds for f in BATCHED_MODEL_FIELDS})
            self.m.opt.warn_overflow = 0  # counted on the device instead of printed
            self.d = mjw.make_data(mjm, nworld=num_worlds, nconmax=cfg.nconmax, njmax=cfg.njmax)
            self._body_force_wp = wp.zeros((num_worlds, mjm.nbody), dtype=wp.vec3)
            wp.synchronize_device(self.wp_device)  # uploads done before torch touches the views
        self._make_views()
        self._graph = None
        self._torch_stream = None
        if self.wp_device.is_cuda and cfg.use_cuda_graph:
            self._capture()

    # ---- torch views (zero copy) -------------------------------------------------------------
    def _make_views(self):
        t = wp.to_torch
        d, m = self.d, self.m
        self.qpos = t(d.qpos)
        self.qvel = t(d.qvel)
        self.ctrl = t(d.ctrl)
        self.qacc_warmstart = t(d.qacc_warmstart)
        self.time = t(d.time)
        self.xpos = t(d.xpos)
        self.xquat = t(d.xquat)
        self.geom_xpos = t(d.geom_xpos)
        self.geom_xmat = t(d.geom_xmat)
        self.actuator_force = t(d.actuator_force)
        self.overflow = t(d.overflow)
        self.body_contact_force = t(self._body_force_wp)
        self.geom_friction = t(m.geom_friction)
        self.geom_size = t(m.geom_size)
        self.geom_aabb = t(m.geom_aabb)
        self.geom_rbound = t(m.geom_rbound)
        self.body_mass = t(m.body_mass)
        self.body_ipos = t(m.body_ipos)
        self.body_subtreemass = t(m.body_subtreemass)
        self.actuator_gainprm = t(m.actuator_gainprm)
        self.actuator_biasprm = t(m.actuator_biasprm)
        self.cam_quat = t(m.cam_quat)
        self.cam_pos0 = t(m.cam_pos0)
        self.cam_mat0 = t(m.cam_mat0)

    # ---- stepping --------------------------------------------------------------------------
    def _physics(self):
        for _ in range(self.cfg.decimation):
            mjw.step(self.m, self.d)
        body_contact_forces(self.m, self.d, self._body_force_wp)

    def _capture(self):
        with wp.ScopedDevice(self.wp_device):
            self._physics()  # compiles and loads every kernel before capture
            wp.synchronize_device(self.wp_device)
            with wp.ScopedCapture() as capture:
                self._physics()
        self._graph = capture.graph

    def on_torch_stream(self):
        """Context in which Warp launches are ordered with torch's work on the same device."""
        if not self.wp_device.is_cuda:
            return wp.ScopedDevice(self.wp_device)
        return wp.ScopedStream(wp.stream_from_torch(torch.cuda.current_stream(self.device)))

    def step(self):
        """Advance every world by one control step (decimation physics steps)."""
        with self.on_torch_stream():
            if self._graph is not None:
                wp.capture_launch(self._graph)
            else:
                self._physics()

    def forward(self):
        """Recompute positions, contacts and forces from the current state without advancing."""
        with self.on_torch_stream():
            mjw.forward(self.m, self.d)
            body_contact_forces(self.m, self.d, self._body_force_wp)

    # ---- health and reset ------------------------------------------------------------------
    def unhealthy_worlds(self) -> torch.Tensor:
        """Worlds with NaN/inf or diverged state, or whose contact/constraint buffers overflowed."""
        bad = ~torch.isfinite(self.qpos).all(dim=1) | ~torch.isfinite(self.qvel).all(dim=1)
        bad |= self.qvel.abs().amax(dim=1) > self.cfg.max_qvel
        bad |= (self.overflow & FATAL_OVERFLOWS) != 0
        return bad

    def reset_worlds(self, mask: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor):
        """Write a new state into the masked worlds only; the others are untouched bit for bit.

        Masked `torch.where` writes (no index lists, no host sync) keep this capturable.
        """
        m = mask.unsqueeze(1)
        self.qpos.copy_(torch.where(m, qpos, self.qpos))
        self.qvel.copy_(torch.where(m, qvel, self.qvel))
        self.qacc_warmstart.copy_(torch.where(m, torch.zeros_like(self.qacc_warmstart), self.qacc_warmstart))
        self.time.copy_(torch.where(mask, torch.zeros_like(self.time), self.time))
        self.overflow.copy_(torch.where(mask, torch.zeros_like(self.overflow), self.overflow))

