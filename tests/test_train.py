"""train.py end to end on the CPU: logs, checkpoints, resume, clear errors."""

import glob
import json
import os
import re
import signal

import pytest
import torch

from legged_gym.scripts import train as train_script
from legged_gym.utils import checkpoints, training


@pytest.fixture(scope="module")
def log_root(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("logs"))
    mp = pytest.MonkeyPatch()
    mp.setattr(checkpoints, "LOG_ROOT", root)
    yield root
    mp.undo()


ARGS = ["--task", "go2_parkour_teacher", "--num_envs", "8", "--device", "cpu", "--headless",
        "--experiment_name", "t"]


def test_train_then_resume_continues_count_and_optimizers(log_root):
    torch.backends.cuda.matmul.allow_tf32 = False
    first = train_script.train(train_script.cli.train_parser().parse_args(ARGS + ["--max_iterations", "2"]))
    assert torch.backends.cuda.matmul.allow_tf32  # the training config's runner.tf32_matmul
    assert glob.glob(os.path.join(first, "events.out.tfevents.*"))
    assert os.path.isfile(os.path.join(first, "config.json"))
    assert checkpoints.checkpoint_iterations(first) == [0, 1]
    saved = torch.load(os.path.join(first, "model_1.pt"), weights_only=False)
    assert saved["iter"] == 1 and saved["optimizer_state_dict"]["state"]
    assert "estimator_optimizer_state_dict" in saved and "adaptation_optimizer_state_dict" in saved

    second = train_script.train(train_script.cli.train_parser().parse_args(
        ARGS + ["--max_iterations", "2", "--resume"]))
    assert checkpoints.checkpoint_iterations(second) == [3]  # iterations 2 and 3; the last is saved
    resumed = torch.load(os.path.join(second, "model_3.pt"), weights_only=False)
    step_before = saved["optimizer_state_dict"]["state"][0]["step"]
    assert resumed["optimizer_state_dict"]["state"][0]["step"] > step_before
    assert not glob.glob(os.path.join(second, "*.tmp"))


def test_resume_continues_the_terrain_curriculum(log_root, tmp_path):
    """A checkpoint carries every env's terrain level; a resume (here with twice the envs) puts each
    env back on its saved level (env i of N takes entry ⌊i·M/N⌋) and its tile; bad levels are refused."""
    run = train_script.train(train_script.cli.train_parser().parse_args(
        ARGS + ["--max_iterations", "1", "--experiment_name", "curriculum"]))
    path = os.path.join(run, "model_0.pt")
    checkpoint = torch.load(path, weights_only=False)
    assert checkpoint["env_state"]["terrain_level"].shape == (8,)
    levels = torch.tensor([7, 6, 5, 4, 3, 2, 1, 0])
    checkpoint["env_state"]["terrain_level"] = levels
    torch.save(checkpoint, path)
    args = ARGS + ["--experiment_name", "curriculum", "--num_envs", "16", "--resume", "--load_run", run]
    runner, _, _ = train_script.setup(train_script.cli.train_parser().parse_args(args))
    env = runner.env
    torch.testing.assert_close(env.level, levels.repeat_interleave(2))
    torch.testing.assert_close(env.tile_ids, env.scene.tile_index(env.level, env.column))
    checkpoint["env_state"]["terrain_level"] = torch.tensor([0, env.num_levels])
    torch.save(checkpoint, path)
    with pytest.raises(ValueError, match="terrain config changed"):
        train_script.setup(train_script.cli.train_parser().parse_args(args))


def test_a_delay_run_resumes_only_with_delay(log_root):
    args = ARGS + ["--experiment_name", "delay", "--max_iterations", "1"]
    run = train_script.train(train_script.cli.train_parser().parse_args(args + ["--delay"]))
    with pytest.raises(SystemExit, match="was trained with --delay .*: pass --delay to resume it"):
        train_script.main(args + ["--resume", "--load_run", run])
    resumed = train_script.train(train_script.cli.train_parser().parse_args(
        args + ["--resume", "--load_run", run, "--delay"]))
    assert checkpoints.checkpoint_iterations(resumed) == [1]


