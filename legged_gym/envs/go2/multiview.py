"""The phase-2 env: the parkour env plus the two depth streams the student sees.

On top of the teacher's observation ("policy", used for the teacher's labels), every step
returns the delivered ego and exo depth images (zeros for a camera the policy does not read, which is
not rendered), the remote-availability flag b_t and whether a new frame arrived this step. Frames are
rendered every `update_interval` control steps (10 Hz) and delivered `latency_steps` later (20 ms);
the exo camera's pose is perturbed per frame and its stream dropped out by the RD process
(legged_gym/sensors).
"""

import torch
from tensordict import TensorDict

from legged_gym.envs.base.legged_robot import LeggedRobot
from legged_gym.sensors.depth import DepthPipeline, DepthSensor
from legged_gym.sensors.dropout import RemoteDropout
from legged_gym.sensors.remote_camera import EgoCameraPitch, ExoCameraPose


# The delivered image stack's slots (images[:, 0] ego, images[:, 1] exo) and the cameras each
# `depth.cameras` setting reads.
STREAMS = ("ego", "exo")
READ_CAMERAS = {"both": STREAMS, "ego": ("ego",), "exo": ("exo",)}


class MultiViewParkour(LeggedRobot):
    KIND = "student"

    def _init_sensors(self):
        cfg, scene = self.cfg, self.scene
        exo = ExoCameraPose(self.sim, scene.exo_camera, cfg.exo_camera, self.gen)
        ego = EgoCameraPitch(self.sim, scene.ego_camera, cfg.ego_camera, self.gen)
        self.dropout = RemoteDropout(self.num_envs, cfg.remote_dropout, self.gen, self.device)
        # Only the cameras the policy reads are rendered; the other's slot of `images` stays zero. The exo
        # pose and the dropout still run for an onboard-only policy: the same random draws, the same b_t.
        read = READ_CAMERAS[cfg.depth.cameras]
        camera_of = {"ego": scene.ego_camera, "exo": scene.exo_camera}
        sensor = DepthSensor(self.sim, scene.mjm, [camera_of[c] for c in read], cfg.depth_camera,
                             use_cuda_graph=cfg.sim.use_cuda_graph)
        self.depth = DepthPipeline(sensor, cfg.depth.update_interval, cfg.depth.latency_steps, exo_pose=exo,
                                   ego_pitch=ego, dropout=self.dropout, streams=[STREAMS.index(c) for c in read],
                                   num_streams=len(STREAMS), max_first_frames=cfg.depth.max_first_frames or None)

    def state_holders(self) -> list:
        d = self.depth
        return super().state_holders() + [d, d.images, d.flags, d.dropout, d.ego_pitch, d.exo_pose, d.sensor]

    def reset(self):
        """All envs start over; the render BVH is rebuilt over their tiles, which are in place only now."""
        obs = super().reset()
        self.depth.sensor.fit_bvh()  # the same images from any tree: only the frames after this one are faster
        return obs

    def _reset(self, mask: torch.Tensor, initial: bool = False):
        super()._reset(mask, initial)
        self.depth.reset(mask)

    def _update_sensors(self):
        self.images, self.remote_flag = self.depth.step(self.common_step_counter)

    def get_observations(self) -> TensorDict:
        n = self.num_envs
        # Copies: the delivery buffers and obs_buf are updated in place by the next step.
        return TensorDict(
            {
                "policy": self.obs_buf.clone(),
                "depth_ego": self.images[:, 0:1].clone(),
                "depth_exo": self.images[:, 1:2].clone(),
                "remote_flag": self.remote_flag.clone(),
                "depth_fresh": self.depth.images.fresh.float().unsqueeze(1),
            },
            batch_size=[n],
            device=self.device,
        )

    def step(self, actions: torch.Tensor):
        obs, rew, dones, extras = super().step(actions)
        extras["episode"] = {**extras["episode"], **self.dropout.log_dict()}
        # Host int: how many worlds' depth_fresh may be set (0: none; lets the student skip its encoder
        # unread, or encode only that many worlds)
        extras["max_fresh"] = self.depth.images.max_fresh
        extras["frame_slot"] = self.depth.images.arrival_slot  # groups the frame steps of one frame (DAgger's replay)
        return obs, rew, dones, extras
