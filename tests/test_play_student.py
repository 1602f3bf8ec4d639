"""play.py on the phase-2 depth student, end to end on the CPU.

Module fixtures train a 2-iteration teacher and a 1-iteration student (10-step rollouts, to stay fast)
under a tmp log root, then play the student headless. Checks the video's depth panels and the frame
strip, the forced remote-camera cut (--drop_at) and full dropout (--rd full) as world 0's policy sees
them, that the exported student (TorchScript, ONNX Runtime) acts as the checkpoint does, and the errors
for checkpoints that do not fit the task.
"""

import functools
import json
import os

import cv2
import numpy as np
import onnxruntime as ort
import pytest
import torch

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.deploy import OnnxModule, StudentRuntime
from legged_gym.eval import playback
from legged_gym.scripts import play, sim2sim, train
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.task_registry import task_registry

STUDENT = "go2_multiview"
STEPS = 30  # 0.6 s of control
DROP_AT = 0.2  # s
VIEW_W, VIEW_H = 640, 480  # the robot view; the depth panel column is 360 wide (87 × 240/58)
PANEL_W = 360
PRETRAINED = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained")


def _small_student_cfgs(get_cfgs, name):
    """The task's configs with 10-step rollouts (two 5-step BPTT windows) for a fast student iteration."""
    env_cfg, train_cfg = get_cfgs(name)
    if hasattr(train_cfg, "student"):
        train_cfg.runner.num_steps_per_env, train_cfg.algorithm.gradient_length = 10, 5
    return env_cfg, train_cfg


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(teacher run folder, student run folder), trained in-process under a tmp log root."""
    root = tmp_path_factory.mktemp("logs")
    common = ["--num_envs", "2", "--device", "cpu", "--headless", "--seed", "3"]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(checkpoints, "new_run_dir", functools.partial(checkpoints.new_run_dir, root=str(root)))
        teacher = train.train(cli.train_parser().parse_args([*common, "--max_iterations", "2"]))
        mp.setattr(task_registry, "get_cfgs", functools.partial(_small_student_cfgs, task_registry.get_cfgs))
        student = train.train(cli.train_parser().parse_args(
            [*common, "--task", STUDENT, "--max_iterations", "1", "--teacher", teacher]))
    return teacher, student


def play_argv(run, *extra, task=STUDENT):
    return ["--task", task, "--load_run", run, "--device", "cpu", "--headless", "--terrain", "gap",
            "--difficulty", "0.5", *extra]


@pytest.fixture(scope="module")
def played(runs, tmp_path_factory):
    """The student played with RD off and world 0's remote camera cut at DROP_AT, with export and strip."""
    strip = str(tmp_path_factory.mktemp("strip") / "strip.png")
    argv = play_argv(runs[1], "--steps", str(STEPS), "--rd", "off", "--drop_at", str(DROP_AT),
                     "--strip", strip, "--strip_frames", "3")
    return play.main(argv)


def first_episode(trace):
    """World 0's steps up to (not including) its first reset."""
    ends = [i for i, s in enumerate(trace) if s.done]
    return trace[: ends[0]] if ends else trace