def test_missing_checkpoint_and_bad_flags_are_clear_errors(log_root):
    with pytest.raises(SystemExit, match="run 'nope' not found"):
        train_script.main(ARGS + ["--resume", "--load_run", "nope"])
    with pytest.raises(SystemExit, match="unknown task 'nope'"):
        train_script.main(["--task", "nope", "--device", "cpu"])
    with pytest.raises(SystemExit):
        train_script.main(ARGS + ["--num_envs", "0"])


def test_a_teacher_checkpoint_whose_weights_do_not_fit_is_one_line(log_root, tmp_path):
    """A resumed teacher whose saved weights do not fit the network this task builds (here a layer of
    another width) stops with one line naming the checkpoint and the first mismatch, not torch's listing."""
    first = train_script.train(train_script.cli.train_parser().parse_args(
        ARGS + ["--max_iterations", "1", "--run_name", "misfit"]))
    saved = torch.load(os.path.join(first, "model_0.pt"), weights_only=False)
    name = next(k for k, v in saved["actor_state_dict"].items() if v.dim() == 2)
    saved["actor_state_dict"][name] = saved["actor_state_dict"][name][:-1]
    torch.save(saved, os.path.join(first, "model_0.pt"))
    with pytest.raises(SystemExit) as stop:
        train_script.main(ARGS + ["--max_iterations", "1", "--resume", "--load_run", first])
    message = str(stop.value)
    assert "does not fit the teacher built for this env" in message and f"size mismatch for {name}" in message
    assert "\n" not in message


def test_student_distils_from_a_teacher_run_and_resumes(log_root, capsys):
    teacher = train_script.train(train_script.cli.train_parser().parse_args(
        ["--task", "go2_parkour_teacher", "--num_envs", "4", "--device", "cpu", "--max_iterations", "1"]))
    student_args = ["--task", "go2_multiview", "--num_envs", "4", "--device", "cpu", "--max_iterations", "1",
                    "--experiment_name", "s"]
    parse = train_script.cli.train_parser().parse_args
    trained_as = ["--sphere_radius", "0.3", "--laws", "reference"]
    run = train_script.train(parse(student_args + ["--teacher", teacher, *trained_as]))
    saved = torch.load(os.path.join(run, "model_0.pt"), weights_only=False)
    assert {"student_state_dict", "teacher_state_dict", "optimizer_state_dict"} <= set(saved)
    with open(os.path.join(run, "config.json")) as f:
        env_cfg = json.load(f)["env_cfg"]
    assert env_cfg["exo_camera"]["sphere_radius"] == 0.3  # R_s^t, read by the R_s grid
    assert env_cfg["env"]["training_laws"] == "reference" and env_cfg["exo_camera"]["sphere_law"] == "reference"
    with pytest.raises(SystemExit,
                       match=r"trained with R_s = 0.3 m, this resume would use 0.0 m: pass --sphere_radius 0.3"):
        train_script.main(student_args + ["--resume", "--laws", "reference"])
    with pytest.raises(SystemExit, match=r"trained under the reference laws, this resume would use the paper laws: "
                                         r"pass --laws reference"):
        train_script.main(student_args + ["--resume", "--sphere_radius", "0.3"])
    resumed = train_script.train(parse(student_args + ["--resume", "--teacher", teacher, *trained_as]))
    assert checkpoints.checkpoint_iterations(resumed) == [1]
    assert f"[train] --teacher {teacher} is not read on --resume" in capsys.readouterr().out
    with pytest.raises(SystemExit, match="is a teacher checkpoint and go2_multiview trains a student: resume a run"):
        train_script.main(student_args + ["--resume", "--load_run", teacher])
    _resumable_copy_resumes(resumed, student_args + trained_as)
    with pytest.raises(SystemExit, match="--sphere_radius is for student tasks"):
        train_script.main(ARGS + ["--sphere_radius", "0.1"])
    for bad in ("-1", "inf", "nan"):
        with pytest.raises(SystemExit):
            train_script.main(student_args + ["--sphere_radius", bad])


