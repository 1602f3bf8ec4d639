"""Build the GPU host's Warp kernel cache here, on a machine without a GPU, so that a fresh lent machine
skips its ~150 s compile even when no earlier session brought a cache back (`warp_cache.sh save`).

    python tools/offline_gpu/warp_aot_cache.py [--tasks go2_multiview ...] [--out .devsite/wc/warpcache.tar.xz]
    # then, in the GPU session's first call, carrying .devsite/wc:  bash tools/offline_gpu/warp_cache.sh load

Steps each task's env a few times on the CPU, so every Warp module its step uses exists, then compiles
each module ahead of time (`wp.compile_aot_module`) for sm_90 (H100 and H200) in both forms the host
may load: CUBIN, and PTX at Warp's default PTX arch (Warp picks PTX when the driver is at least as new
as its bundled CUDA toolkit). Modules the GPU builds differently (MuJoCo Warp picks some block sizes
by device) are not covered and compile on the host as before. The cache is packed as
`warp_cache.sh save` packs it: warpcache/<warp version>/..., CPU objects left out.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

GPU_ARCH = 90  # sm_90: H100, H200
GPU_TASKS = ("go2_parkour_teacher", "go2_multiview", "go2_multiview_nord", "go2_multiview_ego",
             "go2_multiview_exo")  # what the GPU sessions train and evaluate


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", nargs="+", default=list(GPU_TASKS))
    p.add_argument("--steps", type=int, default=12, help="env steps per task (a depth frame every 5)")
    p.add_argument("--out", default=".devsite/wc/warpcache.tar.xz")
    args = p.parse_args()

    root = tempfile.mkdtemp(prefix="warp_aot_")
    os.environ["WARP_CACHE_PATH"] = os.path.join(root, "warpcache")  # read when Warp initialises
    import torch
    import warp as wp
    from warp._src import context as wp_context  # its runtime exists once Warp is initialised

    import legged_gym.envs  # noqa: F401  (registers the tasks)
    from legged_gym.utils.task_registry import task_registry

    wp.config.log_level = wp.LOG_WARNING
    for task in args.tasks:
        env_cfg, _ = task_registry.get_cfgs(task)
        env_cfg.env.num_envs = 2
        env, _ = task_registry.make_env(task, env_cfg, device="cpu")
        for _ in range(args.steps):
            env.step(torch.zeros(env.num_envs, env.num_actions))
        print(f"[aot] {task}: stepped, {len(wp_context.user_modules)} modules so far", flush=True)

    start, compiled = time.time(), 0
    with wp.ScopedDevice("cpu"):
        for module in list(wp_context.user_modules.values()):
            if not any(not k.is_generic or k.overloads for k in module.kernels.values()):
                continue  # nothing compilable (generic kernels never instantiated)
            wp.compile_aot_module(module, arch=GPU_ARCH, use_ptx=False)
            wp.compile_aot_module(module, arch=min(GPU_ARCH, wp_context.runtime.default_ptx_arch), use_ptx=True)
            compiled += 1
    print(f"[aot] {compiled} modules compiled for sm_{GPU_ARCH} (CUBIN and PTX) in {time.time() - start:.0f} s")

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tar = subprocess.run(["tar", "cf", "-", "--exclude=*.o", "--exclude=*.cpp", "-C", root, "warpcache"],
                         check=True, capture_output=True).stdout
    with open(args.out, "wb") as f:
        subprocess.run(["xz", "-T0", "-6"], input=tar, stdout=f, check=True)
    print(f"[aot] {args.out}: {os.path.getsize(args.out) / 2**20:.1f} MiB")


if __name__ == "__main__":
    sys.exit(main())
