"""Depth images of the ego and exo cameras of every world, rendered by MuJoCo Warp's ray tracer, processed
as the baseline (Extreme Parkour) processes its RealSense images, and delivered at 10 Hz with 20 ms latency.

Why one render context for both cameras: MuJoCo Warp renders all active cameras of all worlds in
one kernel launch over (world, ray), so a second context would only double the launches and the BVH.

Conventions (checked in tests/test_sensors.py):
- MuJoCo Warp writes PLANAR depth (the hit distance projected on the optical axis, i.e. the camera-z
  depth a RealSense reports), so a wall facing the camera reads one value across the image.
- A ray that hits nothing within the far plane (set at D_max: `DepthSensor`) is written as 0.0; it is
  read as far (D_max) here, as a RealSense's invalid pixels beyond range are clipped to far by the baseline.
- Image row 0 is the top of the image, column 0 its left (MuJoCo camera x right, y up).

Processing (`process_depth`): raw (60, 106) → misses to D_max → clip [D_min, D_max] = [0, 3] m → crop
rows [:-2], columns [4:-4] (58 × 98) → bicubic resize to 58 × 87 (H × W) → clip again (bicubic
overshoots) → D' = (D − D_min)/(D_max − D_min) − 0.5 ∈ [−0.5, 0.5].
"""

import math
from dataclasses import dataclass

import mujoco
import mujoco_warp as mjw
import torch
import torch.nn.functional as F
import warp as wp

from legged_gym.sensors.dropout import RemoteDropout
from legged_gym.sensors.frame_buffer import DelayedFrameBuffer

# The render's far plane sits this factor beyond d_max, so float32 rounding of MuJoCo's relative zfar never
# turns a hit just inside d_max into a miss: the processed images are bit for bit those of an unlimited plane.
FAR_PLANE_MARGIN = 1.0 + 1e-5


@dataclass
class DepthCameraCfg:
    width: int = 106
    height: int = 60
    hfov_deg: float = 87.0  # D435i depth; the model's fovy must match: 2·atan(tan(hfov/2)·H/W) = 56.4849°
    d_min: float = 0.0  # m
    d_max: float = 3.0  # m (the multi-view paper; Extreme Parkour used 2 m)
    crop: tuple = (0, 2, 4, 4)  # rows off the top, bottom; columns off the left, right ([:-2, 4:-4])
    resize: tuple = (58, 87)  # (H, W) after the crop
    interpolation: str = "bicubic"  # torch F.interpolate mode: "bicubic" (baseline) or "bilinear"
    enabled_geom_groups: tuple = (0, 1, 2)

    @property
    def fovy_deg(self) -> float:
        return math.degrees(2.0 * math.atan(math.tan(math.radians(self.hfov_deg) / 2.0) * self.height / self.width))


def metric_depth(raw: torch.Tensor, cfg: DepthCameraCfg) -> torch.Tensor:
    """Raw planar depth (…, H, W), 0 = miss → metres clipped to [d_min, d_max], misses at d_max."""
    far = torch.full_like(raw, cfg.d_max)
    return torch.where(raw > 0.0, raw, far).clamp(cfg.d_min, cfg.d_max)


def process_depth(raw: torch.Tensor, cfg: DepthCameraCfg) -> torch.Tensor:
    """Raw planar depth (N, S, H, W) → network input (N, S, *cfg.resize) in [−0.5, 0.5]."""
    top, bottom, left, right = cfg.crop
    h, w = raw.shape[-2:]
    d = metric_depth(raw, cfg)[..., top:h - bottom, left:w - right]
    d = resize(d, tuple(cfg.resize), cfg.interpolation)
    d = d.clamp(cfg.d_min, cfg.d_max)
    return (d - cfg.d_min) / (cfg.d_max - cfg.d_min) - 0.5


# torch computes a source row as float32 scale·(row + 0.5) − 0.5, exact while row + 0.5 is (rows < 2^23).
TALL_ROWS_MAX = 2**23


def resize(images: torch.Tensor, size: tuple, mode: str) -> torch.Tensor:
    """F.interpolate(images (N, S, H, W), size, mode, align_corners=False) of finite images, bit for bit,
    fast on CUDA.

    PyTorch's CUDA bicubic kernel runs one thread per output pixel, each looping over the whole batch: 58 × 87
    threads for 8,192 images took 9.5 ms on an H100. Where the height is kept (58 → 58, the default), each
    output row is the interpolation of its own input row alone, the rows around it weighing exactly 0, so the
    batch is resized as one image stacked N·S·H rows tall: one thread per output value, the same values
    (up to TALL_ROWS_MAX rows, ~72k envs of two cameras; beyond, the batched call).
    """
    n, s, h, w = images.shape
    if size[0] != h or n * s * h > TALL_ROWS_MAX:
        return F.interpolate(images, size=size, mode=mode, align_corners=False)
    tall = images.reshape(1, 1, n * s * h, w)
    return F.interpolate(tall, size=(n * s * h, size[1]), mode=mode, align_corners=False).view(n, s, h, size[1])


