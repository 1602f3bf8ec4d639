"""The student's DAgger update alone, without the simulator: what a training iteration spends after
its rollout, measured on any machine with torch, rsl-rl and tensordict (no MuJoCo Warp to stage).

    python benchmarks/bench_dagger_update.py --run pretrained/go2_multiview --num_envs 4096 --device cuda:0

The run's config.json gives the update: the student, teacher and algorithm sections, the rollout length,
TF32, and the depth frames' schedule (env_cfg.depth.update_interval, latency_steps, max_first_frames). The
rollout is collected by DAgger.act from random observations of the student env's shapes, the images
delivered through the env's own DelayedFrameBuffer (a frame every update_interval steps, latency_steps
later, a new episode's first frame at once to at most max_first_frames worlds, `--max_first_frames` or the
run's) and episodes ending at random (`--reset_rate` per step). The
update's work depends on the shapes, the frame schedule and the resets, not on the values.

Variants (`--variants`, each from the same seed):
- slots: the env reports extras["frame_slot"], so a frame's render and delivery steps replay as one
  encoder pass and GRU step (the training's path);
- frame_steps: without it, one encoder pass and GRU step per frame step, as the replay was before slots
  (but with today's device indices: the host-list gathers it also had are gone from both);
- slots_bf16: slots under torch.autocast(bfloat16), a probe of what mixed precision would give (DAgger
  trains in float32; on CUDA only);
- slots_cudnn_benchmark: slots with cuDNN's autotuner picking the convolutions' algorithms for the
  update's fixed shapes (torch.backends.cudnn.benchmark; on CUDA only);
- slots_cuda_graph: slots with algorithm.cuda_graph on, each window's step replayed as a CUDA graph (on
  CUDA only). It is also checked against the eager update: one rollout learnt from one state both ways
  (the tensors restored in place, the RNG rewound), every window a replay, and the largest gap over the
  student's parameters, Adam's states and the recurrent state the next rollout starts from, relative to
  the change the update made to that tensor, within --rtol as check_cuda_graph.py asks of the teacher's;
  beside it the same gap between two eager updates from that state (`eager_against_itself`: the floor
  that atomics in cuDNN's and the gathers' backward kernels set) and the tensor with the worst gap;
- slots_cuda_graph_deterministic: the same with deterministic kernels (torch.use_deterministic_algorithms,
  cudnn.deterministic), where the eager update repeats itself and the graph's gap is its own;
- slots_act_graph: slots_cuda_graph with algorithm.cuda_graph_act on, the rollout's student and teacher
  pass replayed as a CUDA graph per bound on the fresh worlds (on CUDA only). It is also checked against the eager pass:
  two algorithms from one seed (the same weights), one rollout each over the same observations (the
  env's do not depend on the actions), the stored actions and teacher labels compared step by step.
Per variant: seconds per update (mean and SD over `--repeats`), the host's milliseconds per rollout step in
DAgger.act and process_env_step (`collect`), its split (the windows' student passes,
backward and Adam steps, the rest), Adam steps, GRU steps, peak memory and the torch operators one update
dispatches from the host (counted with a TorchDispatchMode over one more update: the host's work, which
bounds the update where the stream waits on it; a replayed graph is one launch, its copies a few ops).
"""

import argparse
import contextlib
import json
import os
import statistics
import sys
import time

import torch
from tensordict import TensorDict
from torch.utils._python_dispatch import TorchDispatchMode

from legged_gym.sensors.frame_buffer import DelayedFrameBuffer
from rsl_rl.env import VecEnv
from rsl_rl_ext.algorithms.dagger import DAgger
from rsl_rl_ext.modules.obs_layout import ObsLayout

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import (command_line, commit, device_name, gaps_over_change, update_breakdown,  # noqa: E402
                    worst_gap_over_change, write_result)

VARIANTS = {  # name → (frame slots reported, bfloat16 autocast, cuDNN autotuner, CUDA graphs of the update,
    # deterministic kernels, CUDA graphs of the rollout's pass)
    "slots": (True, False, False, False, False, False), "frame_steps": (False, False, False, False, False, False),
    "slots_bf16": (True, True, False, False, False, False),
    "slots_cudnn_benchmark": (True, False, True, False, False, False),
    "slots_cuda_graph": (True, False, False, True, False, False),
    "slots_cuda_graph_deterministic": (True, False, False, True, True, False),
    "slots_act_graph": (True, False, False, True, False, True),
}
IMAGE_SHAPE = (58, 87)  # DepthCameraCfg.resize: the network's input