def test_video_and_strip_show_the_depth_panels(played):
    cap = cv2.VideoCapture(played.video)
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == STEPS // play.FRAME_EVERY
    ok, first = cap.read()
    cap.release()
    assert ok and first.shape == (VIEW_H, VIEW_W + PANEL_W, 3)  # wider than the robot view: the panels
    assert first[: VIEW_H // 2, VIEW_W:].std() > 5.0 and first[VIEW_H // 2 + 40 :, VIEW_W:].std() > 5.0  # ego, exo

    strip = cv2.imread(played.strip)
    assert strip.shape == (VIEW_H, 3 * (VIEW_W + PANEL_W), 3)
    last = strip[:, 2 * (VIEW_W + PANEL_W) :]  # the last frame (step 28, 0.56 s: after the cut)
    assert (last[VIEW_H // 2 + 40 :, VIEW_W:] == 0).all()  # exo panel black below its "DROPPED" label
    assert last[VIEW_H // 2 : VIEW_H // 2 + 30, VIEW_W:, 2].max() > 200  # the label, in red (BGR)
    assert last[: VIEW_H // 2, VIEW_W:].std() > 5.0  # the ego image still there


def test_drop_at_cuts_world_0s_remote_camera_from_then_on(played):
    steps = first_episode(played.trace)
    assert len(steps) > 15, "world 0 fell before the cut could be checked"
    flags = np.array([s.remote_flag for s in steps])
    times = np.array([s.t for s in steps])
    cut = int(np.argmax(flags == 0))  # first step whose policy input has b_t = 0
    assert flags[cut] == 0 and (flags[:cut] == 1).all() and (flags[cut:] == 0).all()
    # The first frame rendered at or after DROP_AT (10 Hz) arrives 20 ms later.
    assert DROP_AT <= times[cut] <= DROP_AT + 0.1 + 0.02 + 1e-6
    assert [s.exo_zero for s in steps] == [f == 0 for f in flags]  # the exo image zeros exactly then


def test_rd_full_keeps_the_remote_flag_zero(runs):
    result = play.main(play_argv(runs[1], "--steps", "12", "--rd", "full", "--no_export"))
    assert result.trace and all(s.remote_flag == 0 and s.exo_zero for s in result.trace)


@pytest.fixture(scope="module")
def env_and_policy(runs):
    """The play env and deployed student, stepped to a step where a new depth frame arrives."""
    env, env_cfg, policy, _ = playback.make_env_and_policy(play.play_parser().parse_args(play_argv(runs[1])))
    assert policy.kind == "student" and policy.cameras == ("ego", "exo")
    obs = env.get_observations()
    for _ in range(8):
        obs, _, dones, _ = env.step(policy.act(obs))
        policy.reset(dones.bool())
    while obs["depth_fresh"][0, 0] == 0:
        obs, _, dones, _ = env.step(policy.act(obs))
        policy.reset(dones.bool())
    return env, policy, obs


def test_export_acts_as_the_checkpoint(played, env_and_policy):
    env, policy, obs = env_and_policy
    hidden = policy.model.get_hidden_state()[0].clone()
    assert hidden.abs().sum() > 0  # a real recurrent state, not the zero start
    state = policy.model.get_hidden_state()
    expected = policy.act(obs).numpy()
    expected_hidden = policy.model.get_hidden_state()[0].numpy()

    lay = env.layout
    inputs = (obs["policy"][:, lay.proprio], obs["policy"][:, lay.history], obs["depth_ego"], obs["depth_exo"],
              obs["remote_flag"], hidden)
    with torch.no_grad():
        jit_actions, jit_hidden = torch.jit.load(str(played.exported["policy"]))(*inputs)
    session = ort.InferenceSession(str(played.exported["policy_onnx"]), providers=["CPUExecutionProvider"])
    names = [i.name for i in session.get_inputs()]
    assert names == ["proprio", "history", "ego", "exo", "remote_flag", "hidden"]
    onnx_actions, onnx_hidden = session.run(None, dict(zip(names, (x.numpy() for x in inputs))))
    for actions, h in ((jit_actions.numpy(), jit_hidden.numpy()), (onnx_actions, onnx_hidden)):
        np.testing.assert_allclose(actions, expected, atol=1e-5)
        np.testing.assert_allclose(h, expected_hidden, atol=1e-5)

    # Only what a robot has: the teacher's inputs in the policy group do not change the action.
    policy.model.reset(hidden_state=state)
    spoiled = obs.clone()
    spoiled["policy"][:, lay.scan.start : lay.history.start] += 1.0
    spoiled["policy"][:, slice(*lay.yaw_slice)] += 1.0
    np.testing.assert_allclose(policy.act(spoiled).numpy(), expected, atol=1e-6)


def test_export_metadata_has_the_camera_settings(played):
    meta = json.loads(played.exported["metadata"].read_text())
    assert meta["task"] == STUDENT and meta["joint_order"][0] == "FL_hip_joint" and meta["control_dt"] == 0.02
    depth = meta["depth"]
    assert depth["resolution"] == {"width": 106, "height": 60} and depth["resize"] == [58, 87]
    assert depth["hfov_deg"] == 87.0 and depth["clip_m"] == [0.0, 3.0]
    assert depth["crop"] == {"top": 0, "bottom": 2, "left": 4, "right": 4}
    assert depth["update_rate_hz"] == pytest.approx(10.0) and depth["latency_s"] == pytest.approx(0.02)
    assert depth["remote_flag_input"] is True and meta["student"]["use_remote_flag"] is True
    assert set(meta["modules"]) == {"policy", "encoder", "actor"}


def test_a_teacher_checkpoint_for_a_student_task_is_a_clear_error(runs):
    teacher, student = runs
    with pytest.raises(SystemExit) as err:
        play.main(play_argv(teacher, "--steps", "1"))
    assert "teacher checkpoint" in str(err.value) and "go2_parkour_teacher" in str(err.value)
    assert "plays a student" in str(err.value)
    with pytest.raises(SystemExit) as err:
        play.main(play_argv(student, "--steps", "1", task="go2_parkour_teacher"))
    assert "student checkpoint" in str(err.value) and f"'{STUDENT}'" in str(err.value)


def test_a_checkpoint_of_another_student_variant_names_its_task(runs):
    with pytest.raises(SystemExit) as err:
        play.main(play_argv(runs[1], "--steps", "1", task="go2_multiview_ego"))
    message = str(err.value)
    assert f"trained for task '{STUDENT}'" in message and "cameras ego" in message


def test_student_flags_on_the_teacher_task_are_an_error(runs):
    with pytest.raises(SystemExit) as err:
        play.main(play_argv(runs[0], "--rd", "random", task="go2_parkour_teacher"))
    assert "--rd is for student tasks" in str(err.value)


@pytest.mark.parametrize("flag, value", [("--rd", "full"), ("--sphere_radius", "0.2"), ("--drop_at", "1")])
def test_remote_camera_flags_on_an_onboard_only_student_are_an_error(flag, value):
    """The shipped onboard-only student (its run's depth.cameras: ego) would play on as if the flag were unset."""
    with pytest.raises(SystemExit) as err:
        play.main(["--task", "go2_multiview_ego", "--load_run", os.path.join(PRETRAINED, "go2_multiview_ego"),
                   "--device", "cpu", "--headless", "--steps", "1", flag, value])
    assert str(err.value.code) == (f"error: {flag} acts on the remote camera; the model of 'go2_multiview_ego' reads "
                                   "none (cameras: ego)")


def test_versus_plays_both_models_in_the_same_worlds_and_stacks_them(runs, tmp_path):
    """--versus: the student, then the teacher with the same flags; one video and strip, student on top,
    the narrower teacher frames padded black on the right, each half labelled."""
    teacher, student = runs
    video, strip = str(tmp_path / "versus.mp4"), str(tmp_path / "versus.png")
    result = play.main(play_argv(student, "--steps", "12", "--no_export", "--video", video, "--strip", strip,
                                 "--strip_frames", "2", "--versus", f"go2_parkour_teacher={teacher}"))
    assert result.first.checkpoint.startswith(student) and result.second.checkpoint.startswith(teacher)
    assert len({result.first.video, result.second.video, video}) == 3
    width = VIEW_W + PANEL_W
    cap = cv2.VideoCapture(video)
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == 12 // play.FRAME_EVERY
    ok, frame = cap.read()
    cap.release()
    assert ok and frame.shape == (2 * VIEW_H, width, 3)
    assert frame[: VIEW_H, VIEW_W:].std() > 5.0  # the student's depth panels, on top
    assert frame[VIEW_H + 40 :, VIEW_W + 8 :].max() < 40  # the teacher has none: black padding (mp4 noise)
    for top in (0, VIEW_H):  # each half's label: a black box with white text in its top-left corner
        corner = frame[top : top + 30, :200]
        assert corner.min() < 20 and corner.max() > 200
    assert cv2.imread(strip).shape == (2 * VIEW_H, 2 * width, 3)


@pytest.mark.parametrize("task, checkpoint, label", [
    ("go2_multiview", "pretrained/go2_multiview/model_234.pt", "go2_multiview, model_234"),
    ("go2_multiview", "logs/go2_multiview/Dec14_rd/model_7.pt", "go2_multiview: Dec14_rd/model_7")])
def test_versus_labels_name_the_task_and_the_model(task, checkpoint, label):
    assert play._versus_label(task, checkpoint) == label


@pytest.mark.parametrize("value, message", [("go2_multiview", "expected TASK=RUN"),
                                            ("go2_nope=some_run", "unknown task 'go2_nope'")])
def test_a_bad_versus_value_is_a_usage_error(value, message, capsys):
    with pytest.raises(SystemExit):
        play.play_parser().parse_args(["--versus", value])
    assert message in capsys.readouterr().err


def test_the_deploy_runtime_runs_the_export_as_the_checkpoint(runs, played):
    """StudentRuntime with the exported encoder (on each new frame) and actor (every step) in onnxruntime
    gives the checkpoint's actions step by step, fed world 0's proprio, history, images and b_t as the
    env delivers them."""
    meta = json.loads(played.exported["metadata"].read_text())
    folder = played.exported["metadata"].parent
    networks = {key: OnnxModule(str(folder / meta["modules"][key]["onnx"])) for key in ("encoder", "actor")}
    runtime = StudentRuntime(meta, networks["encoder"], networks["actor"])
    env, _, policy, _ = playback.make_env_and_policy(play.play_parser().parse_args(play_argv(runs[1])))
    lay, obs, fresh_steps = env.layout, env.get_observations(), 0
    for _ in range(16):
        actions = policy.act(obs)
        state = {"proprio": obs["policy"][0, lay.proprio].numpy(), "history": obs["policy"][0, lay.history].numpy()}
        fresh = bool(obs["depth_fresh"][0, 0] > 0)
        got = runtime.act(state, obs["depth_ego"][0, 0].numpy(), obs["depth_exo"][0, 0].numpy(),
                          float(obs["remote_flag"][0, 0]), fresh)
        np.testing.assert_allclose(got, actions[0].numpy(), atol=1e-5)
        fresh_steps += fresh
        obs, _, dones, _ = env.step(actions)
        if dones[0]:  # a new episode: the two keep different frames until its first one
            break
        policy.reset(dones.bool())
    assert fresh_steps >= 2  # the encoder ran on delivered frames, not only at the start


def test_sim2sim_runs_a_student_export(played, tmp_path):
    """A student export in C MuJoCo with its cameras, under the remote-camera probes; the JSON records them."""
    out = tmp_path / "student.json"
    (result,) = sim2sim.main(["--policy", str(played.exported["metadata"]), "--terrain", "step", "--seconds", "0.3",
                              "--rd", "full", "--sphere_radius", "0.2", "--exo_shift", "0", "0", "0.5",
                              "--strip", str(tmp_path / "strip.png"), "--out", str(out)])
    assert result.steps == 15 and (tmp_path / "strip.png").is_file()
    recorded = json.loads(out.read_text())["vision"]
    assert recorded == {"rd": "full", "sphere_radius": 0.2, "exo_shift": [0.0, 0.0, 0.5]}


def _video_frames(path) -> list:
    cap, frames = cv2.VideoCapture(str(path)), []
    while (read := cap.read())[0]:
        frames.append(read[1].astype(np.float32))
    cap.release()
    return frames


def test_every_frame_of_a_two_episode_sim2sim_video_shows_the_scene(played, tmp_path):
    """sim2sim's video and camera renderers are made again each episode: the second episode's frames
    equal those of the same episode run first (episode k is --seed + k's), not a freed framebuffer's noise."""
    policy, steps = str(played.exported["metadata"]), ["--terrain", "gap", "--seconds", "0.2", "--rd", "off"]
    both = sim2sim.main(["--policy", policy, *steps, "--episodes", "2", "--video", str(tmp_path / "both.mp4")])
    (second,) = sim2sim.main(["--policy", policy, *steps, "--seed", "2", "--video", str(tmp_path / "second.mp4")])
    assert second == both[1]
    frames, alone = _video_frames(tmp_path / "both.mp4"), _video_frames(tmp_path / "second.mp4")
    first_episode_frames = (both[0].steps + 1) // 2  # a frame every other control step
    assert len(frames) == first_episode_frames + len(alone) and alone
    for k, frame in enumerate(alone):
        assert frame.std() > 20.0  # the robot on its course
        gap = np.abs(frames[first_episode_frames + k] - frame).mean()
        assert gap < 2.0, f"frame {k} of the second episode differs by {gap:.1f} grey levels on average"