def test_the_student_backbone_is_a_flag_kept_by_a_resume(log_root):
    args = ["--task", "go2_multiview_ego", "--num_envs", "2", "--device", "cpu", "--max_iterations", "1",
            "--experiment_name", "backbone"]
    run = train_script.train(train_script.cli.train_parser().parse_args(args + ["--backbone", "pooled"]))
    with open(os.path.join(run, "config.json")) as f:
        assert json.load(f)["train_cfg"]["student"]["backbone"] == "pooled"
    saved = torch.load(os.path.join(run, "model_0.pt"), weights_only=False)["student_state_dict"]
    assert saved["depth_encoder.backbones.ego.6.weight"].shape == (64, 64, 3, 3)  # the pooled CNN's third conv
    with pytest.raises(SystemExit, match="trained with student.backbone = 'pooled', .*: pass --backbone pooled$"):
        train_script.main(args + ["--resume", "--load_run", run])
    with pytest.raises(SystemExit, match="--backbone is for student tasks"):
        train_script.main(ARGS + ["--backbone", "pooled"])


def test_set_overrides_a_training_value_that_a_resume_must_repeat(log_root):
    args = ["--task", "go2_multiview_ego", "--num_envs", "2", "--device", "cpu", "--max_iterations", "1",
            "--experiment_name", "set"]
    window = ["--set", "algorithm.gradient_length=120", "--set", "algorithm.num_mini_batches=2"]
    runner, run, _ = train_script.setup(train_script.cli.train_parser().parse_args(args + window))
    assert (runner.alg.gradient_length, runner.alg.num_mini_batches) == (120, 2)
    with open(os.path.join(run, "config.json")) as f:
        assert json.load(f)["train_cfg"]["algorithm"]["gradient_length"] == 120
    runner.save(os.path.join(run, "model_0.pt"))
    resumed_without = r"algorithm.gradient_length = 120, .* use 24: pass --set algorithm.gradient_length=120$"
    with pytest.raises(SystemExit, match=resumed_without):
        train_script.main(args + ["--resume", "--load_run", run])
    for bad, message in (("algorithm.nope=1", "algorithm.nope: the config has no such key"),
                         ("nope.gradient_length=1", "nope.gradient_length: the config has no section nope"),
                         ("algorithm.gradient_length=long", "expected a int like its default 24, got 'long'")):
        with pytest.raises(SystemExit, match=message):
            train_script.main(args + ["--set", bad])
    with pytest.raises(SystemExit):
        train_script.main(args + ["--set", "gradient_length"])


def test_env_set_overrides_an_env_value_that_a_resume_must_repeat(log_root):
    """--env_set reaches the env (the curriculum's starting levels here) and its config.json; a resume
    without it is refused with the flag to pass; a bad key is a one-line error."""
    args = ["--task", "go2_multiview_ego", "--num_envs", "4", "--device", "cpu", "--max_iterations", "1",
            "--experiment_name", "env_set"]
    runner, run, _ = train_script.setup(train_script.cli.train_parser().parse_args(
        args + ["--env_set", "terrain.max_init_terrain_level=9"]))
    assert runner.env.cfg.terrain.max_init_terrain_level == 9
    with open(os.path.join(run, "config.json")) as f:
        assert json.load(f)["env_cfg"]["terrain"]["max_init_terrain_level"] == 9
    runner.save(os.path.join(run, "model_0.pt"))
    with pytest.raises(SystemExit, match=r"terrain.max_init_terrain_level = 9, .* use 5: "
                                         r"pass --env_set terrain.max_init_terrain_level=9$"):
        train_script.main(args + ["--resume", "--load_run", run])
    with pytest.raises(SystemExit, match="terrain.nope: the config has no such key"):
        train_script.main(args + ["--env_set", "terrain.nope=1"])
    with pytest.raises(SystemExit, match=r"--env_set domain_rand.push_interval_s: only terrain.KEY"):
        train_script.main(args + ["--env_set", "domain_rand.push_interval_s=6"])