@wp.kernel
def _group_roots(bvh_id: wp.uint64, root: wp.array[int]):
    """The root node of each world's subtree (a world is a group of the render BVH)."""
    world = wp.tid()
    root[world] = wp.bvh_get_group_root(bvh_id, world)


class DepthSensor:
    """Renders the cameras `camera_ids` (e.g. [ego, exo]) of all worlds of `sim` into one buffer.

    `raw` is a zero-copy torch view (N, S, H, W) of the render context's depth output (planar metres,
    0 = miss), valid after `render_raw()` / `render()`.

    With `refresh_kinematics` (default) each render first recomputes the bodies, geoms and cameras from
    the current qpos and camera fields (`mjw.kinematics` + `mjw.camlight`): after `sim.step()` MuJoCo
    Warp's poses are those of the last substep's start, and after a reset or a camera resample they
    would be stale until the next step. This also refreshes `sim.xpos` etc. to the current qpos, which
    the next `sim.step()` recomputes identically, so the physics is unaffected.
    On CUDA the refresh + BVH refit + render are captured once as a graph.
    """

    def __init__(self, sim, mjm: mujoco.MjModel, camera_ids, cfg: DepthCameraCfg | None = None,
                 refresh_kinematics: bool = True, use_cuda_graph: bool = True):
        cfg = DepthCameraCfg() if cfg is None else cfg
        self.sim, self.cfg = sim, cfg
        self.camera_ids = [int(c) for c in camera_ids]
        self.refresh_kinematics = refresh_kinematics
        for cam in self.camera_ids:
            fovy = float(mjm.cam_fovy[cam])
            if abs(fovy - cfg.fovy_deg) > 1e-3:
                name = mujoco.mj_id2name(mjm, mujoco.mjtObj.mjOBJ_CAMERA, cam)
                raise ValueError(f"camera {name!r} has fovy {fovy}°, {cfg.hfov_deg}° hFOV at "
                                 f"{cfg.width}×{cfg.height} needs {cfg.fovy_deg:.4f}°")
        n, s = sim.num_worlds, len(self.camera_ids)
        # The far plane at d_max (MuJoCo's zfar is relative to the model's extent, 110 m with the terrain):
        # the tracer stops each ray there, and what lies beyond reads as a miss, i.e. d_max once processed,
        # as a hit beyond would after clipping. The model's own zfar is put back for other renderers.
        zfar = float(mjm.vis.map.zfar)
        mjm.vis.map.zfar = cfg.d_max * FAR_PLANE_MARGIN / mjm.stat.extent
        try:
            with wp.ScopedDevice(sim.wp_device):
                self.rc = mjw.create_render_context(
                    mjm, n, cam_res=(cfg.width, cfg.height), render_rgb=False, render_depth=True,
                    use_textures=False, cam_active=self.camera_ids, enabled_geom_groups=list(cfg.enabled_geom_groups),
                )
        finally:
            mjm.vis.map.zfar = zfar
        pixels = cfg.width * cfg.height
        adr = [int(a) for a in self.rc.depth_adr.numpy()]
        if adr != [i * pixels for i in range(s)]:
            raise RuntimeError(f"unexpected depth layout {adr}")
        self.raw = wp.to_torch(self.rc.depth_data).view(n, s, cfg.height, cfg.width)
        self._use_cuda_graph = sim.wp_device.is_cuda and use_cuda_graph
        self._graph = None
        self._capture()

    def _capture(self):
        """Capture refresh + refit + render as one CUDA graph (it holds the BVH's id: recaptured on a rebuild)."""
        if not self._use_cuda_graph:
            return
        with self.sim.on_torch_stream():
            self._launch()  # builds the render megakernel and loads every module before capture
        wp.synchronize_device(self.sim.wp_device)
        with wp.ScopedDevice(self.sim.wp_device), wp.ScopedCapture() as capture:
            self._launch()
        self._graph = capture.graph

    def fit_bvh(self):
        """Rebuild the render BVH (SAH) over the worlds' current geoms; the env does it at each full reset,
        once its tiles are placed.

        MuJoCo Warp builds the tree in `create_render_context` from the model's default pose, where every
        terrain slot is parked at one point, and `refit_bvh` keeps that topology: once the tiles are in,
        its nodes overlap and each ray visits more of them. A fresh tree over placed tiles rendered 4,096
        worlds in 12.0 ms instead of 16.4 on an H100 (benchmarks/profile_render.py), the same images. The
        refits that follow keep it fitting as long as a world's tile keeps its structure (its column's
        terrain type under the curriculum). Built on the host (0.13 s for 4,096 × 63 boxes here): not
        per frame.
        """
        rc, sim = self.rc, self.sim
        with sim.on_torch_stream(), wp.ScopedDevice(sim.wp_device):
            self._launch()  # the current poses, bounds and refit
            bvh = wp.Bvh(rc.lower, rc.upper, groups=rc.group, constructor="sah")
        self.use_bvh(bvh)  # outside torch's stream: the graph is captured on Warp's own (torch's may be the legacy one)

    def use_bvh(self, bvh: wp.Bvh):
        """Render over `bvh` (a tree over this context's bounds, grouped by world) from now on."""
        rc, sim = self.rc, self.sim
        self._graph = None  # it holds the old tree's id
        with sim.on_torch_stream(), wp.ScopedDevice(sim.wp_device):
            rc.bvh, rc.bvh_id = bvh, bvh.id
            wp.launch(_group_roots, dim=sim.num_worlds, inputs=[rc.bvh_id], outputs=[rc.group_root])
        self._capture()

    def _launch(self):
        m, d = self.sim.m, self.sim.d
        if self.refresh_kinematics:
            mjw.kinematics(m, d)
            mjw.camlight(m, d)
        mjw.refit_bvh(m, d, self.rc)
        mjw.render(m, d, self.rc)

    def render_raw(self) -> torch.Tensor:
        """Render every world; returns `raw` (N, S, H, W), planar metres, 0 = miss (a view, not a copy)."""
        with self.sim.on_torch_stream():
            if self._graph is not None:
                wp.capture_launch(self._graph)
            else:
                self._launch()
        return self.raw

    def render(self) -> torch.Tensor:
        """Render and process: (N, S, *cfg.resize) float in [−0.5, 0.5] (a new tensor)."""
        return process_depth(self.render_raw(), self.cfg)


