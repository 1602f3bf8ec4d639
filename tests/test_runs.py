"""legged_gym.runs: every script's configs come from `compose`, the same as each script built them
before (tests/data/run_configs.json, see tests/run_config_cases.py), save the differences named here."""

import json

import pytest

from run_config_cases import DATA, build_cases, shipped_runs

# Intended differences from the recorded configs, each with why:
# - control.decimation is now sim.decimation: the physics steps per control step are the simulator's
#   (sim.backend.SimCfg), and the env config's `sim` section is that dataclass; the value is unchanged.
MOVED = {"env.control.decimation": "env.sim.decimation"}
# - sim.max_qvel appears: the divergence bound the simulator used all along (SimCfg's default), now a
#   field of the section instead of a value the env config could not see or set.
# - runner.latest_save_interval_s appears: how often the latest checkpoint is written (it was every
#   iteration; the setting of a run's checkpoints, not of its training).
# - sim.compile_env_step appears: False, the eager phases every run so far stepped with (issue 44's option).
ADDED = {"env.sim.max_qvel": 1000.0, "train.runner.latest_save_interval_s": 30.0, "env.sim.compile_env_step": False}
# - a student's student.head_velocity appears: the constructor's default all along, now a config key that
#   evaluate.py --set can change (the true-velocity probe of issue 42).
# - and student.freeze_history_encoder: False for a run saved before the key existed, the history encoder
#   fine-tuned as it then was (legged_gym.runs.migrate; today's default is True, issue 42's variant (g)).
FREEZE = "train.student.freeze_history_encoder"
# - and algorithm.use_mixed_precision: False, rsl-rl's constructor default all along, now a config key
#   (bfloat16 autocast of the DAgger replay, issue 44); and algorithm.cuda_graph: False, the eager replay
#   every shipped run trained with; a resume composes the task's, the graphed replay (on since issue 44);
#   and algorithm.cuda_graph_act: False, the eager rollout pass (the graphed one on since issue 44's card check).
# - and depth.max_first_frames: 0 (no bound), the first frames every shipped run was given at once (bounded
#   since issue 44 so that the student's pass at a render step encodes fewer worlds).
FIRST_FRAMES = "env.depth.max_first_frames"
CUDA_GRAPH = "train.algorithm.cuda_graph"
CUDA_GRAPH_ACT = "train.algorithm.cuda_graph_act"
STUDENT_ADDED = {"train.student.head_velocity": "estimated", FREEZE: False,
                 "train.algorithm.use_mixed_precision": False, CUDA_GRAPH: False,
                 CUDA_GRAPH_ACT: False, FIRST_FRAMES: 0}
# - domain_rand.friction_law appears: "contact" (the drawn friction is the contact's, as it always was)
#   but under the released code's protocols, which take it as the robot's material, averaged with the
#   terrain's 1.0 at a contact as Isaac Gym's PhysX does (docs/protocols.md).
FRICTION_LAW = "env.domain_rand.friction_law"
# - a one-camera student task's runner.obs_groups.student leaves the other camera's images out (the DAgger
#   storage keeps only the named groups; those zero images took 4.96 GB at 4,096 envs): what a resume
#   composes from the task. A run's own config keeps the groups it trained with.
STUDENT_GROUPS = "train.runner.obs_groups.student"
UNREAD_GROUP = {"ego": "depth_exo", "exo": "depth_ego"}
RELEASED_CASES = ("evaluate_reference", "evaluate_released")
# - the onboard-only student's play_flags case plays without --rd full --sphere_radius 0.2, which play.py
#   refuses now for a model that reads no remote camera (they were set on its config and did nothing).
REMOTE_CAMERA_KEYS = ("env.remote_dropout.mode", "env.exo_camera.sphere_radius")

with open(DATA) as f:
    RECORDED = json.load(f)