def test_env_set_trains_the_released_laws_at_the_papers_depth_latency(log_root):
    """`--laws reference --env_set depth.latency_steps=1` (the released laws at the paper's 20 ms) reaches the
    depth pipeline and config.json; a resume must repeat both, the laws asked for first (they set the
    latency too); a teacher, which has no camera, and another depth key are refused in one line."""
    args = ["--task", "go2_multiview_ego", "--num_envs", "4", "--device", "cpu", "--max_iterations", "1",
            "--experiment_name", "latency", "--laws", "reference"]
    runner, run, _ = train_script.setup(train_script.cli.train_parser().parse_args(
        args + ["--env_set", "depth.latency_steps=1"]))
    assert runner.env.depth.images.delay == 1
    with open(os.path.join(run, "config.json")) as f:
        env_cfg = json.load(f)["env_cfg"]
    assert (env_cfg["env"]["training_laws"], env_cfg["depth"]["latency_steps"]) == ("reference", 1)
    runner.save(os.path.join(run, "model_0.pt"))
    resume = ["--resume", "--load_run", run]
    with pytest.raises(SystemExit, match=r"depth.latency_steps = 1, .* use 5: pass --env_set depth.latency_steps=1$"):
        train_script.main(args + resume)
    with pytest.raises(SystemExit, match=r"pass --laws reference$"):
        train_script.main(args[:-2] + resume)
    with pytest.raises(SystemExit, match=r"--env_set depth.latency_steps is for student tasks; "
                                         r"'go2_parkour_teacher' trains without cameras"):
        train_script.main(ARGS + ["--env_set", "depth.latency_steps=1"])
    with pytest.raises(SystemExit, match=r"--env_set depth.cameras: only terrain.KEY, depth.latency_steps"):
        train_script.main(args + ["--env_set", "depth.cameras=exo"])
    with pytest.raises(SystemExit, match=r"--env_set depth.latency_steps: control steps from a frame's render to "
                                         r"the policy, 0 to the 5 between frames, got 7$"):
        train_script.main(args + ["--env_set", "depth.latency_steps=7"])


def test_a_student_task_without_teacher_distils_from_the_shipped_one(log_root, capsys):
    """The design card's command as written: no --teacher takes pretrained/go2_parkour_teacher and says so."""
    run = train_script.train(train_script.cli.train_parser().parse_args(
        ["--task", "go2_multiview", "--num_envs", "2", "--device", "cpu", "--max_iterations", "1",
         "--experiment_name", "shipped"]))
    printed = capsys.readouterr().out  # the teacher's path as given, relative to the working folder
    assert re.search(r"no --teacher: distilling from the shipped teacher \S*pretrained/go2_parkour_teacher\n", printed)
    with open(os.path.join(run, "config.json")) as f:
        assert json.load(f)["teacher"].endswith(os.path.join("pretrained", "go2_parkour_teacher", "model_3296.pt"))


def _resumable_copy_resumes(run: str, args: list):
    """slim_checkpoint.py --resumable: weights kept in float32, Adam's moments stored in bfloat16, and
    a resume from the copy continues the count with the moments back in float32 (to bfloat16 precision)."""
    from legged_gym.scripts import slim_checkpoint

    out = slim_checkpoint.main([run, os.path.join(run, "resumable"), "--resumable"])
    full, compact = (torch.load(p, weights_only=False) for p in (os.path.join(run, "model_1.pt"), out))
    moments = compact["optimizer_state_dict"]["state"][0]
    assert moments["exp_avg"].dtype == torch.bfloat16
    assert moments["step"] == full["optimizer_state_dict"]["state"][0]["step"]
    assert all(torch.equal(v, full["student_state_dict"][k]) for k, v in compact["student_state_dict"].items())
    runner, _, _ = train_script.setup(train_script.cli.train_parser().parse_args(
        args + ["--resume", "--load_run", os.path.dirname(out)]))
    loaded = runner.alg.optimizer.state_dict()["state"][0]
    assert loaded["exp_avg"].dtype == torch.float32 and runner.current_learning_iteration == 2
    torch.testing.assert_close(loaded["exp_avg"], full["optimizer_state_dict"]["state"][0]["exp_avg"],
                               rtol=1e-2, atol=1e-8)


