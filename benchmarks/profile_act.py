"""Profile the rollout: the GPU kernels of the policy pass (``alg.act``) and of the env step, summed by name.

    python benchmarks/profile_act.py --task go2_multiview --teacher pretrained/go2_parkour_teacher --device cuda:0

Builds the task and its runner as train.py does, runs `--warmup` iterations (graph captures), then
`--steps` more rollout steps under the torch profiler, `alg.act`, `env.step` and `alg.process_env_step`
each in a range of its own; a kernel counts for the range whose op launched it. Per step: the kernels'
milliseconds and launches of each part, and the longest kernels of the policy pass. The rollout runs
eagerly (the env's post-physics graph and the policy pass's graph off): the kernels of a replayed
graph are tied to no op, and on a card this profile credited the graphed policy pass with 9 kernels a step.
"""

import argparse
import sys

import torch
import warp as wp
from torch.profiler import ProfilerActivity, profile, record_function

import legged_gym.envs  # noqa: F401
from legged_gym.utils.cli import default_device

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import (add_config_flags, assignment_suffix, command_line, commit, composed_configs,  # noqa: E402
                    device_name, warmed_runner, write_result)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_multiview")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--teacher", help="student tasks: teacher run folder or model_N.pt")
    p.add_argument("--rows", type=int, default=25, help="policy kernels listed, the longest first")
    add_config_flags(p)
    args = p.parse_args()
    cuda = args.device.startswith("cuda")
    if not cuda:  # a dry run of the script: the CPU has no kernels to count
        wp.set_device("cpu")
    env_cfg, train_cfg = composed_configs(args)
    env_cfg.sim.graph_env_step = False  # every kernel launched by an op of its range
    if hasattr(train_cfg.algorithm, "cuda_graph_act"):
        train_cfg.algorithm.cuda_graph_act = False
    with warmed_runner(args.task, env_cfg, train_cfg, args.device, args.teacher, args.warmup) as (env, runner):
        parts, policy_kernels = profiled_steps(runner, env, args.steps, cuda)
    per_step = {name: {"ms": ms / args.steps, "launches": n / args.steps} for name, (n, ms) in parts.items()}
    top = sorted(policy_kernels.items(), key=lambda item: -item[1][1])[: args.rows]
    result = {
        "benchmark": "profile_act", "task": args.task, "device": device_name(args.device),
        "num_envs": args.num_envs, "steps": args.steps, "kernel_ms_per_step": per_step,
        "policy_top_kernels": [{"name": name[:160], "launches_per_step": n / args.steps, "ms_per_step": ms / args.steps}
                               for name, (n, ms) in top],
        "commit": commit(), "command": command_line("profile_act.py", args),
    }
    for name, row in per_step.items():
        print(f"{name:8s} {row['ms']:7.3f} ms/step in {row['launches']:7.1f} kernels")
    for row in result["policy_top_kernels"]:
        print(f"  {row['ms_per_step']:7.3f} ms {row['launches_per_step']:6.1f}×  {row['name'][:110]}")
    suffix = "" if args.task == "go2_multiview" else f"_{args.task}"
    suffix += assignment_suffix(args)
    write_result("profile_act", result, suffix)


def profiled_steps(runner, env, steps: int, cuda: bool):
    """`steps` rollout steps under the profiler; ({part: (kernels, ms)}, {policy kernel: (count, ms)}), each
    kernel in the part (a profiler range around alg.act, env.step, alg.process_env_step) that launched it."""
    alg = runner.alg
    obs = env.get_observations().to(runner.device)
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    sync()
    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if cuda else [])
    with torch.inference_mode(), profile(activities=activities) as prof:
        for _ in range(steps):
            with record_function("policy"):
                actions = alg.act(obs)
            with record_function("env"):
                obs, rewards, dones, extras = env.step(actions.to(env.device))
            with record_function("storage"):
                alg.process_env_step(obs, rewards, dones, extras)
        sync()
    parts, policy = {}, {}
    for event in prof.events():
        if event.name not in ("policy", "env", "storage") or event.cpu_parent is not None:
            continue
        for kernel in launched(event):
            n, ms = parts.get(event.name, (0, 0.0))
            parts[event.name] = (n + 1, ms + kernel.duration / 1e3)
            if event.name == "policy":
                c, m = policy.get(kernel.name, (0, 0.0))
                policy[kernel.name] = (c + 1, m + kernel.duration / 1e3)
    return parts, policy


def launched(event):
    """The kernels that `event` and the ops under it launched (a graph's replay: every kernel of the graph)."""
    yield from event.kernels
    for child in event.cpu_children:
        yield from launched(child)


if __name__ == "__main__":
    main()
