"""MuJoCo geoms to viser scene nodes, posed from a WorldMirror's MjData at every frame.

Why from the mirror: it already holds one world of the batched sim as a C MjModel/MjData (joint
state, the tile in the terrain slots, the cameras' per-world poses), so the page shows what the
MuJoCo viewer and the videos show. The robot's geoms are one mesh each, built once in the geom's
frame and moved by pose updates; the world body's boxes (terrain slots and the static border) are
one batched mesh, sent again only when the tile changes (a reset, another world). Everything hangs
under one frame, "/world", which `center` shifts so that the followed robot stays in view: each page
keeps its own camera, and the server never has to move it.
"""

import mujoco
import numpy as np
import trimesh

GOAL_COLORS = {"reached": (80, 200, 80), "current": (255, 140, 0), "ahead": (235, 235, 235)}
GOAL_RADIUS = 0.06  # m
GOAL_LIFT = 0.1  # m above the terrain under the goal


def _rgb(rgba) -> tuple:
    return tuple(int(round(255 * c)) for c in rgba[:3])


def geom_mesh(model: mujoco.MjModel, g: int) -> trimesh.Trimesh:
    """Geom `g`'s surface in its own frame (MuJoCo's conventions: capsules and cylinders along z)."""
    kind, size = mujoco.mjtGeom(model.geom_type[g]), model.geom_size[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[16, 16])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=2)
        return trimesh.Trimesh(sphere.vertices * size, sphere.faces)
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        return trimesh.Trimesh(model.mesh_vert[v0:v0 + nv], model.mesh_face[f0:f0 + nf], process=False)
    raise ValueError(f"geom {g} ({mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)}): the web viewer "
                     f"draws no {kind.name[len('mjGEOM_'):].lower()} geoms")


def mat_to_wxyz(mats: np.ndarray) -> np.ndarray:
    """(N, 9) rotation matrices → (N, 4) quaternions (w, x, y, z), as viser takes them."""
    out = np.zeros((len(mats), 4))
    for quat, mat in zip(out, mats):
        mujoco.mju_mat2Quat(quat, mat)
    return out


# MuJoCo's camera frame looks along −z with y up; viser's frustums follow OpenCV's (+z forward, y down).
_MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])


class MirrorScene:
    """The followed world on the page: robot geoms, terrain boxes, goals and camera frustums.

    `cameras` lists (camera id, name, vertical fov in rad, aspect): the depth cameras the policy reads,
    drawn as frustums at the poses their images are taken from.
    """

    def __init__(self, server, mirror, num_goals: int, cameras=()):
        self.server, self.mirror = server, mirror
        model = mirror.model
        visible = (model.geom_group < 3) & (model.geom_rgba[:, 3] > 0)  # MuJoCo's default visible groups
        world = model.geom_bodyid == 0
        self.terrain_geoms = np.flatnonzero(world & visible & (model.geom_type == mujoco.mjtGeom.mjGEOM_BOX))
        self.robot_geoms = np.flatnonzero(~world & visible)
        scene = server.scene
        scene.set_up_direction("+z")
        scene.configure_environment_map(hdri=None)  # its image-based light washes the greys out to white
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        self.root = scene.add_frame("/world", show_axes=False)
        cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
        n = len(self.terrain_geoms)
        self.terrain = scene.add_batched_meshes_simple(
            "/world/terrain", cube.vertices, cube.faces, batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
            batched_positions=np.zeros((n, 3)), batched_scales=np.ones((n, 3)),
            batched_colors=np.array([_rgb(model.geom_rgba[g]) for g in self.terrain_geoms], np.uint8),
            flat_shading=True, lod="off")
        self._terrain_key = None
        self.robot = []
        for g in self.robot_geoms:
            mesh = geom_mesh(model, g)
            self.robot.append(scene.add_mesh_simple(f"/world/robot/geom_{g}", mesh.vertices, mesh.faces,
                                                    color=_rgb(model.geom_rgba[g])))
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=GOAL_RADIUS)
        self.goals = scene.add_batched_meshes_simple(
            "/world/goals", sphere.vertices, sphere.faces, batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (num_goals, 1)),
            batched_positions=np.zeros((num_goals, 3)), cast_shadow=False, lod="off")
        self._goals_key = None
        self.cameras = [(cam, scene.add_camera_frustum(f"/world/cameras/{name}", fov=fov, aspect=aspect, scale=0.15,
                                                       thickness=0.01))
                        for cam, name, fov, aspect in cameras]

    def update(self, goals: np.ndarray, goal_index: int, camera_colors):
        """Pose everything from the mirror's current data (call `mirror.sync()` first).

        `goals` (G, 3) is the followed world's waypoints, lifted onto the terrain; `goal_index` the
        goals reached; `camera_colors` one RGB per camera of the constructor (the exo camera's
        says whether its stream is connected).
        """
        model, data = self.mirror.model, self.mirror.data
        with self.server.atomic():
            self._update_terrain(model)
            wxyz = mat_to_wxyz(data.geom_xmat[self.robot_geoms])
            for handle, pos, quat in zip(self.robot, data.geom_xpos[self.robot_geoms], wxyz):
                handle.position, handle.wxyz = pos, quat
            self._update_goals(goals, goal_index)
            for (cam, handle), color in zip(self.cameras, camera_colors):
                mat = data.cam_xmat[cam].reshape(3, 3) @ _MUJOCO_TO_OPENCV
                handle.position, handle.wxyz = data.cam_xpos[cam], mat_to_wxyz(mat.reshape(1, 9))[0]
                handle.color = color

    def center(self, xy):
        """Put the point `xy` (m, world frame) at the page's origin, where each page's camera looks at first."""
        self.root.position = (-float(xy[0]), -float(xy[1]), 0.0)

    def _update_goals(self, goals: np.ndarray, goal_index: int):
        key = (goals.tobytes(), goal_index)
        if key == self._goals_key:
            return
        self._goals_key = key
        k = np.arange(len(goals))
        state = np.where(k < goal_index, "reached", np.where(k == goal_index, "current", "ahead"))
        self.goals.batched_positions = goals
        self.goals.batched_colors = np.array([GOAL_COLORS[s] for s in state], np.uint8)

    def _update_terrain(self, model):
        """The world body's boxes, re-sent only when the tile in the slots changed."""
        g = self.terrain_geoms
        pos, quat, size = model.geom_pos[g], model.geom_quat[g], model.geom_size[g]
        key = (pos.tobytes(), quat.tobytes(), size.tobytes())
        if key == self._terrain_key:
            return
        self._terrain_key = key
        self.terrain.batched_positions, self.terrain.batched_wxyzs = pos, quat
        self.terrain.batched_scales = 2 * size
