"""The deploy runtime checks an export when it loads it, and sim2sim exports a run itself.

sim2sim is given a shipped run folder (copied, without an export) and makes the export first; then
each broken copy of that export (metadata key missing, mistyped or out of range, joints the robot does
not have, the observation layout or image size against the networks, an unreadable or wrong ONNX file,
the task against the run and its cameras) ends sim2sim with one line naming the file and the key,
before any episode.
"""

import json
import os
import shutil

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.deploy import ExportError, load_export
from legged_gym.scripts import sim2sim
from legged_gym.sim.scene import JOINTS

PRETRAINED = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained")
SHORT = ["--terrain", "step", "--seconds", "0.1"]


def _run_copy(root, name: str) -> str:
    """A shipped run folder's config.json and model_N.pt, without any export."""
    run = root / name
    run.mkdir()
    for f in os.listdir(os.path.join(PRETRAINED, name)):
        if f == "config.json" or f.endswith(".pt"):
            shutil.copy(os.path.join(PRETRAINED, name, f), run / f)
    return str(run)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """{"teacher", "student"}: run folders whose export sim2sim made from the run folder alone."""
    root = tmp_path_factory.mktemp("runs")
    runs = {"teacher": _run_copy(root, "go2_parkour_teacher"), "student": _run_copy(root, "go2_multiview")}
    for kind, run in runs.items():
        (result,) = sim2sim.main(["--policy", run, *SHORT])
        assert result.steps == 5 and os.path.isfile(os.path.join(run, "exported", f"{kind}.json"))
    return runs


def test_sim2sim_takes_a_run_folder_or_checkpoint_and_reuses_its_export(exported, capsys):
    run = exported["student"]
    (checkpoint,) = [f for f in os.listdir(run) if f.endswith(".pt")]
    made = os.path.getmtime(os.path.join(run, "exported", "student.json"))
    (result,) = sim2sim.main(["--policy", os.path.join(run, checkpoint), *SHORT])
    assert result.steps == 5 and "exporting" not in capsys.readouterr().out
    assert os.path.getmtime(os.path.join(run, "exported", "student.json")) == made


def broken(exported, kind: str, tmp_path, change=None, replace=None) -> str:
    """A copy of the `kind` run with its export, `change(metadata)` applied to the metadata and
    `replace(folder)` to its files; the metadata's path."""
    run = tmp_path / kind
    shutil.copytree(exported[kind], run)
    path = run / "exported" / f"{kind}.json"
    if change is not None:
        metadata = json.loads(path.read_text())
        change(metadata)
        path.write_text(json.dumps(metadata))
    if replace is not None:
        replace(run / "exported")
    return str(path)


def _one_line_sim2sim_error(path: str, *match: str):
    with pytest.raises(SystemExit) as err:
        sim2sim.main(["--policy", path, *SHORT])
    message = str(err.value.code)
    assert message.startswith(f"error: {path}") or message.startswith(f"error: {os.path.dirname(path)}"), message
    assert "\n" not in message and all(m in message for m in match), message


def _set(key: str, value):
    def change(metadata):
        *parents, last = key.split(".")
        node = metadata
        for part in parents:
            node = node[part]
        node[last] = value
    return change


def _drop(key: str):
    def change(metadata):
        *parents, last = key.split(".")
        node = metadata
        for part in parents:
            node = node[part]
        del node[last]
    return change