def _signalled_setup(monkeypatch, when: str, at: int):
    """train.setup, its runner signalled with SIGTERM at its `at`-th env step (when="step") or update
    (when="update"); returns a dict that gets the run folder and the count of env steps taken."""
    real_setup, seen = train_script.setup, {"step": 0, "update": 0}

    def counted(call, name: str):
        def wrapped(*a):
            seen[name] += 1
            if name == when and seen[name] == at:
                os.kill(os.getpid(), signal.SIGTERM)
            return call(*a)
        return wrapped

    def setup_that_is_signalled(args):
        runner, log_dir, iterations = real_setup(args)
        seen["log_dir"] = log_dir
        for owner, name in ((runner.env, "step"), (runner.alg, "update")):
            setattr(owner, name, counted(getattr(owner, name), name))
        return runner, log_dir, iterations

    monkeypatch.setattr(train_script, "setup", setup_that_is_signalled)
    return seen


def test_sigterm_stops_at_the_next_control_step_and_keeps_the_last_complete_iteration(log_root, monkeypatch, capsys):
    seen = _signalled_setup(monkeypatch, "step", 30)  # during iteration 1 (24 steps each)
    with pytest.raises(SystemExit) as stopped:
        train_script.train(train_script.cli.train_parser().parse_args(
            ARGS + ["--max_iterations", "5", "--experiment_name", "stopped"]))
    assert stopped.value.code == 128 + signal.SIGTERM
    assert seen["step"] == 30 and seen["update"] == 1  # the step that took the signal was the last
    assert checkpoints.checkpoint_iterations(seen["log_dir"]) == [0]
    assert torch.load(os.path.join(seen["log_dir"], "model_0.pt"), weights_only=False)["iter"] == 0
    assert "stopped by SIGTERM: the last complete iteration is 0: kept" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is gone with the run


def test_sigterm_during_an_update_saves_that_iteration(log_root, monkeypatch):
    seen = _signalled_setup(monkeypatch, "update", 2)
    with pytest.raises(SystemExit):
        train_script.train(train_script.cli.train_parser().parse_args(
            ARGS + ["--max_iterations", "5", "--experiment_name", "stopped_update"]))
    assert seen["step"] == 48  # no step of iteration 2
    assert checkpoints.checkpoint_iterations(seen["log_dir"]) == [0, 1]
    assert torch.load(os.path.join(seen["log_dir"], "model_1.pt"), weights_only=False)["iter"] == 1


def test_a_cpu_run_sized_for_a_gpu_says_so_and_storage_that_does_not_fit_stops_it(log_root, monkeypatch, capsys):
    """Before the runner allocates its rollout storage: 65 envs on the CPU are more than a CPU run takes
    (one line), and a machine with 1 MiB free cannot hold their 4.5 MiB of storage (one error line)."""
    monkeypatch.setattr(training, "free_memory_bytes", lambda device: 2**20)
    with pytest.raises(SystemExit) as err:
        train_script.main(ARGS + ["--num_envs", "65", "--experiment_name", "too_big"])
    message = str(err.value.code)
    assert message == ("error: the rollout storage of 65 envs × 24 steps needs 4.5 MiB and this machine has 1.0 MiB "
                       "free: pass a smaller --num_envs (at most 14 would fit)")
    out = capsys.readouterr().out
    assert "go2_parkour_teacher at 65 envs is sized for a GPU" in out and "on a CPU pass --num_envs 4" in out
    assert not os.path.exists(os.path.join(log_root, "too_big"))  # stopped before anything was written
    monkeypatch.undo()
    assert 0 < training.free_memory_bytes("cpu") < 2**50  # this machine's MemAvailable


