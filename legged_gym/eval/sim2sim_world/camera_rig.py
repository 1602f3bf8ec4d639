"""The student's two cameras on a course, rendered by mujoco.Renderer and driven by the training's own
vision pipeline (legged_gym/sensors/)."""

import copy
from types import SimpleNamespace

import mujoco
import numpy as np
import torch

from legged_gym.deploy import DepthProcessor
from legged_gym.eval.sim2sim_world.course import Course
from legged_gym.eval.sim2sim_world.probes import VisionProbe
from legged_gym.sensors.depth import DepthPipeline
from legged_gym.sensors.dropout import RemoteDropout, RemoteDropoutCfg
from legged_gym.sensors.remote_camera import EgoCameraCfg, EgoCameraPitch, ExoCameraCfg, ExoCameraPose
from legged_gym.utils.video import Renderer

class CameraRig:
    """The student's two cameras on a course in C MuJoCo, shaped as the training sensor (DepthSensor)
    so that the training's own DepthPipeline, ExoCameraPose, EgoCameraPitch and RemoteDropout drive
    them: the per-world camera fields as torch tensors of one world, written into its copy of the
    course's model before each render (the copy also holds the depth clip planes, so the course's own
    model, which a video renders, keeps its own); depth from mujoco.Renderer, processed by the runtime's
    DepthProcessor."""

    def __init__(self, course: Course, metadata: dict, run: dict):
        self.course, self.mjm = course, copy.deepcopy(course.model)
        self.num_worlds, self.device, self.sim = 1, torch.device("cpu"), self
        m = self.mjm
        self.camera_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, n) for n in ("ego_camera", "exo_camera")]
        self.cam_pos0 = torch.tensor(m.cam_pos0, dtype=torch.float32)[None]
        self.cam_mat0 = torch.tensor(m.cam_mat0, dtype=torch.float32).view(1, -1, 3, 3)
        self.cam_quat = torch.tensor(m.cam_quat, dtype=torch.float32)[None]
        depth = metadata["depth"]
        self.processor = DepthProcessor(depth)
        self.cfg = SimpleNamespace(resize=tuple(depth["resize"]))
        self.env_cfg, self.depth = run["env_cfg"], depth
        m.vis.map.znear, m.vis.map.zfar = 0.01 / m.stat.extent, 2 * self.processor.d_max / m.stat.extent  # 1 cm, 6 m
        self.renderer = Renderer(m, self.processor.height, self.processor.width)
        self.renderer.enable_depth_rendering()
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 0
        for group in self.env_cfg["depth_camera"]["enabled_geom_groups"]:
            self.option.geomgroup[group] = 1

    def pipeline(self, probe: VisionProbe, generator: torch.Generator) -> DepthPipeline:
        """The training's vision pipeline on this rig, with the run's camera laws under `probe`."""
        c, ego_id, exo_id = self.env_cfg, *self.camera_ids
        exo = ExoCameraCfg(**c["exo_camera"])
        exo.offset = tuple(np.add(exo.offset, probe.exo_shift))
        if probe.sphere_radius is not None:
            exo.sphere_radius = probe.sphere_radius
        dropout = RemoteDropoutCfg(**c["remote_dropout"])
        if probe.rd is not None:
            dropout.mode = probe.rd
        return DepthPipeline(self, int(self.depth["update_interval_steps"]), int(self.depth["latency_steps"]),
                             exo_pose=ExoCameraPose(self, exo_id, exo, generator),
                             ego_pitch=EgoCameraPitch(self, ego_id, EgoCameraCfg(**c["ego_camera"]), generator),
                             dropout=RemoteDropout(1, dropout, generator))

    def render_raw(self) -> torch.Tensor:
        """Both cameras at the current state: (1, 2, H, W) planar metres, as mujoco.Renderer gives them."""
        m, d = self.mjm, self.course.data
        m.cam_pos0[:] = self.cam_pos0[0].numpy()
        m.cam_mat0[:] = self.cam_mat0[0].reshape(-1, 9).numpy()
        m.cam_quat[:] = self.cam_quat[0].numpy()
        mujoco.mj_kinematics(m, d)  # the poses of the current qpos (mj_step leaves those of its start)
        mujoco.mj_camlight(m, d)
        images = []
        for camera in self.camera_ids:
            self.renderer.update_scene(d, camera=camera, scene_option=self.option)
            images.append(self.renderer.render())
        return torch.from_numpy(np.stack(images))[None]

    def render(self) -> torch.Tensor:
        """Both cameras at the current state: (1, 2, h, w), normalised as the policy takes them."""
        return torch.from_numpy(np.stack([self.processor.process(raw) for raw in self.render_raw()[0].numpy()]))[None]

    def close(self):
        self.renderer.close()
