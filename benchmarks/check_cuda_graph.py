"""The PPO + ROA update replayed as CUDA graphs against the eager update: same numbers, less time.

    python benchmarks/check_cuda_graph.py --device cuda:0 --num_envs 4096

Builds the teacher task and runner as train.py does and trains two iterations (a history-latent
iteration and a privileged-latent one, so both graphs are captured). It then learns the next
rollout twice from one saved state, replaying the graphs and eagerly, once as a privileged-latent
iteration and once as a history-latent one (whose eager adaptation update follows). For every
parameter, buffer, optimiser state and the learning rate, the gap between the two results must
stay within --rtol of the change the update made to that tensor (exit 1 otherwise; 0 when both
paths run the same kernels bit for bit). Each path is then timed on that rollout --repeats times.
JSON: results/benchmarks/check_cuda_graph_<card>_<envs>.json, where env_steps_per_s is the
learning phase's (rollout env-steps / graphed update seconds).
"""

import argparse
import json
import sys
import tempfile

import torch

import legged_gym.envs  # noqa: F401
from legged_gym.runs import RunSpec, compose
from legged_gym.utils.task_registry import task_registry
from legged_gym.utils.training import make_runner

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import command_line, commit, device_name, timed, worst_gap_over_change, write_result  # noqa: E402


def state_tensors(alg) -> list:
    """Every tensor an update changes, in a fixed order: parameters and buffers, optimiser states, lr."""
    tensors = [*alg.actor.state_dict(keep_vars=True).values(), *alg.critic.state_dict(keep_vars=True).values()]
    for optimizer in (alg.optimizer, alg.estimator_optimizer, alg.adaptation_optimizer):
        for state in optimizer.state.values():
            tensors += [v for v in state.values() if torch.is_tensor(v)]
    return tensors + [alg._lr]


def compare(alg, update, iteration: int) -> dict:
    """Learn the stored rollout as `iteration` by graph replay and, from the same state (tensors
    restored in place, the RNG rewound), eagerly. Returns the largest gap/change ratio over the
    state tensors (a tensor the update left unchanged must come out identical) and both loss dicts."""
    saved = [t.detach().clone() for t in state_tensors(alg)]
    rng = torch.cuda.get_rng_state(alg.device)
    alg.set_iteration(iteration)
    graphed = update()
    after_graph = [t.detach().clone() for t in state_tensors(alg)]
    with torch.no_grad():
        for t, s in zip(state_tensors(alg), saved):
            t.copy_(s)
    torch.cuda.set_rng_state(rng, alg.device)
    alg.set_iteration(iteration)
    graphs, alg._graphed = alg._graphed, None
    try:
        eager = update()
    finally:
        alg._graphed = graphs
    worst = worst_gap_over_change(after_graph, state_tensors(alg), saved)
    return {"worst_gap_over_change": worst, "losses": {"graphed": graphed, "eager": eager}}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--rtol", type=float, default=1e-2)
    args = p.parse_args()
    if not args.device.startswith("cuda"):
        raise SystemExit("check_cuda_graph.py needs a CUDA device: the graphs exist only there")
    env_cfg, train_cfg, _ = compose(RunSpec(task="go2_parkour_teacher"))
    env_cfg.env.num_envs = args.num_envs
    env, _ = task_registry.make_env("go2_parkour_teacher", env_cfg, device=args.device)
    with tempfile.TemporaryDirectory() as log_dir:
        runner = make_runner(env, train_cfg, log_dir, args.device)
        alg = runner.alg
        if not alg.cuda_graph:
            raise SystemExit("the algorithm config has cuda_graph off")
        runner.learn(2, init_at_random_ep_len=True)
        update, report = alg.update, {}

        def compare_then_time():
            iteration, graphs = alg.iteration, alg._graphed
            history = iteration + alg.dagger_update_freq - iteration % alg.dagger_update_freq
            report["privileged"] = compare(alg, update, iteration)
            report["history"] = compare(alg, update, history)
            for path, path_graphs in (("graphed", graphs), ("eager", None)):  # timing only: the state drifts
                alg._graphed = path_graphs
                report[path] = [timed(lambda: (alg.set_iteration(iteration), update()))[1]
                                for _ in range(args.repeats)]
            alg._graphed = graphs
            return report["privileged"]["losses"]["eager"]

        alg.update = compare_then_time
        runner.learn(1)
    steps = train_cfg.runner.num_steps_per_env * args.num_envs
    graphed_s, eager_s = min(report["graphed"]), min(report["eager"])
    worst = max(report[k]["worst_gap_over_change"] for k in ("privileged", "history"))
    result = {
        "benchmark": "check_cuda_graph",
        "task": "go2_parkour_teacher",
        "device": device_name(args.device),
        "num_envs": args.num_envs,
        "env_steps_per_s": steps / graphed_s,
        "update_seconds_graphed": graphed_s,
        "update_seconds_eager": eager_s,
        "speedup": eager_s / graphed_s,
        "worst_gap_over_change": worst,
        "agree": worst <= args.rtol,
        "paths": {k: report[k] for k in ("privileged", "history")},
        "commit": commit(),
        "command": command_line("check_cuda_graph.py", args),
    }
    print(json.dumps(result, indent=2))
    write_result("check_cuda_graph", result)
    sys.exit(0 if result["agree"] else 1)


if __name__ == "__main__":
    main()
