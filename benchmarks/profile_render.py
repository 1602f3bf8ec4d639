"""Profile the student's depth render: where one frame's milliseconds go, and what the BVH's topology costs.

    python benchmarks/profile_render.py --device cuda:0 --num_envs 4096

One frame is `DepthSensor._launch` (kinematics + camlight, BVH refit, the render megakernel) and then
`process_depth` (its resize timed both ways, stacked tall and batched, and checked equal). Each part is
timed alone over `--repeats` launches (CUDA events on a GPU). Then the
megakernel over four render BVHs of the same worlds: the sensor's own (built over the placed tiles at
the env's reset, `DepthSensor.fit_bvh`, refit every frame since: after `--steps` steps it shows what the
resets' new tiles cost it); the one MuJoCo Warp's `create_render_context` builds (the model's default
pose, every terrain slot parked at one point), refit to the current bounds; and fresh SAH (host) and
LBVH (device, which `Bvh.rebuild` can redo in place) trees over the current bounds. Every tree must
give the same images: a BVH changes which nodes a ray visits, not what it hits.
"""

import argparse
import sys
import time

import mujoco_warp as mjw
import torch
import torch.nn.functional as F
import warp as wp

import legged_gym.envs  # noqa: F401
from legged_gym.sensors.depth import process_depth, resize
from legged_gym.sim.model_builder import PARKED_HALF_SIZE, PARKED_POS
from legged_gym.utils.cli import default_device

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from common import command_line, commit, device_name, make_env, max_gap, write_result  # noqa: E402


def per_launch_ms(fn, repeats: int, cuda: bool) -> float:
    fn()
    if cuda:
        start, end = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
        torch.cuda.synchronize()
        start.record()
        for _ in range(repeats):
            fn()
        end.record()
        torch.cuda.synchronize()
        return start.elapsed_time(end) / repeats
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return 1000 * (time.perf_counter() - t0) / repeats


def rebuilt_tree(rc, parked_slots: slice | None = None):
    """A SAH tree over the worlds' current bounds; with `parked_slots` (the terrain slots' indices in a
    world), one built with those slots parked, as MuJoCo Warp's create_render_context builds it from the
    default pose, then refit to the current bounds."""
    if parked_slots is None:
        return wp.Bvh(rc.lower, rc.upper, groups=rc.group, constructor="sah")
    lower, upper = wp.to_torch(rc.lower), wp.to_torch(rc.upper)
    saved = lower.clone(), upper.clone()
    per_world = lower.shape[0] // rc.group_root.shape[0]
    slots = torch.arange(lower.shape[0], device=lower.device) % per_world
    parked = (slots >= parked_slots.start) & (slots < parked_slots.stop)
    centre = torch.tensor(PARKED_POS, device=lower.device)
    lower[parked], upper[parked] = centre - PARKED_HALF_SIZE, centre + PARKED_HALF_SIZE
    bvh = wp.Bvh(rc.lower, rc.upper, groups=rc.group, constructor="sah")
    lower.copy_(saved[0])
    upper.copy_(saved[1])
    bvh.refit()
    return bvh


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="go2_multiview")
    p.add_argument("--device", default=default_device())
    p.add_argument("--num_envs", type=int, default=4096)
    p.add_argument("--steps", type=int, default=50, help="env steps before timing (robots on their tiles)")
    p.add_argument("--repeats", type=int, default=20)
    args = p.parse_args()
    cuda = args.device.startswith("cuda")
    env = make_env(args.task, args.num_envs, args.device)
    if env.cfg.env.kind != "student":
        sys.exit(f"error: --task {args.task} renders no depth (a student task is needed)")
    gen = torch.Generator(device=args.device).manual_seed(0)
    for _ in range(args.steps):
        env.step(0.3 * torch.randn(env.num_envs, env.num_actions, device=args.device, generator=gen))
    sensor = env.depth.sensor
    sim, rc, n = sensor.sim, sensor.rc, sensor.sim.num_worlds
    m, d = sim.m, sim.d

    def on_stream(fn):
        def run():
            with sim.on_torch_stream(), wp.ScopedDevice(sim.wp_device):
                fn()
        return run

    top, bottom, left, right = sensor.cfg.crop
    cropped = sensor.raw[..., top:sensor.cfg.height - bottom, left:sensor.cfg.width - right].contiguous()
    size, mode = tuple(sensor.cfg.resize), sensor.cfg.interpolation
    parts = {
        "kinematics_camlight": on_stream(lambda: (mjw.kinematics(m, d), mjw.camlight(m, d))),
        "refit_bvh": on_stream(lambda: mjw.refit_bvh(m, d, rc)),
        "render_megakernel": on_stream(lambda: mjw.render(m, d, rc)),
        "process_depth": lambda: process_depth(sensor.raw, sensor.cfg),
        "resize, stacked tall (legged_gym.sensors.depth.resize)": lambda: resize(cropped, size, mode),
        "resize, torch's batched call": lambda: F.interpolate(cropped, size=size, mode=mode, align_corners=False),
        "frame (render_raw + process_depth)": sensor.render,
    }
    result = {"device": device_name(args.device), "commit": commit(), "num_envs": n,
              "cameras": len(sensor.camera_ids), "image": [sensor.cfg.width, sensor.cfg.height],
              "bvh_geoms_per_world": int(rc.bvh_ngeom), "ms": {}}
    for name, fn in parts.items():
        result["ms"][name] = per_launch_ms(fn, args.repeats, cuda)
        print(f"{name:56s} {result['ms'][name]:8.3f} ms")

    result["resize_max_gap"] = max_gap(resize(cropped, size, mode),
                                       F.interpolate(cropped, size=size, mode=mode, align_corners=False))
    print(f"resize, stacked tall against torch's batched call: max gap {result['resize_max_gap']:.2e}")
    sensor.render_raw()
    reference = sensor.raw.clone()
    current = rc.bvh
    render = parts["render_megakernel"]
    trees = {"the sensor's (fit at reset, refit since)": current}
    with wp.ScopedDevice(sim.wp_device):
        wp.synchronize_device(sim.wp_device)
        trees["slots parked (MuJoCo Warp's build), refit"] = rebuilt_tree(rc, env.scene.layout.slots)
        trees["sah over the current bounds"] = rebuilt_tree(rc)
        if cuda:
            trees["lbvh over the current bounds"] = wp.Bvh(rc.lower, rc.upper, groups=rc.group, constructor="lbvh")
    result["megakernel_ms_by_tree"], result["images_max_gap_m"] = {}, {}
    for name, bvh in trees.items():
        sensor.use_bvh(bvh)
        result["megakernel_ms_by_tree"][name] = per_launch_ms(render, args.repeats, cuda)
        render()
        result["images_max_gap_m"][name] = max_gap(sensor.raw, reference)
        print(f"megakernel, tree {name:44s} {result['megakernel_ms_by_tree'][name]:8.3f} ms, "
              f"images max gap {result['images_max_gap_m'][name]:.2e} m")
    if cuda:
        lbvh = trees["lbvh over the current bounds"]
        sensor.use_bvh(lbvh)
        result["ms"]["lbvh_rebuild_in_place"] = per_launch_ms(on_stream(lambda: lbvh.rebuild("lbvh")), args.repeats,
                                                              cuda)
        print(f"{'lbvh rebuild in place':36s} {result['ms']['lbvh_rebuild_in_place']:8.3f} ms")
    sensor.use_bvh(current)
    result["command"] = command_line("profile_render.py", args)
    print("wrote", write_result("render_profile", result))


if __name__ == "__main__":
    main()
