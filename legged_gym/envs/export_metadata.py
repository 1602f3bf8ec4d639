"""What a deployment needs beside an exported network (play.py writes it beside the export): the
env's action interface, observation layout and, for a student, its cameras. Read off the built env
and its config, so it always describes the interface the policy was run with."""

import os

from legged_gym.envs.base.legged_robot import PROPRIO_TERMS
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.sensors.scandots import SCAN_CLIP, SCAN_HEIGHT_OFFSET
from legged_gym.sim.scene import JOINTS
from legged_gym.utils.config import class_to_dict


def export_metadata(env, env_cfg, task: str, checkpoint_path: str) -> dict:
    """What a deployment needs beside the network: joint order, PD, action mapping, observation layout.
    The checkpoint is named within its run folder, which holds the export (<run>/exported/)."""
    c, lay = env_cfg.control, env.layout
    return {
        "task": task,
        "checkpoint": os.path.basename(checkpoint_path),
        "joint_order": list(JOINTS),
        "default_joint_angles": env.default_dof_pos.tolist(),
        "kp": c.stiffness,
        "kd": c.damping,
        "action_scale": c.action_scale,
        "action_clip": c.clip_actions,
        "action_delay_steps": env.action_delay(),
        "control_dt": env.dt,
        "observation": {
            "num_obs": lay.num_obs,
            "slices": {name: [s.start, s.stop] for name, s in (
                ("proprio", lay.proprio), ("scandots", lay.scan), ("priv_explicit", lay.priv_explicit),
                ("priv_latent", lay.priv_latent), ("history", lay.history))},
            "proprio_terms": [list(term) for term in PROPRIO_TERMS],
            "history_len": lay.history_len,
            "history_zeroed": list(lay.yaw_slice),
            "scales": class_to_dict(env_cfg.normalization),
            "scandots": {
                "x_points": list(env_cfg.scandots.x_points), "y_points": list(env_cfg.scandots.y_points),
                "frame": "base yaw frame (x forward), metres; row-major over x, then y",
                "height_offset_m": SCAN_HEIGHT_OFFSET, "clip": SCAN_CLIP,
                "value": "clip(base z - height_offset_m - terrain height at the point, -clip, clip)",
                "terrain_height": "the minimum over the height-grid cell under the point and its +x and +y neighbours",
            },
        },
    }


def policy_metadata(env, env_cfg, task: str, checkpoint_path: str, policy) -> dict:
    """export_metadata, and for a student (`policy.kind`) its cameras under "depth"."""
    metadata = export_metadata(env, env_cfg, task, checkpoint_path)
    if policy.kind == "student":
        metadata["depth"] = depth_metadata(env, env_cfg, policy.cameras, bool(policy.model.use_remote_flag))
    return metadata


def depth_metadata(env, env_cfg, cameras, remote_flag_input: bool) -> dict:
    """A student's camera settings for deployment: images, processing, timing, poses and the b_t input."""
    c, exo, cam, dt = env_cfg.depth, env_cfg.exo_camera, env.depth.sensor.cfg, env.dt
    mjm, ego = env.scene.mjm, env.scene.ego_camera
    top, bottom, left, right = cam.crop
    return {
        "cameras": list(cameras),
        "resolution": {"width": cam.width, "height": cam.height},
        "hfov_deg": cam.hfov_deg,
        "vfov_deg": cam.fovy_deg,
        "depth": "planar (camera-z) metres; invalid / beyond range read as the far clip",
        "clip_m": [cam.d_min, cam.d_max],
        "crop": {"top": top, "bottom": bottom, "left": left, "right": right},
        "resize": list(cam.resize),
        "interpolation": cam.interpolation,
        "normalisation": "(clip(d, d_min, d_max) - d_min) / (d_max - d_min) - 0.5, clipped again after resizing",
        "update_rate_hz": 1.0 / (c.update_interval * dt),
        "update_interval_steps": c.update_interval,
        "latency_s": c.latency_steps * dt,
        "latency_steps": c.latency_steps,
        "remote_flag_input": remote_flag_input,
        "dropped_exo": "exo image zeros and b_t = 0",
        "ego_mount": {"pos_base": mjm.cam_pos[ego].tolist(), "quat_base_wxyz": mjm.cam_quat[ego].tolist(),
                      "frame": "MuJoCo camera axes (x right, y up, looking along -z), nominal pitch"},
        "exo_offset_world_m": list(exo.offset),
        "exo_sphere_radius_m": exo.sphere_radius,
        "exo_angle_noise_deg": list(exo.angle_range_deg),
        "dropout_mode": DropoutMode.parse(env_cfg.remote_dropout.mode).value,
        "training_laws": env_cfg.env.training_laws,  # paper | reference (legged_gym/utils/training_laws.py)
    }
