"""The env's post-physics step replayed as a CUDA graph against the eager step: same state, less time.

    python benchmarks/check_env_graph.py --device cuda:0 --num_envs 4096 [--task go2_multiview]

Builds the task, shortens the push interval so both graphs (push / no push) are captured, and
steps it under random actions. At each of --check_steps steps it runs the physics once, saves
every tensor of the env's state and the RNG, runs the post-physics step eagerly, restores, and
replays the graph; every state tensor must then match (exit 1 otherwise). Resets happen along
the way (random actions fall). Then it times --steps env steps (the whole `env.step`) with the
graph and eagerly. With --compile (sim.compile_env_step) the graph replays the compiled phases and the
eager reference runs the plain methods, so the check covers torch.compile too; the timings both use them.
JSON: results/benchmarks/check_env_graph_<card>_<envs>[_<task>][_compiled].json (the task named unless the teacher).
"""

import argparse
import contextlib
import json
import sys

import torch

import legged_gym.envs  # noqa: F401
from legged_gym.envs.base.legged_robot import COMPILED_PHASES
from legged_gym.utils.step_graph import GraphedStep, StateSlots
from legged_gym.runs import RunSpec, compose
from legged_gym.utils.task_registry import task_registry

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import command_line, commit, device_name, max_gap, timed, write_result  # noqa: E402


def snapshot(slots: StateSlots) -> dict:
    return {k: (t, t.clone()) for k, t in slots.tensors().items()}


def restore(slots: StateSlots, saved: dict):
    for k, (tensor, value) in saved.items():
        tensor.copy_(value)
        slots.bind(k, tensor)


@contextlib.contextmanager
def uncompiled(env):
    """The env's phases as the plain methods (sim.compile_env_step binds compiled ones on the instance)."""
    own = {name: env.__dict__.pop(name) for name in COMPILED_PHASES if name in env.__dict__}
    try:
        yield
    finally:
        env.__dict__.update(own)


def compare_step(env, graphed: GraphedStep, actions: torch.Tensor) -> dict:
    """Physics once, then the post-physics step eagerly and by replay from the same state."""
    env._apply_actions(actions)
    env.sim.step()
    env.common_step_counter += 1
    push = env._push_due()
    slots = graphed.slots
    saved, rng = snapshot(slots), env.gen.get_state()
    with uncompiled(env):
        env._post_physics_step(push)
    eager = {k: t.clone() for k, t in slots.tensors().items()}
    restore(slots, saved)
    env.gen.set_state(rng)
    graphed(push)
    worst, where = 0.0, None
    for k, t in slots.tensors().items():
        gap = max_gap(t, eager[k]) if k in eager else 0.0
        if gap > worst:
            worst, where = gap, slots.name(k)
    env._update_sensors()
    return {"push": push, "resets": int(env.reset_buf.sum()), "worst_gap": worst, "worst_slot": where}


def timed_steps(env, steps: int, gen: torch.Generator) -> float:
    actions = torch.randn(env.num_envs, env.num_actions, device=env.device, generator=gen)
    _, seconds = timed(lambda: [env.step(actions) for _ in range(steps)])
    return env.num_envs * steps / seconds


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_parkour_teacher")
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--check_steps", type=int, default=60)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--atol", type=float, default=1e-5)
    p.add_argument("--compile", action="store_true", help="sim.compile_env_step on (the eager reference plain)")
    args = p.parse_args()
    if not args.device.startswith("cuda"):
        raise SystemExit("check_env_graph.py needs a CUDA device: the graphs exist only there")
    env_cfg, _, _ = compose(RunSpec(task=args.task))
    env_cfg.env.num_envs = args.num_envs
    env_cfg.sim.compile_env_step = args.compile
    env, _ = task_registry.make_env(args.task, env_cfg, device=args.device)
    graphed = env._post_physics
    if not isinstance(graphed, GraphedStep):
        raise SystemExit("the task's config has sim.graph_env_step off")
    env.push_interval = 7  # both keys within the first steps
    gen = torch.Generator(device=args.device).manual_seed(0)
    with torch.inference_mode():
        for _ in range(30):  # each key's eager call (and homed warm-up) and its capture
            env.step(torch.randn(env.num_envs, env.num_actions, device=env.device, generator=gen))
        if len(graphed.graphs) != 2:
            raise SystemExit(f"expected the push and no-push graphs, captured {list(graphed.graphs)}")
        captured = dict(graphed.graphs)
        checks = [compare_step(env, graphed, 2 * torch.randn(env.num_envs, env.num_actions, device=env.device,
                                                             generator=gen)) for _ in range(args.check_steps)]
        if graphed.graphs != captured:  # else some comparisons ran eager against eager
            raise SystemExit("the graphs were rebuilt during the comparison: the env's objects changed")
        env.push_interval = int(round(env.cfg.domain_rand.push_interval_s / env.dt))
        graphed_rate = timed_steps(env, args.steps, gen)
        env._post_physics = env._post_physics_step
        eager_rate = timed_steps(env, args.steps, gen)
        env._post_physics = graphed
    worst = max(checks, key=lambda c: c["worst_gap"])
    agree = all(c["worst_gap"] <= args.atol for c in checks)
    result = {
        "benchmark": "check_env_graph",
        "task": args.task,
        "device": device_name(args.device),
        "num_envs": args.num_envs,
        "env_steps_per_s": graphed_rate,
        "env_steps_per_s_eager": eager_rate,
        "speedup": graphed_rate / eager_rate,
        "agree": agree,
        "max_abs_diff": worst["worst_gap"],
        "worst_slot": worst["worst_slot"],
        "checked_steps": len(checks),
        "checked_resets": sum(c["resets"] for c in checks),
        "checked_push_steps": sum(c["push"] for c in checks),
        "graph_state_tensors": len(graphed.bound),
        "graph_homes": len(graphed.homes),
        "compile_env_step": args.compile,
        "commit": commit(),
        "command": command_line("check_env_graph.py", args),
    }
    print(json.dumps(result, indent=2))
    suffix = "" if args.task == "go2_parkour_teacher" else f"_{args.task}"
    write_result("check_env_graph", result, suffix + ("_compiled" if args.compile else ""))
    sys.exit(0 if agree else 1)


if __name__ == "__main__":
    main()