def test_a_run_saved_before_the_frozen_history_encoder_resumes_only_as_it_trained(log_root):
    """A student's config.json without student.freeze_history_encoder fine-tuned φ (the earlier default):
    a resume under today's default (frozen) is refused with the flag that keeps the run's training."""
    args = ["--task", "go2_multiview_ego", "--num_envs", "2", "--device", "cpu", "--max_iterations", "1",
            "--experiment_name", "phi"]
    tuned = ["--set", "student.freeze_history_encoder=false"]
    run = train_script.train(train_script.cli.train_parser().parse_args(args + tuned))
    path = os.path.join(run, "config.json")
    with open(path) as f:
        config = json.load(f)
    assert config["train_cfg"]["student"].pop("freeze_history_encoder") is False  # as a run saved before the key
    with open(path, "w") as f:
        json.dump(config, f)
    with pytest.raises(SystemExit, match=r"trained with student.freeze_history_encoder = False, this resume would "
                                         r"use True: pass --set student.freeze_history_encoder=false$"):
        train_script.main(args + ["--resume", "--load_run", run])
    resumed = train_script.train(train_script.cli.train_parser().parse_args(
        args + ["--resume", "--load_run", run, *tuned]))
    saved = torch.load(os.path.join(resumed, "model_1.pt"), weights_only=False)
    assert checkpoints.checkpoint_iterations(resumed) == [1] and "student_state_dict" in saved


def test_the_latest_checkpoint_is_written_at_most_every_interval(log_root, monkeypatch):
    """runner.latest_save_interval_s: an iteration's checkpoint is written when that long has passed since
    the last write (the first is written), the save_interval multiples always, the last iteration always;
    the latest unkept one is removed when the next is on disk."""
    from rsl_rl_ext.runners import atomic_save

    clock = [0.0]
    monkeypatch.setattr(atomic_save.time, "monotonic", lambda: clock[0])
    runner, log_dir, _ = train_script.setup(train_script.cli.train_parser().parse_args(
        ARGS + ["--experiment_name", "latest", "--set", "runner.save_interval=4",
                "--set", "runner.latest_save_interval_s=10"]))
    written = []
    real = atomic_save.save_atomically

    def counted(obj, path):
        written.append(obj["iter"])
        real(obj, path)

    monkeypatch.setattr(atomic_save, "save_atomically", counted)
    for it in range(7):  # an iteration every 4 s
        clock[0] = 4.0 * it
        runner.current_learning_iteration = it
        runner.save(os.path.join(log_dir, f"model_{it}.pt"))
    runner.save(os.path.join(log_dir, "model_6.pt"))  # rsl-rl's final save repeats the last path
    # 0: the first (and kept); 1, 2: within 10 s of it; 3: 12 s after; 4: kept; 5, 6: within 10 s of 4's;
    # 6 again: the final save
    assert written == [0, 3, 4, 6]
    assert checkpoints.checkpoint_iterations(log_dir) == [0, 4, 6]


def test_a_one_camera_student_stores_only_the_images_it_reads(log_root):
    """The DAgger storage keeps the obs_groups' groups: the onboard-only task's none of the remote
    camera's (zero) images, the combined task's both, in float16."""
    from rsl_rl_ext.algorithms.storage_size import planned_storage, storage_bytes

    stored = {}
    for task in ("go2_multiview_ego", "go2_multiview"):
        runner, _, _ = train_script.setup(train_script.cli.train_parser().parse_args(
            ["--task", task, "--num_envs", "2", "--device", "cpu", "--experiment_name", "groups"]))
        observations = runner.alg.storage.observations
        stored[task] = sorted(observations.keys()), storage_bytes(runner.alg.storage)
        assert storage_bytes(planned_storage(runner.env, runner.cfg)) == stored[task][1]
        assert all(observations[g].dtype == torch.float16 for g in observations.keys() if g.startswith("depth_e"))
    assert stored["go2_multiview_ego"][0] == ["depth_ego", "depth_fresh", "policy", "remote_flag"]
    assert stored["go2_multiview"][0] == ["depth_ego", "depth_exo", "depth_fresh", "policy", "remote_flag"]
    image_bytes = 120 * 2 * 58 * 87 * 2  # steps × envs × one camera's float16 image
    assert stored["go2_multiview"][1] - stored["go2_multiview_ego"][1] == image_bytes