@pytest.mark.parametrize("kind, change, match", [
    ("teacher", _set("joint_order", ["FL_elbow_joint", *JOINTS[1:]]), ["joint_order names FL_elbow_joint"]),
    ("student", _set("joint_order", list(JOINTS[:10])), ["joint_order must be a list of 12 distinct joint names"]),
    ("teacher", _set("observation.num_obs", 700), ["observation.num_obs is 700", "end at 714"]),
    ("teacher", _drop("control_dt"), ["control_dt is missing"]),
    ("teacher", _set("control_dt", 0), ["control_dt must be a number > 0, got 0"]),
    ("teacher", _set("control_dt", 0.013), ["control_dt 0.013 s is not a whole number of 0.005 s physics steps"]),
    ("teacher", _set("kp", "30"), ["kp must be a number > 0"]),
    ("teacher", _set("observation.scandots.x_points", [0.0, 0.1]), ["observation.slices.scandots", "grid has 22"]),
    ("student", _set("depth.resize", [50, 80]), ["modules.encoder.inputs.ego is [1, 1, 58, 87]", "[1, 1, 50, 80]"]),
    ("student", _drop("depth"), ["depth is missing"]),
    ("student", _set("depth.interpolation", "nearest"), ["depth.interpolation must be 'bicubic' or 'bilinear'"]),
    ("student", _set("depth.crop.top", 60), ["depth.crop leaves no pixel"]),
    ("student", _set("task", "go2_multiview_ego"), ["task is 'go2_multiview_ego'", "trained 'go2_multiview'"]),
    ("teacher", _set("task", "go2_multiview"), ["task is 'go2_multiview'", "trained 'go2_parkour_teacher'"]),
    # counts that size an allocation: a corrupt one is refused, not a queue or a matrix out of memory
    ("teacher", _set("action_delay_steps", 10 ** 9), ["action_delay_steps must be a whole number in 0…50, "
                                                      "got 1000000000"]),
    ("student", _set("depth.resolution.width", 10 ** 8), ["depth.resolution.width must be a whole number in 1…640"]),
    ("student", _set("depth.resolution.height", 481), ["depth.resolution.height must be a whole number in 1…480"]),
    ("student", _set("depth.latency_steps", 6), ["depth.latency_steps is 6, more than the 5 steps between frames"]),
])
def test_a_broken_metadata_key_is_one_line_naming_the_file_and_the_key(exported, tmp_path, kind, change, match):
    _one_line_sim2sim_error(broken(exported, kind, tmp_path, change), *match)


def test_cameras_the_task_does_not_read_are_named(exported, tmp_path):
    """An export that says it reads the onboard camera only, in a run of the two-camera task."""
    def ego_only(metadata):
        metadata["depth"]["cameras"] = metadata["student"]["cameras"] = ["ego"]
    _one_line_sim2sim_error(broken(exported, "student", tmp_path, ego_only), "depth.cameras is ['ego']",
                            "'go2_multiview' reads ['ego', 'exo']")


def _garbage(name: str):
    return lambda folder: (folder / name).write_bytes(b"not a network " * 64)


def _truncated(name: str):
    return lambda folder: (folder / name).write_bytes((folder / name).read_bytes()[:4096])


@pytest.mark.parametrize("replace", [_garbage("student_actor.onnx"), _truncated("student_encoder.onnx")],
                         ids=["garbage", "truncated"])
def test_an_unreadable_onnx_file_is_one_line(exported, tmp_path, replace):
    path = broken(exported, "student", tmp_path, replace=replace)
    _one_line_sim2sim_error(path, "not a readable ONNX network", "InvalidProtobuf")


def test_the_teachers_network_where_the_students_belongs_is_named(exported, tmp_path):
    teacher = os.path.join(exported["teacher"], "exported", "teacher.onnx")
    path = broken(exported, "student", tmp_path,
                  replace=lambda folder: shutil.copy(teacher, folder / "student_encoder.onnx"))
    _one_line_sim2sim_error(path, "student_encoder.onnx: its inputs are ['proprio', 'history', 'scandots']",
                            "modules.encoder.inputs")


def test_metadata_that_is_not_json_is_one_line(exported, tmp_path):
    path = broken(exported, "teacher", tmp_path, replace=lambda folder: (folder / "teacher.json").write_text("{"))
    _one_line_sim2sim_error(path, "cannot read the export's metadata")