class ScheduledStudentEnv(VecEnv):
    """Random observations in the student env's groups, images through a DelayedFrameBuffer as the env
    delivers them, its host-side schedule in extras, episodes ending with probability `reset_rate`."""

    def __init__(self, num_envs: int, num_actions: int, update_interval: int, delay: int, reset_rate: float,
                 slots: bool, device: str, seed: int, max_first_frames: int | None = None) -> None:
        self.num_envs, self.num_actions, self.device, self.cfg = num_envs, num_actions, device, {}
        self.max_episode_length = 1000
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.update_interval, self.reset_rate, self.slots = update_interval, reset_rate, slots
        self.gen = torch.Generator(device=device).manual_seed(seed)
        self.images = DelayedFrameBuffer(num_envs, (2, *IMAGE_SHAPE), update_interval, delay, device, torch.float16,
                                         max_first_frames=max_first_frames)
        self.num_obs = ObsLayout().num_obs
        self.counter = 0
        self.obs = self._observe()

    def _rand(self, *shape) -> torch.Tensor:
        return torch.rand(*shape, generator=self.gen, device=self.device)

    def _observe(self) -> TensorDict:
        frame = None
        if self.images.is_frame_step(self.counter):
            frame = (self._rand(self.num_envs, 2, *IMAGE_SHAPE) - 0.5).half()
        delivered = self.images.step(self.counter, frame)
        n = self.num_envs
        return TensorDict({
            "policy": 2.0 * self._rand(n, self.num_obs) - 1.0,
            "depth_ego": delivered[:, :1].float(),
            "depth_exo": delivered[:, 1:].float(),
            "remote_flag": (self._rand(n, 1) > 0.3).float(),
            "depth_fresh": self.images.fresh.float().unsqueeze(1),
        }, batch_size=[n], device=self.device)

    def get_observations(self) -> TensorDict:
        return self.obs

    def step(self, actions: torch.Tensor):
        self.counter += 1
        dones = self._rand(self.num_envs) < self.reset_rate
        self.images.reset(dones)
        self.obs = self._observe()
        extras = {"time_outs": torch.zeros_like(dones), "max_fresh": self.images.max_fresh}
        if self.slots:
            extras["frame_slot"] = self.images.arrival_slot
        return self.obs, torch.zeros(self.num_envs, device=self.device), dones.long(), extras


def load_run_config(run: str) -> tuple[dict, dict]:
    """(train_cfg, env_cfg) of a run folder's config.json; one line and exit 2 where it has none."""
    path = os.path.join(run, "config.json")
    try:
        with open(path) as f:
            saved = json.load(f)
        return saved["train_cfg"], saved["env_cfg"]
    except (OSError, ValueError, KeyError) as err:
        sys.exit(f"bench_dagger_update.py: error: {path} is not a run's config ({type(err).__name__}: {err})")


def runner_dict(train_cfg: dict) -> dict:
    """The flat dict DAgger.construct_algorithm reads (the runner's keys beside the sections)."""
    return {**train_cfg["runner"], "algorithm": dict(train_cfg["algorithm"]), "student": dict(train_cfg["student"]),
            "teacher": dict(train_cfg["teacher"]), "multi_gpu": None}


def collect(alg: DAgger, env: ScheduledStudentEnv) -> float:
    """One rollout into the algorithm's storage, the student acting (the update's input); returns the host's
    milliseconds per step in DAgger.act and process_env_step (no sync: on a card, the time to issue them
    plus any wait for room in the launch queue; on the CPU at a few envs, mostly the cost of issuing)."""
    obs, host = env.get_observations(), 0.0
    with torch.inference_mode():
        for _ in range(alg.storage.num_transitions_per_env):
            start = time.perf_counter()
            actions = alg.act(obs)
            host += time.perf_counter() - start
            transition = env.step(actions)
            start = time.perf_counter()
            alg.process_env_step(*transition)
            host += time.perf_counter() - start
            obs = transition[0]
    return 1e3 * host / alg.storage.num_transitions_per_env


class OpCount(TorchDispatchMode):
    """Counts the ATen operators dispatched inside it."""

    def __init__(self):
        super().__init__()
        self.count = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        self.count += 1
        return func(*args, **(kwargs or {}))


def ops_per_update(alg: DAgger, env: ScheduledStudentEnv) -> int:
    collect(alg, env)
    with OpCount() as ops:
        alg.update()
    return ops.count