class DepthPipeline:
    """One control step of the student's vision: perturb the cameras, render, drop out, delay.

    Per frame step (k % update_interval == 0): exo pose resample ("frame" mode) → render the cameras
    (each into its stream's slot) → dropout step (b_t) → zero the dropped exo stream → into the delay
    buffers. Every step returns the delivered (images (N, S, 58, 87), b_t (N, 1)); the flag travels
    with its frame through the latency.
    `reset(mask)` starts new episodes: camera perturbations, dropout and buffers of the masked worlds.
    `max_first_frames`: the most worlds a frame reaches at once as their episode's first (DelayedFrameBuffer).
    """

    def __init__(self, sensor: DepthSensor, update_interval: int = 5, delay: int = 1, exo_pose=None,
                 ego_pitch=None, dropout=None, exo_stream: int = 1, streams=None, num_streams: int | None = None,
                 max_first_frames: int | None = None):
        self.sensor, self.exo_pose, self.ego_pitch, self.dropout = sensor, exo_pose, ego_pitch, dropout
        self.exo_stream = exo_stream
        n, dev = sensor.sim.num_worlds, sensor.sim.device
        # streams: the delivered slot of each rendered camera (None: camera k in slot k) among num_streams
        # slots; a slot no camera fills stays zero, so a camera the policy does not read is not rendered.
        rendered = len(sensor.camera_ids)
        streams = list(range(rendered)) if streams is None else [int(k) for k in streams]
        s = rendered if num_streams is None else int(num_streams)
        if len(streams) != rendered or len(set(streams)) != rendered or not all(0 <= k < s for k in streams):
            raise ValueError(f"streams {streams} must give each of the {rendered} rendered cameras its own slot of {s}")
        self._slots = None if streams == list(range(s)) else torch.tensor(streams, device=dev)
        self._frame_shape = (n, s, *sensor.cfg.resize)
        # The flag travels with its frame: both buffers deliver a new episode's first frame to the same worlds.
        self.images = DelayedFrameBuffer(n, (s, *sensor.cfg.resize), update_interval, delay, dev,
                                         max_first_frames=max_first_frames)
        self.flags = DelayedFrameBuffer(n, (1,), update_interval, delay, dev, max_first_frames=max_first_frames)
        self._all_available = torch.ones(n, dtype=torch.bool, device=dev)

    def reset(self, mask: torch.Tensor):
        for part in (self.exo_pose, self.ego_pitch, self.dropout):
            if part is not None:
                part.reset(mask)
        self.images.reset(mask)
        self.flags.reset(mask)

    def step(self, step: int):
        frame = flag = None
        if self.images.is_frame_step(step):
            if self.exo_pose is not None:
                self.exo_pose.on_frame()
            frame = self.sensor.render()
            if self._slots is not None:
                frame = frame.new_zeros(self._frame_shape).index_copy_(1, self._slots, frame)
            available = self.dropout.step() if self.dropout is not None else self._all_available
            frame, flag = RemoteDropout.apply(frame, available, self.exo_stream)
        return self.images.step(step, frame), self.flags.step(step, flag)
