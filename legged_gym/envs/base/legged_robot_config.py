"""The Go2 parkour task's configuration: the scandot teacher's env and PPO training, legged_gym style. The
student tasks (envs/go2/go2_multiview_config.py) subclass it.

Numbers follow the paper, then the extreme-parkour baseline (docs/references.md, T5).
"""

from legged_gym.sensors.scandots import ScandotCfg
from legged_gym.sim.backend import SimCfg
from legged_gym.sim.randomization import DomainRandCfg
from legged_gym.utils.config import BaseConfig


class Go2ParkourCfg(BaseConfig):
    seed = 1

    class env:
        # What the task trains and plays: "teacher" (scandots and privileged state, PPO) or "student"
        # (depth cameras, `depth.cameras`, DAgger); checked against the env class when it is built.
        kind = "teacher"
        num_envs = 6144  # the baseline teacher's (24 steps → 147,456 samples per PPO iteration)
        episode_length_s = 20.0
        num_actions = 12
        history_len = 10
        num_goals = 8
        next_goal_threshold = 0.3  # m (Go2 reference)
        reach_goal_delay = 0.1  # s inside the radius before the goal counts

    class terrain:
        preset = "teacher"  # teacher | camera | eval  (terrain/config.py)
        num_rows = None  # None: the preset's value
        num_cols = None
        horizontal_scale = None  # height-grid cell (m)
        proportions = None  # tile type shares, e.g. {"gap": 0.5, "step": 0.5} (None: the preset's)
        y_range = None  # lateral band of the obstacles' goals (m)
        max_init_terrain_level = 5
        curriculum = True
        # Curriculum (baseline): up when walked > 0.8·v_cmd·T, down when < 0.4·v_cmd·T.
        move_up_ratio = 0.8
        move_down_ratio = 0.4
        only_type = None  # e.g. "gap": every tile of this type (play / evaluation)
        difficulty = None  # fixed difficulty with only_type
        # Curriculum off (evaluation): tile types drawn per tile, or by column as the released
        # evaluation; envs take the tiles in turn (env i on tile i mod rows·cols), or by column as the
        # released code (column ⌊i·cols/N⌋, row drawn U{0..rows−1}).
        types_by_column = False
        env_assignment = "in_turn"  # in_turn | by_column
        # Evaluation conditions run side by side as equal blocks of worlds (legged_gym/eval/runner.py):
        # each block takes the tiles a standalone run of its size would, the same in every block, so
        # the conditions are compared on the same tiles (N above is then the block's size).
        condition_blocks = 1
        seed = None  # the tiles' seed; None: the env's (an evaluation keeps its tiles across runs' env seeds)

    class commands:
        lin_vel_x = (0.3, 0.8)  # m/s
        resampling_time = 6.0  # s

    class init_state:
        base_height = 0.34  # m above the spawn ground; the feet touch down within a few steps
        default_joint_angles = {  # PD target at action 0
            "FL_hip_joint": 0.1, "FR_hip_joint": -0.1, "RL_hip_joint": 0.1, "RR_hip_joint": -0.1,
            "FL_thigh_joint": 0.8, "FR_thigh_joint": 0.8, "RL_thigh_joint": 1.0, "RR_thigh_joint": 1.0,
            "FL_calf_joint": -1.5, "FR_calf_joint": -1.5, "RL_calf_joint": -1.5, "RR_calf_joint": -1.5,
        }
        joint_noise = 0.1  # reset noise U(−n, n) rad around the default (baseline: U(0, 0.9), see README)

    class control:
        stiffness = 30.0  # Kp, N·m/rad
        damping = 0.6  # Kd, N·m·s/rad
        action_scale = 0.25
        clip_actions = 4.8  # = 1.2 rad / action_scale, as the baseline (physics steps per action: sim.decimation)
        action_delay = 0  # control steps (0 or 1)
        # The baseline's teacher switches the delay 0 → 1 after 8000 iterations of 24 steps;
        # None keeps action_delay for the whole run.
        delay_switch_env_steps = 24 * 8000

    class domain_rand(DomainRandCfg):
        """The domain randomisation (the randomiser's own config, legged_gym/sim/randomization.py: override a
        field here)."""

    class rewards:
        only_positive_rewards = True

        class scales:
            tracking_goal_vel = 1.5
            tracking_yaw = 0.5
            lin_vel_z = -1.0
            ang_vel_xy = -0.05
            dof_error = -0.04
            dof_acc = -2.5e-7  # the paper's weight of 1 is a typo (every step would clip to 0)
            hip_pos = -0.5
            collision = -10.0
            action_rate = -0.1
            delta_torques = -1.0e-7
            torques = -1.0e-5
            feet_stumble = -1.0
            feet_edge = -1.0

    class scandots(ScandotCfg):
        """The teacher's height samples around the base (the sensor's own config: override a field here)."""

    class normalization:
        ang_vel = 0.25
        lin_vel = 2.0
        dof_vel = 0.05
        clip_observations = 100.0

    class sim(SimCfg):
        """The simulator's config (legged_gym/sim/backend.py: physics step, control decimation, contact
        pools, CUDA graph; override a field here), and the env's own choice below."""

        # On a GPU, replay the post-physics step (observations, rewards, resets) as one CUDA graph;
        # benchmarks/check_env_graph.py compares it with the eager step.
        graph_env_step = True
        # torch.compile the post-physics phases that draw no random numbers (COMPILED_PHASES in
        # legged_robot.py), so that their ~400 small kernels, which a CUDA graph still runs one by one,
        # become a few fused ones; each compiles once per process (about a minute on a GPU host).
        compile_env_step = False


