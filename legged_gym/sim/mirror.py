"""A C MuJoCo copy of one world of the batched MuJoCo Warp sim, for what MuJoCo Warp cannot do: draw it.

`mujoco.Renderer` (legged_gym/utils/video.py), `mujoco.viewer` and the web viewer draw this mirror.
"""

import copy

import mujoco

from legged_gym.utils.video import light


class WorldMirror:
    """C MuJoCo copy of world `world`: its joint state, the terrain tile in its slot geoms and its camera
    poses. `world` may be changed between syncs (the web viewer follows another world so)."""

    def __init__(self, scene, world: int = 0):
        self.model = light(copy.deepcopy(scene.mjm))  # the sim's own model stays as compiled
        self.data = mujoco.MjData(self.model)
        self.sim, self.world, self.slots = scene.sim, world, scene.layout.slots
        self.base_body = scene.base_body

    def sync(self):
        """Copy world `world` in and run mj_forward.

        The slot geoms sit on the world body, whose geom poses C MuJoCo recomputes from the model's
        geom_pos/geom_quat in mj_kinematics, so the tile is written into the model, not the data. The
        cameras' per-world fields (the exo camera's perturbed pose, the ego camera's pitch) go there
        too, so that `data.cam_xpos` / `cam_xmat` are the poses that world's depth images are taken from.
        """
        sim, w, s, m = self.sim, self.world, self.slots, self.model
        m.geom_pos[s] = sim.geom_xpos[w, s].cpu().numpy()
        for quat, mat in zip(m.geom_quat[s], sim.geom_xmat[w, s].cpu().double().numpy()):
            mujoco.mju_mat2Quat(quat, mat.reshape(9))
        m.geom_size[s] = sim.geom_size[w, s].cpu().numpy()
        m.geom_rbound[s] = sim.geom_rbound[w, s].cpu().numpy()
        m.geom_aabb[s] = sim.geom_aabb[w, s].flatten(1).cpu().numpy()
        m.cam_pos0[:] = sim.cam_pos0[w].cpu().numpy()
        m.cam_mat0[:] = sim.cam_mat0[w].flatten(1).cpu().numpy()
        m.cam_quat[:] = sim.cam_quat[w].cpu().numpy()
        self.data.qpos[:] = sim.qpos[w].cpu().numpy()
        mujoco.mj_forward(m, self.data)

    def open_viewer(self):
        """MuJoCo's passive viewer on this mirror (needs a display), its camera following the base."""
        import mujoco.viewer

        viewer = mujoco.viewer.launch_passive(self.model, self.data)
        viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        viewer.cam.trackbodyid = self.base_body
        return viewer
