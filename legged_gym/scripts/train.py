"""Train a task: `python legged_gym/scripts/train.py --task go2_parkour_teacher --headless`.

Logs, TensorBoard events, config.json and model_N.pt go to logs/<experiment>/<date_run>/.
"""

import sys

import warp as wp

import legged_gym.envs  # noqa: F401  (registers the tasks)
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import make_runner, save_configs


def train(args):
    env_cfg, train_cfg = task_registry.get_cfgs(args.task)
    cli.apply_overrides(args, env_cfg, train_cfg)
    if args.device == "cpu":
        wp.set_device("cpu")
    r = train_cfg.runner
    resume_path = checkpoints.resolve_checkpoint(r.experiment_name, r.load_run, r.checkpoint) if r.resume else None
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    log_dir = checkpoints.new_run_dir(r.experiment_name, r.run_name)
    runner = make_runner(env, train_cfg, log_dir, args.device)
    if resume_path is not None:
        print(f"[train] resuming from {resume_path}")
        runner.load(resume_path)
        runner.current_learning_iteration += 1  # the loaded iteration is done; continue after it
    save_configs(log_dir, env_cfg, train_cfg, {"task": args.task, "resumed_from": resume_path, "argv": sys.argv})
    print(f"[train] task {args.task}, {env.num_envs} envs on {args.device}, logging to {log_dir}")
    runner.learn(num_learning_iterations=r.max_iterations, init_at_random_ep_len=True)
    return log_dir


def main(argv=None):
    args = cli.train_parser().parse_args(argv)
    try:
        train(args)
    except (checkpoints.CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {err}")


if __name__ == "__main__":
    main()
