"""The student's depth inputs as timestamped streams: the onboard camera and the remote (drone) camera.

Each stream delivers frames of planar depth in metres with their capture time. At every control step
the student takes the newest onboard frame (it is fresh when it was not taken before), processed with
the training's crop, resize and normalisation (depth.py); the remote frame that goes with it is the one
captured nearest to it, if within half a frame period. If there is none — the link is stale or
silent — the encoder gets b_t = 0 and a zero remote image, which is what training's remote dropout
gives the policy (legged_gym/sensors/dropout.py). Latency is the streams' own: a frame is used when it
has arrived, so on a robot its real latency takes the place of training's simulated 20 ms.

Sources: `DdsDepthSource` (a DepthFrame_ topic: the drone's camera, or both cameras of the simulated
Go2) and `RealSenseSource` (an onboard Intel RealSense through pyrealsense2, the `realsense` extra).
"""

from collections import deque
from dataclasses import dataclass

import numpy as np

from legged_gym.deploy.depth import DepthProcessor
from legged_gym.deploy.parkour_idl import DepthFrame_

NS = 1e-9


@dataclass
class Frame:
    stamp_s: float  # capture time on the controller's clock
    frame_id: int
    depth_m: np.ndarray  # (H, W) planar metres, 0 = no return


def frame_message(frame: Frame) -> DepthFrame_:
    h, w = frame.depth_m.shape
    return DepthFrame_(stamp_ns=int(round(frame.stamp_s / NS)), frame_id=frame.frame_id, width=w, height=h,
                       depth_m=np.asarray(frame.depth_m, dtype=np.float32).ravel().tolist())


def frame_from_message(message: DepthFrame_, stamp_s: float | None = None) -> Frame:
    """The message's frame; `stamp_s` replaces its stamp (a sender whose clock is not the controller's)."""
    depth = np.asarray(message.depth_m, dtype=np.float32)
    if depth.size != message.width * message.height:
        raise ValueError(f"a {message.width}×{message.height} depth frame with {depth.size} values")
    stamp = message.stamp_ns * NS if stamp_s is None else stamp_s
    return Frame(stamp, int(message.frame_id), depth.reshape(message.height, message.width))


class DdsDepthSource:
    """Frames from a DepthFrame_ topic; with `clock`, stamped on arrival by it instead of by the sender."""

    def __init__(self, bus, topic: str, clock=None):
        self.reader = bus.reader(topic, DepthFrame_, depth=8)
        self.clock = clock

    def poll(self) -> list:
        return [frame_from_message(m, None if self.clock is None else self.clock()) for m in self.reader.take()]


class RealSenseSource:
    """An Intel RealSense depth camera at `width`·`decimation` × `height`·`decimation` and `fps`, reduced by
    its decimation filter to the export's resolution, each frame stamped on arrival by `clock`."""

    def __init__(self, width: int, height: int, fps: int, clock, decimation: int = 4):
        try:
            import pyrealsense2 as rs
        except ImportError:
            raise ValueError("the onboard RealSense needs pyrealsense2: pip install -e \".[realsense]\"") from None
        self.clock, self.count = clock, 0
        self.pipeline = rs.pipeline()
        config = rs.config()
        config.enable_stream(rs.stream.depth, width * decimation, height * decimation, rs.format.z16, fps)
        profile = self.pipeline.start(config)
        self.scale = profile.get_device().first_depth_sensor().get_depth_scale()  # metres per unit
        self.decimate = rs.decimation_filter()
        self.decimate.set_option(rs.option.filter_magnitude, decimation)
        self.shape = (height, width)

    def poll(self) -> list:
        frames = self.pipeline.poll_for_frames()
        if not frames:
            return []
        depth = np.asanyarray(self.decimate.process(frames.get_depth_frame()).get_data())
        if depth.shape != self.shape:
            raise ValueError(f"the RealSense gives {depth.shape[1]}×{depth.shape[0]} frames, the export takes "
                             f"{self.shape[1]}×{self.shape[0]}")
        self.count += 1
        return [Frame(self.clock(), self.count, depth.astype(np.float32) * self.scale)]

    def close(self):
        self.pipeline.stop()


class StudentFrames:
    """The newest onboard frame and the remote frame captured with it → the encoder's inputs."""

    def __init__(self, depth: dict):
        self.processor = DepthProcessor(depth)
        self.remote = "exo" in depth["cameras"]
        self.tolerance_s = 0.5 / float(depth["update_rate_hz"])
        h, w = (int(v) for v in depth["resize"])
        self.zeros = np.zeros((h, w), dtype=np.float32)
        self.ego, self.used, self.exo, self.inputs = None, None, deque(maxlen=8), None

    def add(self, ego=(), exo=()):
        for frame in ego:
            if self.ego is None or frame.stamp_s > self.ego.stamp_s:
                self.ego = frame
        self.exo.extend(exo)

    def select(self):
        """(ego image, exo image, b_t, fresh) for this control step; None before the first onboard frame.
        The images are processed once, when the onboard frame is new."""
        if self.ego is None:
            return None
        if self.used is self.ego:
            return (*self.inputs, False)
        self.used = self.ego
        near = min(self.exo, key=lambda f: abs(f.stamp_s - self.ego.stamp_s), default=None)
        connected = self.remote and near is not None and abs(near.stamp_s - self.ego.stamp_s) <= self.tolerance_s
        exo = self.processor.process(near.depth_m) if connected else self.zeros
        self.inputs = (self.processor.process(self.ego.depth_m), exo, 1.0 if connected else 0.0)
        return (*self.inputs, True)
