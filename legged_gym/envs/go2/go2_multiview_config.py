"""Phase-2 student tasks: the four vision configurations of the paper.

| task | cameras | remote dropout (RD) in training | b_t input |
|---|---|---|---|
| go2_multiview_ego     | onboard only (baseline) | –   | no  |
| go2_multiview_exo     | remote only             | off | no  |
| go2_multiview_exo_rd  | remote only             | on  | yes |
| go2_multiview_nord    | both                    | off | no  |
| go2_multiview         | both                    | on  | yes |
Each takes R_s (`depth.sphere_radius`) and the sphere law from its config.
"""

from legged_gym.envs.go2.go2_parkour_config import Go2ParkourCfg, Go2ParkourCfgPPO


class Go2MultiviewCfg(Go2ParkourCfg):
    class env(Go2ParkourCfg.env):
        num_envs = 4096

    class terrain(Go2ParkourCfg.terrain):
        preset = "camera"  # the baseline's distillation terrain: 10 × 20 tiles at 10 cm, demo courses

    class control(Go2ParkourCfg.control):
        action_delay = 1  # the baseline distils with --delay (one control step)

    class depth:
        cameras = "both"  # both | ego | exo
        update_interval = 5  # control steps per frame: 10 Hz
        latency_steps = 1  # 20 ms: a frame reaches the policy one control step after rendering
        exo_offset = (0.27, 0.0, 1.03)  # m from the base, world frame (the reference's drone pose)
        exo_angle_noise_deg = 5.0  # roll, pitch, yaw ~ U(−5°, 5°)
        sphere_radius = 0.0  # R_s (m)
        sphere_law = "paper"  # paper: R·cbrt(U)·X/|X| ; reference: cbrt(U(0, R))·X/|X|
        exo_resample = "frame"  # frame | episode
        ego_pitch_noise_deg = 5.0
        dropout_mode = "random"  # random | off | full
        dropout_law = "paper"  # paper | reference
        use_remote_flag = True


class Go2MultiviewCfgDAgger(Go2ParkourCfgPPO):
    runner_class_name = "rsl_rl_ext.runners.student_runner:StudentRunner"

    class runner(Go2ParkourCfgPPO.runner):
        experiment_name = "go2_multiview"
        num_steps_per_env = 120  # 24 depth frames per iteration, as the baseline
        max_iterations = 10000
        obs_groups = {
            "student": ["policy", "depth_ego", "depth_exo", "remote_flag", "depth_fresh"],
            "teacher": ["policy"],
        }
        teacher = None  # teacher run folder or checkpoint (--teacher)
