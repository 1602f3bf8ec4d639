"""play.py end to end on the CPU: a 2-iteration checkpoint trained into a tmp log root, played headless.

Checks the video (frames, not blank), the mirror of world 0 (its tile), the export (TorchScript and ONNX
Runtime equal the checkpoint's act_inference on a real observation) and the checkpoint errors.
The student side of play.py is tested in tests/test_play_student.py.
"""

import functools
import json

import cv2
import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from legged_gym.eval import playback
from legged_gym.eval.episodes import EpisodeRecorder, episode_outcomes
from legged_gym.eval.runner import StepProbe
from legged_gym.scripts import play, sim2sim, train
from legged_gym.utils import checkpoints, cli
from legged_gym.eval.policy_io import load_policy
from legged_gym.sim.mirror import WorldMirror
from legged_gym.utils.video import compose, write_strip

PLAY_STEPS = 30


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run folder with model_0.pt and model_1.pt, trained in-process under a tmp log root."""
    root = tmp_path_factory.mktemp("logs")
    args = cli.train_parser().parse_args(
        ["--num_envs", "4", "--max_iterations", "2", "--device", "cpu", "--headless", "--seed", "3"]
    )
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(checkpoints, "new_run_dir", functools.partial(checkpoints.new_run_dir, root=str(root)))
        return train.train(args)


def play_argv(run_dir, *extra):
    return ["--load_run", run_dir, "--device", "cpu", "--headless", *extra]


@pytest.fixture(scope="module")
def played(run_dir):
    return play.main(play_argv(run_dir, "--steps", str(PLAY_STEPS), "--terrain", "gap", "--difficulty", "0.5"))


@pytest.fixture(scope="module")
def env_and_policy(run_dir):
    """The play env with the checkpoint's deployed policy, stepped a little so the history holds real frames."""
    args = play.play_parser().parse_args(play_argv(run_dir, "--terrain", "hurdle"))
    env, _, policy, _ = playback.make_env_and_policy(args)
    assert policy.kind == "teacher"
    for _ in range(12):
        env.step(policy.act(env.get_observations()))
    return env, policy


def test_play_writes_a_video_of_world_0(played, run_dir):
    assert played.checkpoint == f"{run_dir}/model_1.pt"
    assert played.video == f"{run_dir}/videos/play_model_1.mp4"
    cap = cv2.VideoCapture(played.video)
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == PLAY_STEPS // play.FRAME_EVERY
    assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(25.0)
    ok, frame = cap.read()
    cap.release()
    assert ok and frame.shape == (480, 640, 3)
    assert frame.std() > 5.0  # robot and terrain, not a blank or uniform image
    assert played.episodes and all(ep.steps > 0 for ep in played.episodes)


def test_mirror_shows_the_tile_and_pose_of_world_0(env_and_policy):
    env, _ = env_and_policy
    mirror = WorldMirror(env.scene, world=0)
    mirror.sync()
    slots, sim = env.scene.layout.slots, env.sim
    np.testing.assert_allclose(mirror.data.geom_xpos[slots], sim.geom_xpos[0, slots].numpy(), atol=1e-5)
    np.testing.assert_allclose(mirror.data.geom_xmat[slots], sim.geom_xmat[0, slots].flatten(1).numpy(), atol=1e-5)
    np.testing.assert_allclose(mirror.model.geom_size[slots], sim.geom_size[0, slots].numpy())
    np.testing.assert_allclose(mirror.data.qpos, sim.qpos[0].numpy(), atol=1e-6)
    assert not np.array_equal(env.scene.mjm.geom_size[slots], mirror.model.geom_size[slots])  # sim model untouched


def test_compose_puts_panels_beside_the_view():
    rgb = np.zeros((48, 64, 3), np.uint8)
    depth = np.linspace(0.0, 1.0, 24 * 32).reshape(24, 32)  # float in [0, 1], half the height
    exo = np.full((48, 20, 3), 200, np.uint8)
    out = compose(rgb, [depth, exo])
    assert out.shape == (48, 64 + 64 + 20, 3) and out.dtype == np.uint8
    assert out[:, 64:128].max() == 255 and (out[:, 128:] == 200).all()


