"""The controllers that run an export on a course through the deploy runtime: the scandot teacher's
network, and the depth student's cameras and networks."""

import numpy as np
import torch

from legged_gym.deploy import Export, Observer, StudentRuntime, euler_xyz
from legged_gym.eval.sim2sim_world.camera_rig import CameraRig
from legged_gym.eval.sim2sim_world.course import Course
from legged_gym.eval.sim2sim_world.probes import VisionProbe
from legged_gym.utils.video import image_slots, panel_column

class TeacherController:
    """The scandot teacher: its heading errors and the terrain heights under its scan points as inputs."""

    heading = True  # the command carries the heading errors to the waypoints

    def __init__(self, export: Export, observer: Observer):
        self.policy, self.observer = export.networks["policy"], observer

    def reset(self, course: Course, seed: int):
        pass

    def act(self, course: Course, obs: dict, step: int) -> np.ndarray:
        base = course.data.qpos[0:3]
        _, _, yaw = euler_xyz(course.data.qpos[3:7])
        scan = self.observer.scandots(base, course.heights_at(self.observer.scan_world_xy(base[:2], yaw)))
        return self.policy(proprio=obs["proprio"][None], history=obs["history"][None], scandots=scan[None])[0][0]

    def panels(self, height: int) -> list:
        return []

    def close(self):
        pass


class StudentController:
    """The depth student: its two cameras rendered on the course (CameraRig) through the training's
    vision pipeline (10 Hz, latency, drone pose law, remote dropout), its networks in StudentRuntime."""

    heading = False  # the student predicts the heading from depth: its command has none

    def __init__(self, export: Export, run: dict, vision: VisionProbe):
        metadata = export.metadata
        self.runtime = StudentRuntime(metadata, export.networks["encoder"], export.networks["actor"])
        self.metadata, self.run, self.vision = metadata, run, vision
        self.cameras = metadata["depth"]["cameras"]
        self.rig = self.pipeline = None

    def reset(self, course: Course, seed: int):
        if self.rig is not None:
            self.rig.close()
        self.rig = CameraRig(course, self.metadata, self.run)
        self.pipeline = self.rig.pipeline(self.vision, torch.Generator().manual_seed(seed))
        self.runtime.reset()

    def act(self, course: Course, obs: dict, step: int) -> np.ndarray:
        images, flags = self.pipeline.step(step)
        self.images, self.connected = images[0].numpy(), bool(flags[0, 0] > 0)
        fresh = bool(self.pipeline.images.fresh[0])
        return self.runtime.act(obs, self.images[0], self.images[1], float(flags[0, 0]), fresh)

    def panels(self, height: int) -> list:
        return [panel_column(image_slots(self.images, self.connected, self.cameras), height)]

    def close(self):
        if self.rig is not None:
            self.rig.close()
