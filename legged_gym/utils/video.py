"""Look at one world of the batched MuJoCo Warp sim: a C MuJoCo mirror of it, offscreen frames, MP4.

MuJoCo Warp has no renderer, so world w is copied into a C `MjModel`/`MjData` that
`mujoco.Renderer` and `mujoco.viewer` can draw. Headless rendering needs MUJOCO_GL=egl (or
osmesa) set before mujoco is first imported; play.py sets egl by default.
"""

import copy
import os

import cv2
import mujoco
import numpy as np


class WorldMirror:
    """C MuJoCo copy of world `world`: its joint state and the terrain tile in its slot geoms."""

    def __init__(self, scene, world: int = 0):
        self.model = copy.deepcopy(scene.mjm)  # the sim's own model stays as compiled
        headlight = self.model.vis.headlight  # the MJCF has no lights; MuJoCo's default headlight is dim
        headlight.ambient[:], headlight.diffuse[:], headlight.specular[:] = 0.45, 0.6, 0.1
        self.data = mujoco.MjData(self.model)
        self.sim, self.world, self.slots = scene.sim, world, scene.layout.slots
        self.base_body = scene.base_body

    def sync(self):
        """Copy world `world` in and run mj_forward.

        The slot geoms sit on the world body, whose geom poses C MuJoCo recomputes from the model's
        geom_pos/geom_quat in mj_kinematics, so the tile is written into the model, not the data.
        """
        sim, w, s, m = self.sim, self.world, self.slots, self.model
        m.geom_pos[s] = sim.geom_xpos[w, s].cpu().numpy()
        for quat, mat in zip(m.geom_quat[s], sim.geom_xmat[w, s].cpu().double().numpy()):
            mujoco.mju_mat2Quat(quat, mat.reshape(9))
        m.geom_size[s] = sim.geom_size[w, s].cpu().numpy()
        m.geom_rbound[s] = sim.geom_rbound[w, s].cpu().numpy()
        m.geom_aabb[s] = sim.geom_aabb[w, s].flatten(1).cpu().numpy()
        self.data.qpos[:] = sim.qpos[w].cpu().numpy()
        mujoco.mj_forward(m, self.data)


def _panel_rgb(panel, height: int) -> np.ndarray:
    """uint8 H×W×3 of `height` rows from an H×W(×3) image: floats in [0, 1] or uint8."""
    img = np.asarray(panel)
    if img.dtype != np.uint8:
        img = (np.clip(img, 0.0, 1.0) * 255).astype(np.uint8)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    width = max(1, round(img.shape[1] * height / img.shape[0]))
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_NEAREST)


def compose(rgb: np.ndarray, panels=()) -> np.ndarray:
    """The robot view with each panel (e.g. an ego or exo depth image) scaled to its height, to its right."""
    return np.concatenate([rgb, *(_panel_rgb(p, rgb.shape[0]) for p in panels)], axis=1)


class Mp4Writer:
    """RGB frames to an MP4 (OpenCV 'mp4v'); the frame size is fixed by the first frame."""

    def __init__(self, path: str, fps: float):
        self.path, self.fps = path, fps
        self._writer = None
        self.frames = 0

    def write(self, rgb: np.ndarray):
        if self._writer is None:
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            h, w = rgb.shape[:2]
            self._writer = cv2.VideoWriter(self.path, cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self._writer.isOpened():
                raise RuntimeError(f"OpenCV cannot write {self.path} ({w}×{h} mp4v)")
        self._writer.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self):
        if self._writer is not None:
            self._writer.release()


class WorldRecorder:
    """Offscreen frames of a WorldMirror from a camera tracking the base, written to an MP4."""

    def __init__(self, mirror: WorldMirror, path: str, fps: float, width: int = 640, height: int = 480):
        self.mirror = mirror
        try:
            self.renderer = mujoco.Renderer(mirror.model, height, width)
        except Exception as err:
            raise RuntimeError(
                f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} ({err}); "
                "set MUJOCO_GL=egl (needs libegl1 and Mesa's libgl1-mesa-dri) or MUJOCO_GL=osmesa (needs libosmesa6)"
            ) from err
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = mirror.base_body
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 3.0, 60.0, -20.0  # behind, to the right
        self.writer = Mp4Writer(path, fps)

    def capture(self, panels=()):
        """Render the mirror's current state (call `mirror.sync()` first) and append it, with panels."""
        self.renderer.update_scene(self.mirror.data, camera=self.camera)
        self.writer.write(compose(self.renderer.render(), panels))

    def close(self):
        """Finish the file; the GL context is freed now, not in a destructor at interpreter exit."""
        self.writer.close()
        self.renderer.close()
