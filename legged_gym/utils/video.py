"""Look at one world of the batched MuJoCo Warp sim: offscreen frames, MP4, frame strips.

MuJoCo Warp has no renderer, so world w is drawn from its C `MjModel`/`MjData` copy (a WorldMirror,
legged_gym/sim/mirror.py). Headless rendering needs MUJOCO_GL=egl (or osmesa) set before mujoco is
first imported; play.py sets egl by default.

Extra panels beside the robot view show what a student policy receives (its depth images, labelled),
as the paper's qualitative figures; `write_strip` puts evenly spaced frames of a rollout into one image
(PNG or JPEG, by the path's extension).
"""

import argparse
import os

import cv2
import mujoco
import numpy as np


class Renderer(mujoco.Renderer):
    """mujoco.Renderer whose close() frees its GL objects in its own context.

    mujoco.Renderer.close() frees them in whichever GL context is current, i.e. the one that rendered
    last: with two renderers alive (sim2sim's video and the student's cameras, one of them re-created
    each episode) it deleted the other renderer's framebuffer, whose frames were noise from then on."""

    def close(self) -> None:
        if self._gl_context and self._mjr_context:
            self._gl_context.make_current()
        super().close()


def light(model: mujoco.MjModel) -> mujoco.MjModel:
    """A brighter headlight for videos: the MJCF has no lights and MuJoCo's default headlight is dim."""
    headlight = model.vis.headlight
    headlight.ambient[:], headlight.diffuse[:], headlight.specular[:] = 0.45, 0.6, 0.1
    return model


def _panel_rgb(panel, height: int) -> np.ndarray:
    """uint8 H×W×3 of `height` rows from an H×W(×3) image: floats in [0, 1] or uint8."""
    img = np.asarray(panel)
    if img.dtype != np.uint8:
        img = (np.clip(img, 0.0, 1.0) * 255).astype(np.uint8)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    width = max(1, round(img.shape[1] * height / img.shape[0]))
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_NEAREST)


def labelled(img: np.ndarray, text: str, color=(255, 255, 255)) -> np.ndarray:
    """A copy of uint8 RGB `img` with `text` on a black box in its top-left corner (readable on any depth)."""
    out = np.ascontiguousarray(img).copy()
    scale = max(0.4, out.shape[0] / 400)
    thickness = max(1, round(1.5 * scale))
    (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thickness)
    pad = max(2, round(4 * scale))
    cv2.rectangle(out, (0, 0), (w + 2 * pad, h + base + 2 * pad), (0, 0, 0), thickness=-1)
    cv2.putText(out, text, (pad, pad + h), cv2.FONT_HERSHEY_SIMPLEX, scale, tuple(int(c) for c in color),
                thickness, cv2.LINE_AA)
    return out


def panel_column(slots, height: int) -> np.ndarray:
    """Slots (image, label, colour) stacked top to bottom into one labelled panel of `height` rows.

    Each slot gets height // len(slots) rows (the last rows are black padding); `image` is an RGB or gray
    image (uint8, or floats in [0, 1]) or None for a black slot, e.g. a dropped stream or a camera the
    policy does not use. Labels are drawn after scaling, so they stay readable on 58 × 87 images.
    """
    rows = height // len(slots)
    cells = [None if img is None else _panel_rgb(img, rows) for img, _, _ in slots]
    width = next((c.shape[1] for c in cells if c is not None), rows)
    cells = [np.zeros((rows, width, 3), np.uint8) if c is None else c for c in cells]
    column = np.concatenate([labelled(c, text, color) for c, (_, text, color) in zip(cells, slots)], axis=0)
    return np.pad(column, ((0, height - column.shape[0]), (0, 0), (0, 0)))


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
    """Offscreen frames of a WorldMirror (legged_gym/sim/mirror.py) from a camera tracking the base, to an MP4."""

    def __init__(self, mirror, path: str, fps: float, width: int = 640, height: int = 480):
        self.mirror, self.height = mirror, height
        try:
            self.renderer = Renderer(mirror.model, height, width)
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

    def capture(self, panels=()) -> np.ndarray:
        """Render the mirror's current state (call `mirror.sync()` first), append it with panels; returns the frame."""
        self.renderer.update_scene(self.mirror.data, camera=self.camera)
        frame = compose(self.renderer.render(), panels)
        self.writer.write(frame)
        return frame

    def close(self):
        """Finish the file; the GL context is freed now, not in a destructor at interpreter exit."""
        self.writer.close()
        self.renderer.close()


