"""A simulated Go2 on the robot's DDS interface (legged_gym/eval/sim_go2.py): one episode of an
export's world, served to a controller (deploy.py) on `rt/lowstate` / `rt/lowcmd` and the depth and
teacher-input topics.

    python legged_gym/scripts/sim_go2.py --policy pretrained/go2_parkour_teacher/exported/teacher.json \\
        --terrain gap --difficulty 0.5 --domain 1 --interface lo

The world is the one sim2sim.py builds for the same export, --terrain, --difficulty and --seed (its
first episode). `deploy.py --sim` starts this as its second process.
"""

import os

if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen depth rendering; read when mujoco is first imported

import argparse
import json
import sys

import legged_gym.envs  # noqa: F401  (registers the tasks)
import terrain as terrain_pkg
from legged_gym.deploy.dds import Bus
from legged_gym.eval.sim2sim_world import VisionProbe
from legged_gym.eval.sim_go2 import Scenario, SimulatedGo2
from legged_gym.scripts.sim2sim import load
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.outputs import check_file
from legged_gym.utils.renamed_flags import add_renamed


def sim_go2_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    p.add_argument("--policy", required=True, help="an export's metadata, <run>/exported/<name>.json")
    add_scenario_args(p)
    p.add_argument("--domain", type=int, default=1, help="DDS domain (the real Go2 is on 0)")
    p.add_argument("--interface", default="lo", help="network interface of the DDS traffic")
    p.add_argument("--out", help="JSON of the episode's result")
    return p


def add_scenario_args(p: argparse.ArgumentParser):
    """The simulated episode's options (deploy.py --sim takes them too)."""
    g = p.add_argument_group("the simulated Go2's episode")
    g.add_argument("--terrain", default="gap", choices=[t.name.lower() for t in terrain_pkg.TerrainType])
    g.add_argument("--difficulty", type=cli._unit_interval, default=0.5)
    g.add_argument("--seed", type=cli._seed, default=1, help="the tile and the reset noise (sim2sim's first episode)")
    g.add_argument("--seconds", type=cli._non_negative, default=22.0, help="simulated seconds, stand-up included")
    g.add_argument("--rd", choices=[m.value for m in DropoutMode], help="remote dropout (default: the run's)")
    cli.sphere_radius_flag(g, "R_s (m), the radius of the drone's position sphere (default: the run's)")
    add_renamed(g, "--exo_radius", "--sphere_radius")
    g.add_argument("--realtime", action="store_true", help="pace the physics to the wall clock instead of lockstep")
    g.add_argument("--cut_remote_at", type=cli._non_negative, metavar="S", help="no remote depth frame from S s on")
    g.add_argument("--stop_state_at", type=cli._non_negative, metavar="S", help="no robot state from S s on")


def scenario(args) -> Scenario:
    return Scenario(terrain=args.terrain, difficulty=args.difficulty, seed=args.seed, seconds=args.seconds,
                    vision=VisionProbe(args.rd, args.sphere_radius), realtime=args.realtime,
                    cut_remote_at=args.cut_remote_at, stop_state_at=args.stop_state_at)


def main(argv=None) -> dict:
    args = sim_go2_parser().parse_args(argv)
    try:
        if args.out:  # before the episode, not after it
            check_file(args.out, "--out")
        export, run = load(args.policy)
        metadata = export.metadata
        remote = args.rd or args.sphere_radius is not None or args.cut_remote_at is not None
        if remote and "exo" not in metadata.get("depth", {}).get("cameras", ()):  # a teacher or an onboard-only student
            raise ValueError("--rd, --sphere_radius and --cut_remote_at act on the remote camera; this export reads "
                             "none")
        robot = SimulatedGo2(metadata, run, Bus(args.domain, args.interface), scenario(args))
    except (ValueError, checkpoints.CheckpointError) as err:
        sys.exit(f"error: {err}")
    print(f"[sim_go2] {metadata['task']} world on {args.terrain} {args.difficulty:g} (seed {args.seed}), "
          f"DDS domain {args.domain} on {args.interface}, {'real time' if args.realtime else 'lockstep'}", flush=True)
    result = robot.run()
    print(f"[sim_go2] {result['outcome']}, {result['goals']}/{run['env_cfg']['env']['num_goals']} waypoints, "
          f"{result['seconds']:.1f} s, {result['commands_received']} commands ({result['bad_crc']} failed the CRC)",
          flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
    return result


if __name__ == "__main__":
    main()