def test_a_good_export_loads_with_its_networks(exported):
    student = load_export(os.path.join(exported["student"], "exported", "student.json"), joint_names=JOINTS)
    assert student.kind == "student" and set(student.networks) == {"encoder", "actor"}
    teacher = load_export(os.path.join(exported["teacher"], "exported", "teacher.json"))
    assert teacher.kind == "teacher" and teacher.networks["policy"].input_shapes["scandots"] == [1, 132]
    with pytest.raises(ExportError, match="FR_hip_joint, which the robot has no joint of"):
        load_export(teacher.path, joint_names=[n for n in JOINTS if n != "FR_hip_joint"])


def test_deploy_refuses_an_export_the_robot_cannot_run_in_one_line(exported, tmp_path):
    """deploy.py, before any DDS traffic: a joint the Go2 does not have, the real Go2 without its foot
    contact threshold, no --speed with no config.json beside the export, a missing file: one line each."""
    from legged_gym.scripts import deploy

    bus = ["--domain", "231", "--interface", "lo"]
    wrong = broken(exported, "teacher", tmp_path, _set("joint_order", ["FL_elbow_joint", *JOINTS[1:]]))
    with pytest.raises(SystemExit) as err:
        deploy.main(["--policy", wrong, "--speed", "0.5", *bus])
    message = str(err.value.code)
    assert message.startswith(f"error: {wrong}") and "FL_elbow_joint" in message and "\n" not in message, message
    good = os.path.join(exported["teacher"], "exported", "teacher.json")
    with pytest.raises(SystemExit, match="error: the Go2's foot_force scale is not known here"):
        deploy.main(["--policy", good, "--speed", "0.5", *bus])
    alone = tmp_path / "alone" / "exported"
    shutil.copytree(os.path.dirname(good), alone)
    with pytest.raises(SystemExit, match="error: --speed is needed"):
        deploy.main(["--policy", str(alone / "teacher.json"), *bus])
    with pytest.raises(SystemExit, match="cannot read the export"):
        deploy.main(["--policy", str(tmp_path / "nope.json")])


def test_deploy_and_sim_go2_name_a_network_interface_this_machine_lacks(exported):
    """In one line each, instead of Cyclone DDS's "Non specific error" traceback."""
    from legged_gym.scripts import deploy, sim_go2

    good = os.path.join(exported["teacher"], "exported", "teacher.json")
    for main, extra in ((deploy.main, ["--robot", "sim", "--speed", "0.5"]), (sim_go2.main, [])):
        with pytest.raises(SystemExit) as err:
            main(["--policy", good, "--domain", "230", "--interface", "no_such_if0", *extra])
        message = str(err.value.code)
        assert message.startswith("error: no network interface 'no_such_if0' on this machine (it has ") and \
            "lo" in message and "\n" not in message, message


def test_sim_go2_refuses_remote_camera_flags_for_an_export_that_reads_none(exported):
    from legged_gym.scripts import sim_go2

    good = os.path.join(exported["teacher"], "exported", "teacher.json")
    with pytest.raises(SystemExit, match="^error: --rd, --sphere_radius and --cut_remote_at act on the remote camera; "
                                         "this export reads none$"):
        sim_go2.main(["--policy", good, "--domain", "230", "--rd", "off"])


@pytest.mark.parametrize("flag, value", [("--speed", "inf"), ("--speed", "nan"), ("--speed", "-0.5"),
                                         ("--contact_threshold", "-1"), ("--contact_threshold", "nan"),
                                         ("--contact_threshold", "inf")])
def test_deploy_refuses_a_speed_or_contact_threshold_that_is_not_a_positive_number(flag, value, capsys):
    from legged_gym.scripts import deploy

    with pytest.raises(SystemExit) as err:
        deploy.deploy_parser().parse_args(["--policy", "teacher.json", flag, value])
    assert err.value.code == 2 and f"argument {flag}: must be a number > 0, got {value}" in capsys.readouterr().err
