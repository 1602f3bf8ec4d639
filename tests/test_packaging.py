"""The package installs from a wheel, outside the checkout: the robot model is package data, so an env
builds and steps from a fresh virtual environment in another directory."""

import os
import subprocess
import sys
import textwrap

from legged_gym import LEGGED_GYM_ROOT_DIR

STEP_AN_ENV = textwrap.dedent("""
    import os, sys, torch, warp as wp
    import legged_gym, legged_gym.envs
    from legged_gym.utils.task_registry import task_registry
    assert os.path.realpath(legged_gym.__file__).startswith(os.path.realpath(sys.prefix)), legged_gym.__file__
    wp.set_device("cpu")
    cfg, _ = task_registry.get_cfgs("go2_parkour_teacher")
    cfg.env.num_envs = 1
    env, _ = task_registry.make_env("go2_parkour_teacher", cfg, device="cpu")
    obs, reward, done, _ = env.step(torch.zeros(1, env.num_actions))
    assert torch.isfinite(obs["policy"]).all()
    print("stepped", env.scene.mjm.nbody, "bodies from", os.path.dirname(legged_gym.__file__))
""")


def test_a_wheel_installed_elsewhere_builds_and_steps_an_env(tmp_path):
    run = lambda *cmd, **kw: subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)  # noqa: E731
    run(sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", str(tmp_path / "dist"),
        LEGGED_GYM_ROOT_DIR)
    (wheel,) = (tmp_path / "dist").glob("multiview_parkour-*.whl")
    # The dependencies (torch, mujoco, warp, ...) come from this interpreter's site-packages.
    run(sys.executable, "-m", "venv", "--system-site-packages", str(tmp_path / "venv"))
    python = str(tmp_path / "venv" / "bin" / "python")
    run(python, "-m", "pip", "install", "-q", "--no-deps", str(wheel))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = run(python, "-c", STEP_AN_ENV, cwd=elsewhere, env={**os.environ, "PYTHONPATH": ""}).stdout
    assert "stepped" in out and "site-packages" in out