def strip_indices(num_frames: int, count: int) -> list:
    """`count` evenly spaced frame indices from the first frame to the last (fewer if there are fewer frames)."""
    if num_frames <= 0:
        return []
    return sorted({int(i) for i in np.linspace(0, num_frames - 1, min(count, num_frames)).round()})


STRIP_FORMATS = (".png", ".jpg", ".jpeg")  # lossless, or a tenth of the size for the committed strips


def strip_path(text: str) -> str:
    """argparse type of a --strip path: an image's extension, refused before the rollout."""
    if not text.lower().endswith(STRIP_FORMATS):
        raise argparse.ArgumentTypeError(f"the strip is an image: {', '.join(STRIP_FORMATS)}, got {text!r}")
    return text


def video_path(text: str) -> str:
    """argparse type of a --video path: an .mp4, refused before the rollout (OpenCV writes no other here)."""
    if not text.lower().endswith(".mp4"):
        raise argparse.ArgumentTypeError(f"the video is an .mp4, got {text!r}")
    return text


def write_strip(frames, path: str):
    """Frames (equal-sized uint8 RGB) side by side, left to right, as one image (PNG or JPEG, by extension)."""
    if not path.lower().endswith(STRIP_FORMATS):
        raise ValueError(f"a strip is written as {', '.join(STRIP_FORMATS)}, got {path}")
    if not frames:
        raise ValueError(f"no frames for the strip {path}")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    if not cv2.imwrite(path, cv2.cvtColor(np.concatenate(frames, axis=1), cv2.COLOR_RGB2BGR)):
        raise RuntimeError(f"OpenCV cannot write {path}")


def stack_videos(paths, labels, out: str, strip: str | None = None, strip_frames: int = 6) -> int:
    """MP4s of one rollout length stacked top to bottom, each labelled, into `out` (and a strip image).

    For side-by-side comparisons of models played in the same worlds: frame k of every input becomes
    frame k of `out`, narrower inputs padded black on the right; the output stops with the shortest
    input. `strip` gets `strip_frames` evenly spaced stacked frames. Returns the frames written.
    """
    caps = [cv2.VideoCapture(p) for p in paths]
    try:
        for path, cap in zip(paths, caps):
            if not cap.isOpened():
                raise RuntimeError(f"OpenCV cannot read {path}")
        count = min(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) for cap in caps)
        width = max(int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) for cap in caps)
        keep = set(strip_indices(count, strip_frames)) if strip else set()
        writer, kept = Mp4Writer(out, caps[0].get(cv2.CAP_PROP_FPS)), []
        for k in range(count):
            rows = []
            for cap, text in zip(caps, labels):
                ok, bgr = cap.read()
                if not ok:
                    raise RuntimeError(f"{paths[len(rows)]} ended at frame {k} of {count}")
                rgb = np.pad(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), ((0, 0), (0, width - bgr.shape[1]), (0, 0)))
                rows.append(labelled(rgb, text))
            frame = np.concatenate(rows, axis=0)
            writer.write(frame)
            if k in keep:
                kept.append(frame)
        writer.close()
    finally:
        for cap in caps:
            cap.release()
    if strip:
        write_strip(kept, strip)
    return count


WHITE, GRAY, GREEN, RED = (255, 255, 255), (150, 150, 150), (80, 230, 80), (255, 70, 70)


def depth_slots(env, cameras, world: int = 0) -> list:
    """World `world`'s depth images as its policy receives them (`env.images`, `env.remote_flag`): `image_slots`."""
    return image_slots(env.images[world].float().cpu().numpy(), bool(env.remote_flag[world, 0] > 0), cameras)


def image_slots(images: np.ndarray, connected: bool, cameras) -> list:
    """Delivered depth images (2, h, w) as the slots (image, label, colour) of `panel_column`, ego then exo.

    Normalised depth d ∈ [−0.5, 0.5] is shown as d + 0.5 (black 0 m, white the far clip). A dropped exo
    stream (b_t = 0) is shown black, "exo: DROPPED"; a camera the policy does not read is a black slot.
    """
    images = np.asarray(images) + 0.5
    ego = (images[0], "ego", WHITE) if "ego" in cameras else (None, "ego: not used", GRAY)
    if "exo" not in cameras:
        exo = (None, "exo: not used", GRAY)
    elif connected:
        exo = (images[1], "exo: connected", GREEN)
    else:
        exo = (None, "exo: DROPPED", RED)
    return [ego, exo]
