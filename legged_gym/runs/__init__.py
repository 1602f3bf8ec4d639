"""A run's configuration, composed in one place and in one order.

    env_cfg, train_cfg, provenance = compose(RunSpec(task, checkpoint, variant, args))

Every script builds its configs here (train.py, play.py and eval/playback.py, evaluate.py through
eval/runner.py, sim2sim.py, the benchmarks that build envs). The layers, each over the one before:

1. the registered task (utils/task_registry.py): its env and train configs;
2. the saved run: the checkpoint's config.json, its keys moved to where today's configs have them
   (runs/migrate.py), so a checkpoint runs with the models, observations and sensor laws of its training;
   each value checked as --set checks one, and the env counts (runs/checkpoints.py, apply_saved_run);
3. the variant, as data (runs/variants.py): `Train` (nothing: the run as trained), `Play` (one env, the
   evaluation's tiles, no randomisation) or `Evaluation` (a protocol of eval/protocols.py, its
   conditions `Condition(rd_mode, sphere_radius)` as blocks of worlds, the tiles' seed and the run);
4. the command line (runs/command_line.py), applied once.

The run folders' helpers (a resumed training's chain, its budget, the checks of a checkpoint's task)
are in runs/checkpoints.py. In the import layers the package sits above the env configs and the
protocols (legged_gym.eval.protocols) and below the evaluation (legged_gym.eval) and the scripts.
"""

from legged_gym.runs.compose import RunSpec, compose
from legged_gym.runs.variants import TRAIN, Condition, Evaluation, Play, Train

__all__ = ["TRAIN", "Condition", "Evaluation", "Play", "RunSpec", "Train", "compose"]