def graph_check(alg: DAgger, env: ScheduledStudentEnv, rtol: float) -> dict:
    """The graphed update against the eager one on one rollout from one state, and the eager one against
    itself (the floor that the kernels' own run-to-run differences set; module docstring)."""
    collect(alg, env)
    named = {**{f"student.{k}": v for k, v in alg.student.state_dict(keep_vars=True).items()},
             **{f"adam.{n}.{k}": v for n, p in alg.student.named_parameters() if p in alg.optimizer.state
                for k, v in alg.optimizer.state[p].items() if torch.is_tensor(v)}}
    names, tensors = [*named, "state.hidden", "state.frame"], list(named.values())
    saved = [t.detach().clone() for t in tensors]
    rollout = list(alg._rollout_max_fresh), list(alg._rollout_frame_slots), alg.storage.step, alg.last_hidden_states
    start_state = [t.clone() for t in alg.last_hidden_states[0]]
    rng = torch.cuda.get_rng_state(alg.device)

    def update(graphs) -> tuple[dict, list]:
        """One update from the saved state (with `graphs`, or eagerly for None): its losses and tensors after."""
        with torch.no_grad():
            for t, s in zip(tensors, saved):
                t.copy_(s)
        alg._rollout_max_fresh, alg._rollout_frame_slots, alg.storage.step, alg.last_hidden_states = rollout
        torch.cuda.set_rng_state(rng, alg.device)
        alg._graphed = graphs
        losses = alg.update()
        return losses, [t.detach().clone() for t in tensors] + [t.clone() for t in alg.last_hidden_states[0]]

    graphs = alg._graphed
    try:
        (graphed, after_graph), (eager, after_eager), (_, after_eager_again) = (
            update(graphs), update(None), update(None))
    finally:
        alg._graphed = graphs
    before = [*saved, *start_state]
    gaps = gaps_over_change(after_graph, after_eager, before)
    floor = worst_gap_over_change(after_eager, after_eager_again, before)
    worst = max(gaps, default=0.0)
    windows = alg.storage.num_transitions_per_env // alg.gradient_length
    # Every window replayed: each key was captured before the checked update (a captured key always replays).
    replayed = len(graphs.graphs) == windows
    return {"worst_gap_over_change": worst, "worst_tensor": names[gaps.index(worst)] if worst else None,
            "eager_against_itself": floor, "rtol": rtol, "graphs": len(graphs.graphs), "windows": windows,
            "every_window_replayed": replayed, "agree": replayed and worst <= rtol,
            "losses": {"graphed": graphed, "eager": eager},
            "baseline": "the eager replay with the same capturable Adam (cuda_graph off uses a non-capturable one)"}


def build(args, train_cfg: dict, env_cfg: dict, slots: bool, cuda_graph: bool, act_graph: bool):
    """(DAgger, its random env) from args.seed: the same weights and observations at every call."""
    torch.manual_seed(args.seed)
    depth = env_cfg["depth"]
    env = ScheduledStudentEnv(args.num_envs, env_cfg["env"]["num_actions"], depth["update_interval"],
                              depth["latency_steps"], args.reset_rate, slots, args.device, args.seed,
                              args.max_first_frames or depth.get("max_first_frames"))
    cfg = runner_dict(train_cfg)
    if args.num_mini_batches is not None:
        cfg["algorithm"]["num_mini_batches"] = args.num_mini_batches
    cfg["algorithm"]["cuda_graph"], cfg["algorithm"]["cuda_graph_act"] = cuda_graph, act_graph
    return DAgger.construct_algorithm(env.get_observations(), env, cfg, args.device), env


def act_check(args, train_cfg: dict, env_cfg: dict) -> dict:
    """The graphed rollout pass against the eager one (module docstring): the largest gaps of the stored
    actions and teacher labels over one rollout, and how many of its steps replayed a graph."""
    stored = []
    for act_graph in (False, True):
        alg, env = build(args, train_cfg, env_cfg, True, False, act_graph)
        collect(alg, env)
        stored.append((alg.storage.actions.clone(), alg.storage.privileged_actions.clone(), alg._graphed_act))
    (actions, labels, _), (graphed_actions, graphed_labels, graphs) = stored
    action_gap = float((graphed_actions - actions).abs().max())
    label_gap = float((graphed_labels - labels).abs().max())
    eager_steps = 1 + sum(graphs.eager_calls.values())  # the first step (no state yet) and the warm-ups
    return {"max_abs_action_gap": action_gap, "max_abs_label_gap": label_gap, "graphs": len(graphs.graphs),
            "replayed_steps": len(actions) - eager_steps, "steps": len(actions),
            "agree": action_gap == 0.0 and label_gap == 0.0}