class Go2ParkourCfgPPO(BaseConfig):
    seed = 1
    runner_class_name = "rsl_rl_ext.runners.teacher_runner:TeacherRunner"

    class algorithm:
        class_name = "rsl_rl_ext.algorithms.ppo_roa:PPOROA"
        learning_rate = 2e-4
        schedule = "adaptive"
        desired_kl = 0.01
        clip_param = 0.2
        value_loss_coef = 1.0
        use_clipped_value_loss = True
        entropy_coef = 0.01
        gamma = 0.99
        lam = 0.95
        max_grad_norm = 1.0
        num_learning_epochs = 5
        num_mini_batches = 4
        # ROA: β ramps 0 → 0.1 from update 2000 over 3000 updates; adaptation every 20 iterations.
        priv_reg_coef_schedule = [0.0, 0.1, 2000, 3000]
        estimator_learning_rate = 1e-4
        adaptation_learning_rate = 2e-4
        dagger_update_freq = 20
        # On one CUDA device, replay each minibatch update as a captured CUDA graph (same numbers,
        # a fraction of the launches; benchmarks/check_cuda_graph.py compares it with the eager update).
        cuda_graph = True

    class actor:
        class_name = "rsl_rl_ext.modules.teacher:ParkourTeacher"
        hidden_dims = [512, 256, 128]
        activation = "elu"
        distribution_cfg = {"class_name": "rsl_rl_ext.modules.distribution:SyncFreeGaussianDistribution",
                            "init_std": 1.0}
        use_history_latent = False

    class critic:
        class_name = "rsl_rl.models:MLPModel"
        hidden_dims = [512, 256, 128]
        activation = "elu"
        obs_normalization = False

    class runner:
        num_steps_per_env = 24
        max_iterations = 15000
        save_interval = 100  # model_N.pt of these multiples stay
        # the latest iteration's checkpoint is written once this many seconds have passed since the last
        # write (0: every iteration), so a SIGKILL loses about this much; SIGTERM and Ctrl-C keep the last
        # complete iteration whatever it is
        latest_save_interval_s = 30.0
        experiment_name = "go2_parkour_teacher"
        run_name = ""
        logger = "tensorboard"
        resume = False
        load_run = -1
        checkpoint = -1
        obs_groups = {"actor": ["policy"], "critic": ["policy"]}
        # rsl-rl's per-step NaN check reads the outputs back every step; the algorithms check the
        # whole rollout once per iteration instead (rsl_rl_ext.algorithms.rollout_checks).
        check_for_nan = False
        # float32 matmuls on TF32 tensor cores (CUDA only; a process-wide torch setting made when the
        # runner is built): the 20 minibatch updates of PPO are compute-bound in plain float32.
        tf32_matmul = True
