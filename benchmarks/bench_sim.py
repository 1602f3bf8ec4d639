"""Physics-only throughput: env-steps/s (one env step = 4 physics steps) of the Go2 on parkour tiles.

A standing PD policy (targets = default pose) on the teacher terrain (10 × 40 tiles, random
levels), domain randomisation applied. Two measured alternatives, kept here for the record:
  --layout shared   every tile as static boxes in one model (worlds spread over the tiles)
  --control torch   PD computed in torch between physics steps (motor actuators, 4 graph launches)
instead of the defaults (per-world tile slots; PD inside MuJoCo as position actuators, one graph).

    python benchmarks/bench_sim.py --device cuda:0 --num_envs 4096
"""

import argparse
import json
import sys
import time

import numpy as np
import torch
import warp as wp

import terrain
from legged_gym.envs.base.legged_robot_config import Go2ParkourCfg
from legged_gym.sim.backend import SimCfg, WarpSim
from legged_gym.sim.model_builder import build_spec
from legged_gym.sim.randomization import DomainRandCfg
from legged_gym.sim.scene import JOINTS, Go2Scene
from legged_gym.utils.cli import default_device

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import command_line, commit, device_name, write_result  # noqa: E402


def shared_layout_sim(tiles, num_envs, device, sim_cfg):
    """All tiles' boxes as static geoms of one model; world w stands on tile w mod T."""
    rows, cols, k, _ = tiles.boxes.shape
    offsets, boxes = [], []
    for r in range(rows):
        for c in range(cols):
            off = np.array([r * 20.0, c * 6.0, 0.0])
            offsets.append(off)
            for b in tiles.boxes[r, c, : tiles.num_boxes[r, c]]:
                moved = b.copy()
                moved[0:3] += off
                boxes.append(moved)
    spec = build_spec(0, np.stack(boxes))
    return WarpSim(spec.compile(), num_envs, device, sim_cfg), np.stack(offsets)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--steps", type=int, default=300, help="timed env steps")
    p.add_argument("--warmup", type=int, default=30)
    p.add_argument("--layout", choices=("per_world", "shared"), default="per_world")
    p.add_argument("--control", choices=("actuator", "torch"), default="actuator")
    p.add_argument("--tag", default="", help="suffix of the JSON file name")
    args = p.parse_args()
    if args.device == "cpu":
        wp.set_device("cpu")

    cfg = Go2ParkourCfg()
    tiles = terrain.build_terrain(terrain.teacher_terrain_cfg())
    q0 = torch.tensor([cfg.init_state.default_joint_angles[j] for j in JOINTS], device=args.device)
    sim_cfg = SimCfg(decimation=1 if args.control == "torch" else 4)
    n = args.num_envs
    everyone = torch.ones(n, dtype=torch.bool, device=args.device)
    t0 = time.time()
    if args.layout == "per_world":
        scene = Go2Scene(tiles, n, args.device, sim_cfg, DomainRandCfg(), seed=0)
        sim = scene.sim
        gen = torch.Generator(device=args.device).manual_seed(0)
        level = torch.randint(0, 6, (n,), generator=gen, device=args.device)
        column = torch.arange(n, device=args.device) * tiles.num_boxes.shape[1] // n
        tile_ids = scene.tile_index(level, column)
        scene.layout.place(tile_ids, everyone)
        scene.randomizer.resample(everyone)
        spawn = scene.spawn[tile_ids]
        joint_qpos = scene.joint_qpos
    else:
        sim, offsets = shared_layout_sim(tiles, n, args.device, sim_cfg)
        spawn_tiles = tiles.spawn.reshape(-1, 3) + offsets
        spawn = torch.as_tensor(spawn_tiles[np.arange(n) % len(spawn_tiles)], dtype=torch.float32, device=args.device)
        joint_qpos = torch.arange(7, 19, device=args.device)
    setup_s = time.time() - t0
    qpos = torch.zeros(n, sim.mjm.nq, device=args.device)
    qpos[:, 0:3] = spawn + torch.tensor([0.0, 0.0, cfg.init_state.base_height], device=args.device)
    qpos[:, 3] = 1.0
    qpos[:, joint_qpos] = q0
    sim.reset_worlds(everyone, qpos, torch.zeros_like(sim.qvel))

    if args.control == "torch":
        kp, kd = cfg.control.stiffness, cfg.control.damping
        limits = torch.as_tensor(sim.mjm.actuator_forcerange[:, 1], dtype=torch.float32, device=args.device)
        sim.actuator_gainprm[:, :, 0] = 1.0  # motor: force = ctrl
        sim.actuator_biasprm[:] = 0.0

        def env_step():
            for _ in range(4):
                q, qd = sim.qpos[:, joint_qpos], sim.qvel[:, joint_qpos - 1]
                sim.ctrl.copy_(torch.clamp(kp * (q0 - q) - kd * qd, -limits, limits))
                sim.step()
    else:
        sim.ctrl[:] = q0
        env_step = sim.step

    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    for _ in range(args.warmup):
        env_step()
    sync()
    t0 = time.time()
    for _ in range(args.steps):
        env_step()
    sync()
    elapsed = time.time() - t0
    bad = int(sim.unhealthy_worlds().sum())
    rate = args.steps * n / elapsed
    result = {
        "benchmark": "sim_physics_only",
        "device": device_name(args.device),
        "num_envs": n,
        "env_steps_per_s": rate,
        "physics_steps_per_s": 4 * rate,
        "layout": args.layout,
        "control": args.control,
        "timed_steps": args.steps,
        "setup_s": setup_s,
        "unhealthy_worlds_at_end": bad,
        "ngeom": sim.mjm.ngeom,
        "nconmax": sim_cfg.nconmax,
        "njmax": sim_cfg.njmax,
        "commit": commit(),
        "command": command_line("bench_sim.py", args),
    }
    print(json.dumps(result, indent=2))
    write_result("sim", result, f"_{args.layout}_{args.control}{('_' + args.tag) if args.tag else ''}")


if __name__ == "__main__":
    main()