def measure(variant: str, args, train_cfg: dict, env_cfg: dict, sync) -> dict:
    slots, bf16, autotune, cuda_graph, deterministic, act_graph = VARIANTS[variant]
    cuda = args.device.startswith("cuda")
    if (bf16 or autotune or cuda_graph) and not cuda:
        return {"skipped": "a CUDA-only probe"}
    torch.backends.cudnn.benchmark = autotune
    # Deterministic kernels (cuDNN's and PyTorch's, e.g. a sorted index_add for the gathers' backward): the two
    # paths can then be compared to within the graph's own error, not the atomics' run-to-run noise.
    torch.use_deterministic_algorithms(deterministic, warn_only=True)
    torch.backends.cudnn.deterministic = deterministic
    alg, env = build(args, train_cfg, env_cfg, slots, cuda_graph, act_graph)
    gru_steps = []
    alg.student.depth_encoder.gru.register_forward_hook(lambda *_: gru_steps.append(1))
    autocast = torch.autocast("cuda", dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()

    def iteration():
        collect(alg, env)
        gru_steps.clear()
        with autocast:
            alg.update()

    for _ in range(args.warmup):
        iteration()
    if cuda:
        torch.cuda.reset_peak_memory_stats()
    seconds, act_ms = [], []
    for _ in range(args.repeats):
        act_ms.append(collect(alg, env))
        gru_steps.clear()
        sync()
        t0 = time.perf_counter()
        with autocast:
            alg.update()
        sync()
        seconds.append(time.perf_counter() - t0)
    steps_per_update = len(gru_steps)  # a replayed graph runs no Python: its GRU steps are not counted
    peak = torch.cuda.max_memory_allocated() / 1e9 if cuda else None  # before the check's eager update
    split = None if cuda_graph else update_breakdown(alg, iteration, cuda)  # (nor its regions timed)
    ops = ops_per_update(alg, env)
    check = graph_check(alg, env, args.rtol) if cuda_graph else None
    checked_act = act_check(args, train_cfg, env_cfg) if act_graph else None
    return {
        "update_s": statistics.mean(seconds),
        "update_s_sd": statistics.stdev(seconds) if len(seconds) > 1 else None,
        "update_s_each": seconds,
        "act_host_ms_per_step": statistics.mean(act_ms),
        "split_ms": split,
        "gru_steps_per_update": steps_per_update,
        "ops_per_update": ops,
        "gpu_peak_memory_gb": peak,
        **({"graph_check": check} if check else {}),
        **({"act_check": checked_act} if checked_act else {}),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", default="pretrained/go2_multiview", help="a student run folder with config.json")
    p.add_argument("--device", default="cuda:0" if torch.cuda.is_available() else "cpu")
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--num_mini_batches", type=int, help="override algorithm.num_mini_batches (DAgger env groups)")
    p.add_argument("--variants", default="slots,frame_steps,slots_bf16,slots_cudnn_benchmark",
                   help=f"comma-separated, of {', '.join(VARIANTS)}")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--reset_rate", type=float, default=0.003,
                   help="per step and world, the chance an episode ends (0.003: ~330 steps, a parkour episode)")
    p.add_argument("--max_first_frames", type=int, help="the most worlds a frame starts at once (default: the "
                   "run's depth.max_first_frames, else all)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--rtol", type=float, default=1e-2, help="slots_cuda_graph's check: the largest gap allowed, "
                   "relative to the update's change of each tensor")
    args = p.parse_args()
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown or not variants:
        p.error(f"--variants: unknown {unknown}, choose from {', '.join(VARIANTS)}")
    if args.repeats < 1:
        p.error("--repeats must be ≥ 1")
    train_cfg, env_cfg = load_run_config(args.run)
    cuda = args.device.startswith("cuda")
    if cuda:
        torch.backends.cuda.matmul.allow_tf32 = bool(train_cfg["runner"].get("tf32_matmul", False))
    sync = torch.cuda.synchronize if cuda else (lambda: None)
    result = {
        "benchmark": "dagger_update",
        "device": device_name(args.device),
        "num_envs": args.num_envs,
        "run": args.run,
        "num_steps_per_env": train_cfg["runner"]["num_steps_per_env"],
        "algorithm": {**train_cfg["algorithm"], **({} if args.num_mini_batches is None
                                                   else {"num_mini_batches": args.num_mini_batches})},
        "student": train_cfg["student"],
        "tf32_matmul": bool(train_cfg["runner"].get("tf32_matmul", False)),
        "variants": {},
        "commit": commit(),
        "command": command_line("bench_dagger_update.py", args),
    }
    if any(VARIANTS[v][4] for v in variants):  # deterministic cuBLAS needs a fixed workspace, set before its start
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
    for variant in variants:
        try:
            result["variants"][variant] = measure(variant, args, train_cfg, env_cfg, sync)
        except RuntimeError as err:  # a failed capture: the other variants' figures still count
            result["variants"][variant] = {"error": f"{type(err).__name__}: {err}"}
        print(variant, json.dumps(result["variants"][variant], indent=1), flush=True)
    base = result["variants"].get("frame_steps", {}).get("update_s")
    for out in result["variants"].values():
        if base and "update_s" in out:
            out["speedup_over_frame_steps"] = base / out["update_s"]
    path = write_result("dagger_update", result)
    print(json.dumps({k: {n: v.get("update_s") for n, v in result["variants"].items()} if k == "variants" else v
                      for k, v in result.items() if k in ("device", "num_envs", "variants", "commit")}, indent=1))
    print(f"written {path}")


if __name__ == "__main__":
    main()
