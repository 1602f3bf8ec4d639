"""Run an exported policy on a Unitree Go2 through its own low-level DDS interface (Unitree SDK 2's
`rt/lowstate` / `rt/lowcmd`), or with --sim on a simulated Go2 that speaks the same interface.

    python legged_gym/scripts/deploy.py --policy pretrained/go2_parkour_teacher/exported/teacher.json --sim
    python legged_gym/scripts/deploy.py --policy pretrained/go2_multiview/exported/student.json \\
        --interface enp3s0                      # the Ethernet interface wired to the robot

The controller (legged_gym/deploy/controller.py) stands the robot up over --stand_s, then runs the
policy at the export's control step; a student takes its onboard depth from a RealSense (the
`realsense` extra) and its remote depth from the drone's DDS topic, the teacher its waypoint headings
and terrain heights from a DDS topic. It damps the joints and ends when the robot's state stops (for
--state_timeout), when the policy's inputs go stale, or at Ctrl-C.

With --sim a second process, legged_gym/scripts/sim_go2.py, steps sim2sim's world for the export on
the loopback interface (DDS domain 1 unless --domain), with the camera streams and teacher inputs
over DDS too; the run ends with that episode. Only this path has been run: no hardware.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from legged_gym.deploy.controller import Controller, ControllerCfg
from legged_gym.deploy.dds import Bus
from legged_gym.deploy.export import Export, load_export
from legged_gym.deploy.go2 import GO2, SIMULATED_GO2, RobotProfile
from legged_gym.utils.number_flags import _non_negative, _positive
from legged_gym.utils.outputs import check_file
from legged_gym.utils.renamed_flags import add_renamed

SIM_SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sim_go2.py")
SIM_OPTIONS = ("terrain", "difficulty", "seed", "seconds", "rd", "sphere_radius", "cut_remote_at", "stop_state_at")


def deploy_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    p.add_argument("--policy", required=True, help="an export's metadata, <run>/exported/<name>.json")
    p.add_argument("--robot", choices=("go2", "sim"), help="go2 (default) or sim: the simulated Go2 of sim_go2.py, "
                                                           "started by --sim or by hand")
    p.add_argument("--interface", help="network interface wired to the robot (default: Cyclone DDS picks one; "
                                       "with the simulated Go2: lo)")
    p.add_argument("--domain", type=int, help="DDS domain (default 0, the Go2's; with the simulated Go2 1)")
    p.add_argument("--speed", type=_positive, help="commanded speed, m/s (default: the middle of training's range, "
                                                   "from the run's config.json)")
    p.add_argument("--stand_s", type=_non_negative, default=2.0, help="stand-up duration, s")
    p.add_argument("--state_timeout", type=_non_negative, help="s without robot state before damping (default "
                                                               "0.1; simulated Go2: 1.0, its lockstep may run slower)")
    p.add_argument("--input_timeout", type=_non_negative, default=0.5,
                   help="s an onboard frame or the teacher inputs may age")
    p.add_argument("--damping_kd", type=_non_negative, default=5.0, help="N·m·s/rad of the damping command")
    p.add_argument("--hold_s", type=_non_negative, default=2.0, help="s the damping command is held before the end")
    p.add_argument("--contact_threshold", type=_positive, help="foot_force reading of a foot contact: needed on the "
                                                               "Go2, whose scale is not documented (the simulated "
                                                               "Go2's: 2 N)")
    p.add_argument("--onboard", choices=("realsense", "dds"), help="where the onboard depth comes from (default: "
                                                                   "realsense; simulated Go2: its DDS topic)")
    p.add_argument("--camera_fps", type=int, default=30, help="the RealSense's frame rate")
    p.add_argument("--out", help="JSON of the run: the controller's summary and trace, and with --sim the episode")
    sim = p.add_argument_group("--sim: a simulated Go2 as a second process (options of sim_go2.py)")
    sim.add_argument("--sim", action="store_true", help="start the simulated Go2 (implies --robot sim)")
    sim.add_argument("--terrain", default="gap")
    sim.add_argument("--difficulty", default="0.5")
    sim.add_argument("--seed", default="1")
    sim.add_argument("--seconds", help="simulated seconds (default: 20 s of policy after the stand-up)")
    sim.add_argument("--rd")
    sim.add_argument("--sphere_radius")
    add_renamed(sim, "--exo_radius", "--sphere_radius")
    sim.add_argument("--cut_remote_at")
    sim.add_argument("--stop_state_at")
    return p


def read_export(path: str, profile: RobotProfile) -> tuple[Export, dict | None]:
    """(the export, checked against the robot's joints; the run's config.json beside <run>/exported/, or None)."""
    export = load_export(path, joint_names=list(profile.motor_joints))
    config = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(path))), "config.json")
    try:
        with open(config) as f:
            return export, json.load(f)
    except (OSError, json.JSONDecodeError):
        return export, None


def speed_of(args, run: dict | None) -> float:
    if args.speed is not None:
        return args.speed
    try:
        lo, hi = run["env_cfg"]["commands"]["lin_vel_x"]
    except (TypeError, KeyError, ValueError):
        raise ValueError("--speed is needed: no readable config.json beside the export's folder") from None
    return 0.5 * (lo + hi)


def start_sim(args, domain: int, interface: str, out: str) -> subprocess.Popen:
    seconds = args.seconds or str(args.stand_s + 20.0)
    argv = [sys.executable, SIM_SCRIPT, "--policy", args.policy, "--domain", str(domain), "--interface", interface,
            "--out", out, "--seconds", seconds]
    for name in SIM_OPTIONS:
        value = getattr(args, name)
        if value is not None and name != "seconds":
            argv += [f"--{name}", value]
    return subprocess.Popen(argv)


def interrupt(signum, frame):
    """SIGTERM ends the run as Ctrl-C does: with the damping command."""
    raise KeyboardInterrupt


def main(argv=None) -> dict:
    args = deploy_parser().parse_args(argv)
    simulated = args.sim or args.robot == "sim"
    domain = args.domain if args.domain is not None else (1 if simulated else 0)
    interface = args.interface or ("lo" if simulated else None)
    state_timeout = args.state_timeout if args.state_timeout is not None else (1.0 if simulated else 0.1)
    sim, sim_out, onboard = None, None, None
    try:
        if args.out:  # before the run, not after its whole episode
            check_file(args.out, "--out")
        profile = SIMULATED_GO2 if simulated else GO2
        export, run = read_export(args.policy, profile)
        metadata = export.metadata
        cfg = ControllerCfg(speed=speed_of(args, run), stand_s=args.stand_s, state_timeout_s=state_timeout,
                            input_timeout_s=args.input_timeout, damping_kd=args.damping_kd, hold_s=args.hold_s,
                            connect_timeout_s=120.0 if simulated else 30.0, contact_threshold=args.contact_threshold)
        bus = Bus(domain, interface)
        if "depth" in metadata and (args.onboard or ("dds" if simulated else "realsense")) == "realsense":
            from legged_gym.deploy.frames import RealSenseSource

            per_frame = args.camera_fps / float(metadata["depth"]["update_rate_hz"])
            if not (per_frame >= 1 and abs(per_frame - round(per_frame)) < 1e-9):
                raise ValueError(f"--camera_fps {args.camera_fps} is not a whole multiple of the export's "
                                 f"{metadata['depth']['update_rate_hz']:g} Hz depth frames")
            resolution = metadata["depth"]["resolution"]
            onboard = RealSenseSource(int(resolution["width"]), int(resolution["height"]), args.camera_fps,
                                      time.monotonic)
        controller = Controller(export, profile, bus, cfg, onboard, keep_trace=bool(args.out))
    except KeyError as err:
        sys.exit(f"error: the export {args.policy} has no {err.args[0]!r}: export it again with play.py")
    except ValueError as err:
        sys.exit(f"error: {err}")
    signal.signal(signal.SIGTERM, interrupt)
    if args.sim:
        sim_out = tempfile.NamedTemporaryFile(suffix=".json", delete=False).name
        sim = start_sim(args, domain, interface, sim_out)
    print(f"[deploy] {metadata.get('task', 'an export')} on the {profile.name}, DDS domain {domain} on "
          f"{interface or 'the default interface'}, {cfg.speed:g} m/s", flush=True)
    try:
        summary = controller.run(lambda: sim is None or sim.poll() is None)
    except TimeoutError as err:
        summary = {"reason": f"error: {err}"}
    except KeyboardInterrupt:  # before the robot's first state: nothing was commanded
        summary = {"reason": "interrupted before the robot's first state"}
    finally:
        if onboard is not None:
            onboard.close()
    result = {"controller": summary}
    if sim is not None:
        try:
            sim.wait(timeout=60)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim.wait()
        with open(sim_out) as f:
            text = f.read()
        os.unlink(sim_out)
        result["episode"] = json.loads(text) if text else None
    print(f"[deploy] ended: {summary['reason']}", flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({**result, "trace": controller.trace}, f)
    if summary["reason"].startswith("error: "):
        sys.exit(summary["reason"])
    return {**result, "trace": controller.trace}


if __name__ == "__main__":
    main()