@pytest.mark.parametrize("name, tolerance", [("strip.png", 0), ("strip.jpg", 12)])
def test_write_strip_puts_frames_left_to_right_in_the_paths_format(tmp_path, name, tolerance):
    """PNG is lossless; a .jpg path gives a JPEG (the committed qualitative strips), close to the frames."""
    frames = [np.full((32, 40, 3), value, np.uint8) for value in (30, 120, 220)]
    path = str(tmp_path / name)
    write_strip(frames, path)
    image = cv2.cvtColor(cv2.imread(path), cv2.COLOR_BGR2RGB)
    assert image.shape == (32, 120, 3)
    assert np.abs(image.astype(int) - np.concatenate(frames, axis=1)).max() <= tolerance
    with open(path, "rb") as f:
        assert f.read(4) == (b"\x89PNG" if name.endswith(".png") else b"\xff\xd8\xff\xe0")


def test_a_strip_that_is_not_an_image_is_an_error(tmp_path, capsys):
    with pytest.raises(ValueError, match="a strip is written as .png, .jpg, .jpeg"):
        write_strip([np.zeros((4, 4, 3), np.uint8)], str(tmp_path / "strip.txt"))
    with pytest.raises(SystemExit):  # refused before any rollout
        play.play_parser().parse_args(["--strip", "strip.mp4"])
    assert "the strip is an image" in capsys.readouterr().err


def test_export_matches_the_checkpoint_actor(played, env_and_policy):
    env, policy = env_and_policy
    lay = env.layout
    obs = env.obs_buf
    inputs = (obs[:, lay.proprio], obs[:, lay.history], obs[:, lay.scan])
    with torch.no_grad():
        expected = policy.model.act_inference(*inputs).numpy()
        jit = torch.jit.load(str(played.exported["jit"]))(*inputs).numpy()
    np.testing.assert_allclose(policy.act(env.get_observations()).numpy(), expected, atol=1e-6)
    graph_inputs = [i.name for i in onnx.load(str(played.exported["onnx"])).graph.input]
    assert graph_inputs == ["proprio", "history", "scandots"]
    session = ort.InferenceSession(str(played.exported["onnx"]), providers=["CPUExecutionProvider"])
    onnx_out = session.run(None, dict(zip(graph_inputs, (x.numpy() for x in inputs))))[0]
    np.testing.assert_allclose(jit, expected, atol=1e-5)
    np.testing.assert_allclose(onnx_out, expected, atol=1e-5)

    meta = json.loads(played.exported["metadata"].read_text())
    assert meta["joint_order"][:3] == ["FL_hip_joint", "FL_thigh_joint", "FL_calf_joint"]
    assert meta["observation"]["slices"]["history"] == [lay.history.start, lay.history.stop]
    assert meta["control_dt"] == pytest.approx(0.02) and meta["task"] == "go2_parkour_teacher"


def test_missing_checkpoint_names_the_path(run_dir):
    with pytest.raises(SystemExit) as err:
        play.main(play_argv(run_dir, "--checkpoint", "99"))
    assert "model_99.pt" in str(err.value) and run_dir in str(err.value)


def test_a_checkpoint_number_beside_a_checkpoint_file_is_refused(run_dir):
    """--load_run names the file itself: an iteration beside it would be dropped without a word."""
    with pytest.raises(checkpoints.CheckpointError, match="--checkpoint 5 with a checkpoint file"):
        checkpoints.resolve_checkpoint("", f"{run_dir}/model_1.pt", 5)
    assert checkpoints.resolve_checkpoint("", f"{run_dir}/model_1.pt", -1) == f"{run_dir}/model_1.pt"


def test_checkpoint_errors_of_the_loader(run_dir, env_and_policy, tmp_path):
    env, _ = env_and_policy
    _, train_cfg, _ = playback.play_cfgs(play.play_parser().parse_args(play_argv(run_dir)))
    missing = str(tmp_path / "model_5.pt")
    with pytest.raises(checkpoints.CheckpointError, match="model_5.pt does not exist"):
        load_policy(missing, env, train_cfg)

    saved = torch.load(f"{run_dir}/model_1.pt", weights_only=False)
    weight = saved["actor_state_dict"]["scan_encoder.0.weight"]
    saved["actor_state_dict"]["scan_encoder.0.weight"] = weight[:, :100]  # a checkpoint of 100 scandots
    other = tmp_path / "model_1.pt"
    torch.save(saved, other)
    (tmp_path / "config.json").write_text(json.dumps({"task": "go2_other_task"}))
    with pytest.raises(checkpoints.CheckpointError, match="(?s)go2_other_task.*size mismatch"):
        load_policy(str(other), env, train_cfg)


