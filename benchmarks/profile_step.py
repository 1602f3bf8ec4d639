"""Profile the env step: the torch profiler's top operations, torch ops per step by phase, and (on
CUDA) a check for host syncs.

    python benchmarks/profile_step.py --device cuda:0 --num_envs 4096 [--task go2_multiview]

On CUDA the timed steps run under `torch.cuda.set_sync_debug_mode("warn")`, so every operation
that makes the host wait for the GPU inside the step path prints a warning with its stack.
With the post-physics step replayed as a CUDA graph (the default on a GPU), its ops are not issued
one by one and the count shows what is left outside the graph; `--eager` counts them by phase.
The op count per phase does not depend on the device or the number of envs: with small tensors on
a GPU each op costs its launch (several µs of host time), so the count bounds the step from below.
"""

import argparse
import collections
import json
import sys
import time
import warnings

import torch
from torch.profiler import ProfilerActivity, profile, record_function

import legged_gym.envs  # noqa: F401
from legged_gym.utils.cli import default_device

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import command_line, commit, device_name, make_env, write_result  # noqa: E402

# The step's phases (LeggedRobot methods); ops outside them (action handling, the extras) count as "step".
PHASES = ("_refresh_state", "_update_contacts", "_update_goals", "_check_termination", "_compute_reward",
          "_reset", "_sample_commands", "_compute_observations")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--rows", type=int, default=25, help="profiler table rows")
    p.add_argument("--eager", action="store_true",
                   help="run the post-physics step eagerly (sim.graph_env_step off) to see its ops by phase on a GPU")
    args = p.parse_args()
    cuda = args.device.startswith("cuda")
    env = make_env(args.task, args.num_envs, args.device,
                   configure=lambda env_cfg: setattr(env_cfg.sim, "graph_env_step", not args.eager))
    actions = torch.zeros(args.num_envs, env.num_actions, device=args.device)
    mark_phases(env)
    for _ in range(10):  # warm-up: kernel loads, graph capture
        env.step(actions)
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    sync()
    activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if cuda else [])
    if cuda:
        torch.cuda.set_sync_debug_mode("warn")
    t0 = time.time()
    with profile(activities=activities) as prof, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(args.steps):
            env.step(actions)
        sync()
    elapsed = time.time() - t0
    for warning in caught:
        print(warnings.formatwarning(warning.message, warning.category, warning.filename, warning.lineno))
    host_syncs = sum("synchroniz" in str(w.message) for w in caught) / args.steps if cuda else None
    if cuda:
        torch.cuda.set_sync_debug_mode("default")
    sort = "cuda_time_total" if cuda else "cpu_time_total"
    print(prof.key_averages().table(sort_by=sort, row_limit=args.rows))
    print(f"{args.steps} steps × {args.num_envs} envs in {elapsed:.2f} s under the profiler "
          f"({args.steps * args.num_envs / elapsed:,.0f} env-steps/s)")
    per_phase = ops_per_phase(prof, args.steps)
    print("torch ops per env step, by phase:", json.dumps(per_phase))
    write_result("profile_step", {
        "benchmark": "profile_step", "task": args.task, "device": device_name(args.device),
        "num_envs": args.num_envs, "env_steps_per_s": args.steps * args.num_envs / elapsed,
        "under_profiler": True, "graph_env_step": env.cfg.sim.graph_env_step, "host_syncs_per_step": host_syncs,
        "torch_ops_per_step": sum(per_phase.values()), "torch_ops_per_step_by_phase": per_phase,
        "commit": commit(), "command": command_line("profile_step.py", args),
    }, suffix="_eager" if cuda and args.eager else "")


def mark_phases(env) -> None:
    """Wrap each phase method of this env in a profiler range named after it."""
    for name in PHASES:
        method = getattr(env, name)

        def marked(*args, _method=method, _name=name, **kwargs):
            with record_function("phase" + _name):
                return _method(*args, **kwargs)

        setattr(env, name, marked)


def ops_per_phase(prof, steps: int) -> dict:
    """Outermost aten ops (those a Python line issues; their inner calls are not counted) per step,
    by the innermost phase range around them."""
    counts = collections.Counter()
    for event in prof.events():
        parent = event.cpu_parent
        if not event.name.startswith("aten::") or (parent is not None and not parent.name.startswith("phase")):
            continue
        counts[parent.name[len("phase_"):] if parent is not None else "step"] += 1
    return {name: count / steps for name, count in counts.most_common()}


if __name__ == "__main__":
    main()