def expected(run: str, case: str) -> dict:
    base, diff = RECORDED[run]["base"], RECORDED[run]["cases"].get(case, {})
    out = {**base, **{k: v for k, v in diff.items() if k != "<absent>"}}
    for key in diff.get("<absent>", []):
        del out[key]
    for old, new in MOVED.items():
        if old in out:
            out[new] = out.pop(old)
    student = any(key.startswith("train.student.") for key in out)
    if FRICTION_LAW not in out:  # recorded before the key: a run recorded later (e.g. under --laws reference) has it
        out[FRICTION_LAW] = "average" if case.startswith(RELEASED_CASES) else "contact"
    added = {**ADDED, **(STUDENT_ADDED if student else {})}
    if student and case == "train_resume":
        added[FREEZE] = True  # today's default: train.py's resume check asks such a run for --set ...=false
        added[FIRST_FRAMES] = 256  # and for --env_set depth.max_first_frames=0
    out = {**added, **out}  # a run recorded later has them already
    if student and case == "train_resume":
        out[CUDA_GRAPH] = out[CUDA_GRAPH_ACT] = True
    if case == "play_flags" and out.get("train.student.cameras") == "ego":
        out.update({key: base[key] for key in REMOTE_CAMERA_KEYS})
    unread = UNREAD_GROUP.get(out.get("train.student.cameras"))
    if case == "train_resume" and unread:
        out[STUDENT_GROUPS] = [g for g in out[STUDENT_GROUPS] if g != unread]
    return out


@pytest.fixture(scope="module", params=shipped_runs())
def built(request):
    return request.param, build_cases(request.param)


def test_every_shipped_run_is_recorded():
    assert sorted(RECORDED) == shipped_runs()


def test_compose_builds_the_recorded_configs(built):
    run, cases = built
    assert sorted(cases) == sorted(["base", *RECORDED[run]["cases"]])
    for case, cfg in cases.items():
        want = expected(run, "" if case == "base" else case)
        differ = {k: (want.get(k, "<absent>"), cfg.get(k, "<absent>")) for k in set(want) | set(cfg)
                  if want.get(k, "<absent>") != cfg.get(k, "<absent>")}
        assert not differ, f"{run} {case}: (recorded, now) {differ}"


@pytest.mark.parametrize("script, old", [("play", "--rs"), ("sim2sim", "--exo_radius"), ("sim_go2", "--exo_radius"),
                                         ("deploy", "--exo_radius")])
def test_a_renamed_flag_names_the_new_one(script, old):
    """R_s is --sphere_radius in every script; the old names stop with one line naming it."""
    import importlib

    module = importlib.import_module(f"legged_gym.scripts.{script}")
    parser = getattr(module, f"{script}_parser")()
    with pytest.raises(SystemExit) as err:
        parser.parse_args(["--policy", "x.json", old, "0.2"] if script != "play" else [old, "0.2"])
    assert str(err.value) == f"error: {old} is now --sphere_radius (one name per concept across the scripts)"
    assert float(parser.parse_args(["--policy", "x.json", "--sphere_radius", "0.2"] if script != "play"
                                   else ["--sphere_radius", "0.2"]).sphere_radius) == 0.2  # deploy passes it on


def test_the_command_line_is_applied_once_over_the_variant(tmp_path):
    """Play sets one env; --num_envs over it wins, and the provenance lists the flags applied."""
    from legged_gym.runs import Play, RunSpec, compose
    from legged_gym.scripts.play import play_parser
    from legged_gym.utils.checkpoints import CheckpointError

    args = play_parser().parse_args(["--task", "go2_multiview", "--num_envs", "3", "--rd", "full"])
    env_cfg, _, provenance = compose(RunSpec("go2_multiview", str(tmp_path), Play(), args, strict=False))
    assert (env_cfg.env.num_envs, env_cfg.remote_dropout.mode) == (3, "full")
    assert provenance["flags"] == ["num_envs", "rd"] and "config.json" in provenance["note"]
    with pytest.raises(CheckpointError, match="config.json"):
        compose(RunSpec("go2_multiview", str(tmp_path), Play(), args))  # strict: a run needs its config.json
