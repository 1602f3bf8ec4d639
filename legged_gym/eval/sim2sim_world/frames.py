"""A course's frames to a video and a strip, the camera tracking the base."""

import mujoco

from legged_gym.eval.sim2sim_world.course import Course
from legged_gym.utils.video import Renderer, compose, light

class Frames:
    """Every other control step of a course, the camera tracking the base, into `writer` (or None), and
    one frame a second into the list `strip` (or None); `panels(height)` (the student's depth images)
    beside each frame."""

    def __init__(self, course: Course, writer, strip=None, panels=lambda height: [], width: int = 480,
                 height: int = 320):
        self.course, self.writer, self.strip, self.panels, self.height = course, writer, strip, panels, height
        self.renderer = Renderer(light(course.model), height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.type, self.camera.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, course.base_body
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 2.5, -20.0, 120.0

    def step(self, step: int):
        to_video, to_strip = self.writer is not None and step % 2 == 0, self.strip is not None and step % 50 == 0
        if to_video or to_strip:
            self.renderer.update_scene(self.course.data, self.camera)
            rgb = compose(self.renderer.render(), self.panels(self.height))
            if to_video:
                self.writer.write(rgb)
            if to_strip:
                self.strip.append(rgb.copy())

    def close(self):
        self.renderer.close()
