"""Dependencies point one way: terrain ← legged_gym.utils ← sim ← sensors ← envs ← eval.protocols ← runs ← eval ←
viewer ← scripts (runs composes a run's configs from the env configs and the protocols, and the evaluation
builds its envs through it), and
rsl_rl_ext (the learning library) imports nothing of legged_gym or terrain. Read from the sources'
import statements, at module level and inside functions alike."""

import ast
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("terrain", "legged_gym", "rsl_rl_ext")
# Lower layers first; a module may import its own layer and the ones before it. A module is in the layer
# of the longest prefix that names it (legged_gym.eval.protocols sits below legged_gym.runs, the rest of
# legged_gym.eval above).
LAYERS = ("terrain", "legged_gym", "legged_gym.utils", "legged_gym.sim", "legged_gym.sensors", "legged_gym.envs",
          "legged_gym.eval.protocols", "legged_gym.runs", "legged_gym.eval", "legged_gym.viewer", "legged_gym.scripts")


def modules() -> dict:
    """module name → the project modules it imports."""
    graph = {}
    for package in PACKAGES:
        for folder, _, files in os.walk(os.path.join(ROOT, package)):
            for name in sorted(f for f in files if f.endswith(".py")):
                path = os.path.join(folder, name)
                module = os.path.relpath(path, ROOT)[:-3].replace(os.sep, ".").removesuffix(".__init__")
                with open(path) as f:
                    tree = ast.parse(f.read(), path)
                imported = set()
                for node in ast.walk(tree):
                    if isinstance(node, ast.Import):
                        imported |= {alias.name for alias in node.names}
                    elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                        imported.add(node.module)
                graph[module] = {m for m in imported if m.split(".")[0] in PACKAGES}
    return graph


def layer(module: str) -> int | None:
    """Index in LAYERS of the longest prefix of `module`; None for rsl_rl_ext."""
    matches = [i for i, prefix in enumerate(LAYERS) if module == prefix or module.startswith(prefix + ".")]
    return max(matches, key=lambda i: len(LAYERS[i])) if matches else None


GRAPH = modules()


def test_the_graph_covers_the_project():
    assert {"legged_gym.envs.base.legged_robot", "rsl_rl_ext.modules.student", "rsl_rl_ext.modules.student_export",
            "legged_gym.sim.mirror", "legged_gym.eval.tables.core", "legged_gym.eval.sim2sim_world.episode",
            "terrain.generators"} <= set(GRAPH)


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if m.startswith("rsl_rl_ext")))
def test_learning_library_needs_nothing_of_legged_gym(module):
    assert not {m for m in GRAPH[module] if not m.startswith("rsl_rl_ext")}, module


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if not m.startswith("rsl_rl_ext")))
def test_imports_point_down_the_layers(module):
    upward = sorted(m for m in GRAPH[module] if layer(m) is not None and layer(m) > layer(module))
    assert not upward, f"{module} imports {upward}, above it in {LAYERS}"


def test_the_runs_package_sits_between_the_protocols_and_the_evaluation():
    assert layer("legged_gym.eval.protocols") < layer("legged_gym.runs.compose") < layer("legged_gym.eval.runner")
    assert "legged_gym.runs" in GRAPH["legged_gym.eval.runner"] and "legged_gym.eval.protocols" in GRAPH[
        "legged_gym.runs.variants"]


def test_base_env_does_not_import_the_task_package():
    """envs/base holds the Go2 parkour env and the teacher task's config; the student tasks (envs/go2: configs, the
    multi-view env) build on it, never the reverse."""
    for module, imported in GRAPH.items():
        if module.startswith("legged_gym.envs.base"):
            assert not {m for m in imported if m.startswith("legged_gym.envs.go2")}, module


def test_importing_the_learning_library_loads_no_legged_gym():
    code = ("import sys, rsl_rl_ext.runners.student_runner, rsl_rl_ext.export_student; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('legged_gym', 'terrain')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"


def test_the_dagger_update_benchmark_loads_no_simulator():
    """bench_dagger_update.py runs on a GPU host staged with the learning packages only (stage_gpu_site.sh
    SITE=learning): importing it may not load Warp or MuJoCo."""
    code = ("import runpy, sys; sys.path.insert(0, 'benchmarks'); "
            "runpy.run_path('benchmarks/bench_dagger_update.py', run_name='bench'); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('warp', 'mujoco', 'mujoco_warp')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
