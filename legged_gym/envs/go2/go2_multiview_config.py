"""Phase-2 student tasks: the four vision configurations of the paper.

| task | cameras | remote dropout (RD) in training | b_t input |
|---|---|---|---|
| go2_multiview_ego     | onboard only (baseline) | –   | no  |
| go2_multiview_exo     | remote only             | off | no  |
| go2_multiview_exo_rd  | remote only             | on  | yes |
| go2_multiview_nord    | both                    | off | no  |
| go2_multiview         | both                    | on  | yes |
Each takes R_s (`exo_camera.sphere_radius`) and the sphere law from its config, and trains under the
paper's laws or the released code's (`env.training_laws`, set by train.py --laws:
legged_gym/utils/training_laws.py).
"""

from legged_gym.envs.base.legged_robot_config import Go2ParkourCfg, Go2ParkourCfgPPO
from legged_gym.sensors.depth import DepthCameraCfg
from legged_gym.sensors.dropout import RemoteDropoutCfg
from legged_gym.sensors.remote_camera import EgoCameraCfg, ExoCameraCfg
from legged_gym.utils.config import BaseConfig


class Go2MultiviewCfg(Go2ParkourCfg):
    class env(Go2ParkourCfg.env):
        kind = "student"
        num_envs = 4096
        # The law set the sensor and randomisation settings below follow: "paper" (these settings) or
        # "reference" (the released code's training), applied by utils/training_laws.py.
        training_laws = "paper"

    class terrain(Go2ParkourCfg.terrain):
        preset = "camera"  # the baseline's distillation terrain: 10 × 20 tiles at 10 cm, demo courses

    class control(Go2ParkourCfg.control):
        action_delay = 1  # the baseline distils with --delay (one control step)
        delay_switch_env_steps = None

    # The sensors' own configs, as sections: a task overrides a field in its subclass body.
    class depth_camera(DepthCameraCfg):
        """Both cameras' images: resolution, field of view, clip range, crop and resize."""

    class exo_camera(ExoCameraCfg):
        """The remote camera's pose: offset from the base (the reference's drone pose), angle noise
        ~ U(−5°, 5°) each, R_s (`sphere_radius`, m) and its law, when the pose is redrawn."""

    class ego_camera(EgoCameraCfg):
        """The onboard camera's mounting pitch, U(lo, hi) per episode (positive looks down)."""

    class remote_dropout(RemoteDropoutCfg):
        """Remote dropout (RD): `mode` random | off | full, `law` paper | reference."""

    class depth:
        cameras = "both"  # both | ego | exo
        update_interval = 5  # control steps per frame: 10 Hz
        latency_steps = 1  # 20 ms: a frame reaches the policy one control step after rendering
        # A new episode's first frame reaches at most this many worlds at once (the rest one latency later),
        # so the student's pass at a render step encodes a batch of this size (~1% of 4,096 worlds start
        # an episode per frame in training); 0: no bound, all at once.
        max_first_frames = 256
        use_remote_flag = True


class Go2MultiviewCfgDAgger(BaseConfig):
    seed = 1
    runner_class_name = "rsl_rl_ext.runners.student_runner:StudentRunner"

    class algorithm:
        class_name = "rsl_rl_ext.algorithms.dagger:DAgger"
        num_learning_epochs = 1
        # Env groups replayed in turn: 8 × 5 windows = 40 Adam steps of 512 envs × 24 steps per
        # iteration at 4,096 envs, the baseline's ~11.5k samples per step (see dagger.py).
        num_mini_batches = 8
        gradient_length = 24  # truncated BPTT window, control steps (divides num_steps_per_env)
        learning_rate = 1e-3
        max_grad_norm = 1.0
        optimizer = "adam"
        # bfloat16 autocast of the replay's student pass (loss, gradients, Adam in float32): on the CPU the
        # losses within 0.4% and the gradient's cosine 0.9996 of float32's (tests/test_student.py); off: on
        # an H100 the update took 0.97 s instead of 0.77 (docs/performance.md)
        use_mixed_precision = False
        # each window's step replayed as a CUDA graph (dagger.py): 0.46 s per update against 1.11 s eager on
        # an H100. With deterministic kernels the graphed update equals the eager one exactly; without them
        # the eager update differs from itself as much (benchmarks/bench_dagger_update.py, docs/performance.md)
        cuda_graph = True
        # the rollout's student and teacher pass replayed as a CUDA graph per frames hint (dagger.py): on an
        # H100 at 4,096 envs the stored actions and labels equal the eager pass's to the bit, and the host
        # issues a step in 0.58 ms instead of 6.3 (bench_dagger_update.py --variants slots_act_graph)
        cuda_graph_act = True

    class student:
        class_name = "rsl_rl_ext.modules.student:MultiViewStudent"
        cameras = "both"
        use_remote_flag = True
        backbone = "compact"  # "baseline": the reference 62400→128 CNN (≈206 MB checkpoint)
        true_yaw_from = 0.6  # rad; in training the head takes the true Δψ where |Δψ| ≥ this (EP), None: never
        head_velocity = "estimated"  # the head's base velocity: v̂ (deployable) or "true" (the released code's)
        freeze_history_encoder = True  # the teacher's ROA history encoder stays as copied; False: fine-tuned (issue 42)
        hidden_dims = [512, 256, 128]
        activation = "elu"

    class teacher:
        class_name = "rsl_rl_ext.modules.teacher:ParkourTeacher"
        hidden_dims = [512, 256, 128]
        activation = "elu"
        distribution_cfg = {"class_name": "rsl_rl_ext.modules.distribution:SyncFreeGaussianDistribution",
                            "init_std": 1.0}
        use_history_latent = True  # the teacher labels from its deployable path

    class runner(Go2ParkourCfgPPO.runner):
        experiment_name = "go2_multiview"
        num_steps_per_env = 120  # 24 depth frames per iteration, as the baseline
        max_iterations = 10000
        obs_groups = {
            "student": ["policy", "depth_ego", "depth_exo", "remote_flag", "depth_fresh"],
            "teacher": ["policy"],
        }
        teacher_checkpoint = None  # teacher run folder or model_N.pt (--teacher)
        float16_obs_groups = ["depth_ego", "depth_exo"]


# the observation groups of each camera choice's images: the student reads, and the DAgger storage keeps, these
CAMERA_GROUPS = {"both": ["depth_ego", "depth_exo"], "ego": ["depth_ego"], "exo": ["depth_exo"]}


def variant(cameras: str, dropout: bool, base_env=Go2MultiviewCfg, base_train=Go2MultiviewCfgDAgger):
    """Env and train configs of one vision configuration (the flag b_t goes with dropout)."""
    env_cfg, train_cfg = base_env(), base_train()
    env_cfg.depth.cameras = cameras
    env_cfg.remote_dropout.mode = "random" if dropout else "off"
    env_cfg.depth.use_remote_flag = dropout
    train_cfg.student.cameras = cameras
    train_cfg.student.use_remote_flag = dropout
    unread = set(CAMERA_GROUPS["both"]) - set(CAMERA_GROUPS[cameras])
    groups = train_cfg.runner.obs_groups
    train_cfg.runner.obs_groups = {**groups, "student": [g for g in groups["student"] if g not in unread]}
    return env_cfg, train_cfg
