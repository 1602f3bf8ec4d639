"""The package installs from a wheel, outside the checkout: the robot model is package data and the
scripts are modules of it, so an env builds and steps, and the scripts load, from a fresh virtual
environment in another directory. Run from the system interpreter or from a venv alike."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from legged_gym import LEGGED_GYM_ROOT_DIR

STEP_AN_ENV = textwrap.dedent("""
    import os, sys, torch, warp as wp
    import legged_gym, legged_gym.envs
    from legged_gym.scripts import evaluate, play, sim2sim, train
    from legged_gym.utils.task_registry import task_registry
    for module in (legged_gym, train, sim2sim):
        assert os.path.realpath(module.__file__).startswith(os.path.realpath(sys.prefix)), module.__file__
    wp.set_device("cpu")
    cfg, _ = task_registry.get_cfgs("go2_parkour_teacher")
    cfg.env.num_envs = 1
    env, _ = task_registry.make_env("go2_parkour_teacher", cfg, device="cpu")
    obs, reward, done, _ = env.step(torch.zeros(1, env.num_actions))
    assert torch.isfinite(obs["policy"]).all()
    print("stepped", env.scene.mjm.nbody, "bodies from", os.path.dirname(legged_gym.__file__))
""")


def run(*cmd, **kw) -> subprocess.CompletedProcess:
    """The command's result; a failure shows its stderr (and stdout), not only its exit status."""
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert done.returncode == 0, f"{' '.join(map(str, cmd))} exited {done.returncode}:\n{done.stderr}\n{done.stdout}"
    return done


def venv_seeing_these_packages(path: Path) -> str:
    """A venv made by this interpreter that sees this interpreter's installed packages; its interpreter.

    --system-site-packages alone gives the base interpreter's packages: run from a venv, not the venv's
    own (torch and the rest may be installed there only). A .pth file adds the site directories read here.
    """
    run(sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", path)
    child = path / "bin" / "python"
    purelib = run(child, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip()
    sites = [p for p in sys.path if p.endswith(("site-packages", "dist-packages"))]
    Path(purelib, "outer_site_packages.pth").write_text("".join(f"{site}\n" for site in sites))
    return str(child)


def test_a_wheel_installed_elsewhere_builds_and_steps_an_env(tmp_path):
    run(sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", tmp_path / "dist",
        LEGGED_GYM_ROOT_DIR)
    (wheel,) = (tmp_path / "dist").glob("multiview_parkour-*.whl")
    python = venv_seeing_these_packages(tmp_path / "venv")  # the dependencies: this interpreter's
    run(python, "-m", "pip", "install", "-q", "--no-deps", wheel)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = run(python, "-c", STEP_AN_ENV, cwd=elsewhere, env={**os.environ, "PYTHONPATH": ""}).stdout
    assert "stepped" in out and "site-packages" in out
    help_text = run(python, "-m", "legged_gym.scripts.sim2sim", "--help", cwd=elsewhere,
                    env={**os.environ, "PYTHONPATH": ""}).stdout
    assert "--policy" in help_text