def test_episode_summary_reports_a_fall(env_and_policy):
    """play's episodes come from eval's recorder: a fall, then the episode the reset started."""
    env, _ = env_and_policy
    probe, recorder = StepProbe(env), EpisodeRecorder(env.num_envs, env.dt, device=env.device)
    env.sim.qpos[0, 3:7] = torch.tensor([0.0, 1.0, 0.0, 0.0])  # base upside down: terminates as a fall
    for _ in range(2):
        probe.before()
        _, rewards, dones, extras = env.step(torch.zeros(env.num_envs, env.num_actions))
        recorder.step(**probe.after(rewards, dones, extras))
    fell, running = episode_outcomes(recorder.finish(), recorder.running())
    assert (fell.outcome, fell.env, fell.goals, fell.steps) == ("fell", 0, 0, 1)
    assert (running.outcome, running.env, running.steps) == ("running", 0, 1)


def test_play_takes_the_run_settings_of_its_task(run_dir, tmp_path):
    """A run trained with --delay plays with the delay (its config.json), whatever the registered
    config says; a run of another task does not lend its settings (load_policy refuses it)."""
    saved = json.loads(open(f"{run_dir}/config.json").read())
    saved["env_cfg"]["control"]["action_delay"] = 1
    (tmp_path / "config.json").write_text(json.dumps(saved))
    (tmp_path / "model_1.pt").write_bytes(open(f"{run_dir}/model_1.pt", "rb").read())
    env_cfg, _, path = playback.play_cfgs(play.play_parser().parse_args(play_argv(str(tmp_path))))
    assert env_cfg.control.action_delay == 1 and path == str(tmp_path / "model_1.pt")
    assert env_cfg.env.num_envs == 1 and not env_cfg.domain_rand.push_robots  # play's own settings on top

    saved["task"] = "go2_multiview"
    (tmp_path / "config.json").write_text(json.dumps(saved))
    env_cfg, _, _ = playback.play_cfgs(play.play_parser().parse_args(play_argv(str(tmp_path))))
    assert env_cfg.control.action_delay == 0


def test_sim2sim_runs_the_export_in_plain_mujoco(played, tmp_path):
    """The export walks in C MuJoCo through the deploy runtime: episodes end, frames and results are written."""
    video, out = tmp_path / "s2s.mp4", tmp_path / "s2s.json"
    results = sim2sim.main(["--policy", str(played.exported["metadata"]), "--terrain", "hurdle", "--episodes", "2",
                            "--seconds", "1", "--video", str(video), "--out", str(out)])
    assert len(results) == 2
    assert all(0 < r.steps <= 50 and r.outcome in ("fell", "all goals", "time-out") for r in results)
    cap = cv2.VideoCapture(str(video))
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == sum((r.steps + 1) // 2 for r in results)
    cap.release()
    saved = json.loads(out.read_text())
    assert [e["steps"] for e in saved["episodes"]] == [r.steps for r in results] and saved["terrain"] == "hurdle"
    # on the evaluation's 5 × 5 tile set instead (episode k on tile k, as play.py's env k)
    (again,) = sim2sim.main(["--policy", str(played.exported["metadata"]), "--terrain", "hurdle", "--course", "eval",
                             "--seconds", "0.2"])
    assert again.steps == 10


def test_sim2sim_refuses_what_it_cannot_run(played, tmp_path):
    with pytest.raises(SystemExit, match="nope.json: cannot read the export's metadata"):
        sim2sim.main(["--policy", str(tmp_path / "nope.json")])
    with pytest.raises(SystemExit, match=r"control_dt 0.02 s is not a whole number of 0.003 s physics steps"):
        sim2sim.main(["--policy", str(played.exported["metadata"]), "--timestep", "0.003"])
    metadata = json.loads(played.exported["metadata"].read_text())
    student = tmp_path / "run" / "exported" / "student.json"
    student.parent.mkdir(parents=True)
    student.write_text(json.dumps({**metadata, "depth": {}}))
    (tmp_path / "run" / "config.json").write_text("{}")
    with pytest.raises(SystemExit, match="student.json: depth.cameras is missing"):
        sim2sim.main(["--policy", str(student)])
    with pytest.raises(SystemExit, match="--rd, --sphere_radius and --exo_shift are for student exports"):
        sim2sim.main(["--policy", str(played.exported["metadata"]), "--rd", "off"])
