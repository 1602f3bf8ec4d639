"""A policy's course in plain MuJoCo (the C engine): one tile of terrain/'s boxes with the Go2, read and
driven in an export's joint order and PD gains, and what a robot would measure on it."""

from types import SimpleNamespace

import mujoco
import numpy as np

import terrain as terrain_pkg
from legged_gym.deploy import RobotState
from legged_gym.envs.base.legged_robot import CONTACT_FORCE_N
from legged_gym.eval.sim2sim_world.probes import Probe
from legged_gym.sim.model_builder import build_spec

def tile_set(run_terrain: dict, preset: str, terrain: str, difficulty: float, seed: int, rows: int = 1, cols: int = 1):
    """The tiles the training env would build from the run's terrain section under `preset`, rows × cols,
    every one of `terrain` at `difficulty` (terrain.task_terrain_cfg, as the env builds it)."""
    section = SimpleNamespace(**{**run_terrain, "preset": preset, "num_rows": rows, "num_cols": cols,
                                 "only_type": terrain, "difficulty": difficulty})
    return terrain_pkg.build_terrain(terrain_pkg.task_terrain_cfg(section, seed))


class Course:
    """Tile (row, col) of a tile set in C MuJoCo: the Go2 and the tile's and border's boxes, its joints
    read in the export's joint order and its position actuators set to the export's PD gains."""

    def __init__(self, tiles, metadata: dict, row: int = 0, col: int = 0, probe: Probe | None = None):
        boxes = np.concatenate([tiles.boxes[row, col, : tiles.num_boxes[row, col]], tiles.static_boxes])
        self.model = build_spec(0, boxes).compile()
        probe = probe or Probe()
        opt = self.model.opt
        if probe.cone is not None:
            opt.cone = getattr(mujoco.mjtCone, f"mjCONE_{probe.cone.upper()}")
        if probe.solver_iterations is not None:
            opt.iterations = probe.solver_iterations
        if probe.timestep is not None:
            opt.timestep = probe.timestep
        self.data = mujoco.MjData(self.model)
        self.goals, self.spawn, self.heights = tiles.goals[row, col], tiles.spawn[row, col], tiles.heights[row, col]
        self.grid = tiles.grid
        body = lambda name: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
        self.base_body = body("base")
        self.foot_bodies = [body(f"{leg}_foot") for leg in ("FL", "FR", "RL", "RR")]
        m = self.model
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in metadata["joint_order"]]
        unknown = [n for n, j in zip(metadata["joint_order"], joints) if j < 0]
        if unknown:  # mj_name2id's -1 would index the last joint
            raise ValueError(f"the export's joint_order names {', '.join(unknown)}, which the robot model has no "
                             "joint of")
        self.joint_qpos = np.array([m.jnt_qposadr[j] for j in joints])
        self.joint_dof = np.array([m.jnt_dofadr[j] for j in joints])
        kp, kd = float(metadata["kp"]), float(metadata["kd"])  # PD: force = kp (target − q) − kd q̇
        m.actuator_gainprm[:, 0] = kp
        m.actuator_biasprm[:, 1] = -kp
        m.actuator_biasprm[:, 2] = -kd

    def reset(self, joint_pos: np.ndarray, base_height: float):
        """The base `base_height` above the spawn point, level, facing +x; the joints at `joint_pos`
        (clipped to their ranges) and their targets there."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        joints = m.dof_jntid[self.joint_dof]
        joint_pos = np.clip(joint_pos, m.jnt_range[joints, 0], m.jnt_range[joints, 1])
        d.qpos[0:3] = self.spawn + np.array([0.0, 0.0, base_height])
        d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        d.qpos[self.joint_qpos] = joint_pos
        d.ctrl[:] = joint_pos
        mujoco.mj_forward(self.model, d)

    def foot_forces(self) -> np.ndarray:
        """(4,) N: the norm of each foot's summed contact force."""
        m, d = self.model, self.data
        force = np.zeros((4, 3))
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            bodies = (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2])
            for k, foot in enumerate(self.foot_bodies):
                if foot in bodies:
                    mujoco.mj_contactForce(m, d, i, f6)
                    force[k] += c.frame.reshape(3, 3).T @ f6[:3]
        return np.linalg.norm(force, axis=1)

    def foot_contacts(self) -> np.ndarray:
        """(4,) bool: each foot's summed contact force above CONTACT_FORCE_N."""
        return self.foot_forces() > CONTACT_FORCE_N

    def robot_state(self) -> RobotState:
        d = self.data
        return RobotState(base_quat_wxyz=d.qpos[3:7].copy(), base_ang_vel=d.qvel[3:6].copy(),
                          joint_pos=d.qpos[self.joint_qpos].copy(), joint_vel=d.qvel[self.joint_dof].copy(),
                          foot_contact=self.foot_contacts())

    def heights_at(self, xy: np.ndarray) -> np.ndarray:
        """Terrain height under tile points xy (P, 2): the minimum over the cell and its +x, +y neighbours."""
        g, h = self.grid, self.heights
        ix = np.clip(np.floor((xy[:, 0] - g.x0) / g.hs).astype(int), 0, h.shape[0] - 2)
        iy = np.clip(np.floor((xy[:, 1] - g.y0) / g.hs).astype(int), 0, h.shape[1] - 2)
        return np.minimum(np.minimum(h[ix, iy], h[ix + 1, iy]), h[ix, iy + 1])
