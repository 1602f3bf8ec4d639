"""An export as the deploy runtime loads it: its metadata checked key by key, its ONNX networks against it.

play.py writes `<run>/exported/<teacher|student>.json` with the networks beside it (rsl_rl_ext/export*.py).
`load_export(path)` reads them as a program on the robot would, and refuses what the runtime would
otherwise misread or crash on: every metadata key the runtime uses present, of its type and in its
range, and consistent with the others (the observation layout, the cameras, the image size); the
joint names known to the robot; each ONNX file readable, with the inputs and outputs of its role in the
metadata's shapes. Each failure is one ExportError line naming the file and the key. NumPy and
onnxruntime only.
"""

import json
import math
import os
from dataclasses import dataclass

from legged_gym.deploy.networks import ExportError, OnnxModule
from legged_gym.deploy.observations import NUM_JOINTS, PROPRIO_TERMS

CAMERAS = ("ego", "exo")


def _real(v) -> bool:
    """A finite JSON number, bool excepted. The runtime keeps its own (terrain.config has the same test):
    it imports nothing of the training stack (tests/test_deploy.py)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _whole(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# (what a value must be, the test) by kind of value
POSITIVE = ("a number > 0", lambda v: _real(v) and v > 0)
NON_NEGATIVE = ("a number ≥ 0", lambda v: _real(v) and v >= 0)
REAL = ("a finite number", _real)
COUNT = ("a whole number ≥ 0", lambda v: _whole(v) and v >= 0)
POSITIVE_COUNT = ("a whole number ≥ 1", lambda v: _whole(v) and v >= 1)
TEXT = ("a non-empty string", lambda v: isinstance(v, str) and bool(v))
FLAG = ("true or false", lambda v: isinstance(v, bool))
REALS = ("a non-empty list of finite numbers", lambda v: isinstance(v, list) and bool(v) and all(map(_real, v)))
SPAN = ("[start, stop] with 0 ≤ start ≤ stop", lambda v: isinstance(v, list) and len(v) == 2
        and all(map(_whole, v)) and 0 <= v[0] <= v[1])
SIZE = ("[rows, columns], whole numbers ≥ 1", lambda v: isinstance(v, list) and len(v) == 2
        and all(_whole(x) and x >= 1 for x in v))
CLIP_RANGE = ("[d_min, d_max] with 0 ≤ d_min < d_max", lambda v: isinstance(v, list) and len(v) == 2
              and all(map(_real, v)) and 0 <= v[0] < v[1])
SHAPES = ("a mapping of names to shapes (lists of whole numbers)", lambda v: isinstance(v, dict) and bool(v)
          and all(isinstance(s, list) and all(map(_whole, s)) for s in v.values()))
JOINT_NAMES = (f"a list of {NUM_JOINTS} distinct joint names", lambda v: isinstance(v, list) and len(v) == NUM_JOINTS
               and all(isinstance(n, str) for n in v) and len(set(v)) == NUM_JOINTS)
JOINT_VALUES = (f"a list of {NUM_JOINTS} finite numbers", lambda v: isinstance(v, list) and len(v) == NUM_JOINTS
                and all(map(_real, v)))
TERMS = ("a list of [name, size ≥ 1] pairs", lambda v: isinstance(v, list) and bool(v) and all(
    isinstance(t, list) and len(t) == 2 and isinstance(t[0], str) and _whole(t[1]) and t[1] >= 1 for t in v))
CAMERA_LIST = (f"a non-empty list of distinct cameras of {list(CAMERAS)}", lambda v: isinstance(v, list) and bool(v)
               and all(c in CAMERAS for c in v) and len(set(v)) == len(v))
INTERPOLATION = ("'bicubic' or 'bilinear'", lambda v: v in ("bicubic", "bilinear"))


def _count_in(low: int, high: int) -> tuple:
    """A whole number in low…high: a count that sizes what the runtime allocates, bounded so that a corrupt
    value is refused here instead of running the runtime out of memory."""
    return (f"a whole number in {low}…{high}", lambda v: _whole(v) and low <= v <= high)


# Training delays an action by 0 or 1 control step (LeggedRobot keeps two actions); 50 steps, a second of the
# 50 Hz control, is more than any policy walks with, so a larger delay is a corrupt file. It sizes ActionMapper's
# queue.
ACTION_DELAY = _count_in(0, 50)
# sim2sim renders the depth frames in MuJoCo's default offscreen buffer, 640 × 480 (the Go2 model sets no larger;
# training's frames are 106 × 60). The frame's size sizes the renderer and DepthProcessor's resize matrices.
IMAGE_WIDTH, IMAGE_HEIGHT = _count_in(1, 640), _count_in(1, 480)

# The keys the runtime and sim2sim read, by kind of export.
COMMON_KEYS = {
    "task": TEXT, "checkpoint": TEXT, "joint_order": JOINT_NAMES, "default_joint_angles": JOINT_VALUES,
    "kp": POSITIVE, "kd": NON_NEGATIVE, "action_scale": POSITIVE, "action_clip": POSITIVE,
    "action_delay_steps": ACTION_DELAY, "control_dt": POSITIVE,
    "observation.num_obs": POSITIVE_COUNT, "observation.slices.proprio": SPAN, "observation.slices.history": SPAN,
    "observation.proprio_terms": TERMS, "observation.history_len": POSITIVE_COUNT,
    "observation.history_zeroed": SPAN, "observation.scales.ang_vel": REAL, "observation.scales.dof_vel": REAL,
    "observation.scales.clip_observations": POSITIVE,
}
TEACHER_KEYS = {
    "observation.slices.scandots": SPAN, "observation.scandots.x_points": REALS,
    "observation.scandots.y_points": REALS, "observation.scandots.height_offset_m": REAL,
    "observation.scandots.clip": POSITIVE, "inputs": SHAPES, "outputs": SHAPES,
}
STUDENT_KEYS = {
    "depth.cameras": CAMERA_LIST, "depth.resolution.width": IMAGE_WIDTH, "depth.resolution.height": IMAGE_HEIGHT,
    "depth.clip_m": CLIP_RANGE, "depth.crop.top": COUNT, "depth.crop.bottom": COUNT, "depth.crop.left": COUNT,
    "depth.crop.right": COUNT, "depth.resize": SIZE, "depth.interpolation": INTERPOLATION,
    "depth.update_interval_steps": POSITIVE_COUNT, "depth.latency_steps": COUNT, "depth.remote_flag_input": FLAG,
    "student.cameras": CAMERA_LIST, "student.use_remote_flag": FLAG,
    **{f"modules.{m}.{k}": v for m in ("encoder", "actor") for k, v in (("onnx", TEXT), ("inputs", SHAPES),
                                                                       ("outputs", SHAPES))},
}
# Where a network input's or output's expected shape comes from, for the error that names it.
SHAPE_ORIGIN = {"proprio": "observation.proprio_terms", "history": "observation.history_len × proprio",
                "scandots": "observation.scandots", "actions": "joint_order", "ego": "depth.resize",
                "exo": "depth.resize", "remote_flag": "b_t (one value)", "yaw": "the heading pair",
                "depth_latent": "modules.encoder.outputs.depth_latent", "hidden": "modules.encoder.outputs.hidden_out"}


@dataclass
class Export:
    """A checked export: `kind` "teacher" or "student"; `networks` its ONNX networks by role ("policy" for
    the teacher, "encoder" and "actor" for the student)."""

    path: str
    metadata: dict
    kind: str
    networks: dict


def load_export(path: str, joint_names=None) -> Export:
    """The export whose metadata is `path`, checked (module docstring); `joint_names`: the robot's joints,
    which the export's joint_order must name (unchecked if None)."""
    try:
        with open(path) as f:
            metadata = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ExportError(f"{path}: cannot read the export's metadata ({err})") from err
    if not isinstance(metadata, dict) or "joint_order" not in metadata or "observation" not in metadata:
        raise ExportError(f"{path} is not an export's metadata (play.py writes <run>/exported/<name>.json)")
    check = MetadataCheck(path, metadata)
    kind = "student" if "modules" in metadata or "depth" in metadata or "student" in metadata else "teacher"
    if kind == "student" and "depth" not in metadata:
        raise ExportError(f"{path}: depth is missing, the camera settings of a student export (it has modules): "
                          "export it again with play.py")
    check.keys({**COMMON_KEYS, **(STUDENT_KEYS if kind == "student" else TEACHER_KEYS)})
    if joint_names is not None:
        unknown = [n for n in metadata["joint_order"] if n not in joint_names]
        if unknown:
            raise ExportError(f"{path}: joint_order names {', '.join(unknown)}, which the robot has no joint of "
                              f"(its joints: {', '.join(joint_names)})")
    num_proprio = check.observation(kind)
    folder = os.path.dirname(path)
    if kind == "teacher":
        expected = check.teacher_signature(num_proprio)
        networks = {"policy": check.network(os.path.splitext(path)[0] + ".onnx", "", expected)}
    else:
        check.cameras()
        networks = {role: check.network(os.path.join(folder, metadata["modules"][role]["onnx"]), f"modules.{role}.",
                                        signature)
                    for role, signature in check.student_signatures(num_proprio).items()}
    return Export(path, metadata, kind, networks)


def _names(shapes: dict, side: str):
    """What must match of a network's inputs (fed by name: the set) or outputs (read in order: the list)."""
    return set(shapes) if side == "inputs" else list(shapes)


class MetadataCheck:
    """The checks of one export's metadata, each failure an ExportError naming the file and the key."""

    def __init__(self, path: str, metadata: dict):
        self.path, self.metadata = path, metadata

    def fail(self, key: str, problem: str):
        raise ExportError(f"{self.path}: {key} {problem}")

    def get(self, key: str):
        value = self.metadata
        for part in key.split("."):
            if not isinstance(value, dict) or part not in value:
                self.fail(key, "is missing")
            value = value[part]
        return value

    def keys(self, spec: dict):
        for key, (what, ok) in spec.items():
            value = self.get(key)
            if not ok(value):
                self.fail(key, f"must be {what}, got {json.dumps(value)[:80]}")

    def observation(self, kind: str) -> int:
        """The observation layout's consistency; returns the proprio size."""
        obs = self.metadata["observation"]
        terms, slices = obs["proprio_terms"], obs["slices"]
        unknown = [name for name, _ in terms if name not in PROPRIO_TERMS]
        if unknown:
            self.fail("observation.proprio_terms", f"names terms this runtime does not build: {unknown}")
        num_proprio = sum(size for _, size in terms)
        start, stop = slices["proprio"]
        if stop - start != num_proprio:
            self.fail("observation.slices.proprio", f"spans {stop - start} entries, the proprio_terms add up "
                                                    f"to {num_proprio}")
        start, stop = slices["history"]
        if stop - start != obs["history_len"] * num_proprio:
            self.fail("observation.slices.history", f"spans {stop - start} entries, history_len × proprio "
                                                    f"is {obs['history_len'] * num_proprio}")
        if obs["history_zeroed"][1] > num_proprio:
            self.fail("observation.history_zeroed", f"reaches past the {num_proprio} proprio entries")
        end = max(s[1] for s in slices.values() if isinstance(s, list) and len(s) == 2)
        if obs["num_obs"] != end:
            self.fail("observation.num_obs", f"is {obs['num_obs']}, the observation's slices end at {end}")
        if kind == "teacher":
            scan, (start, stop) = obs["scandots"], slices["scandots"]
            if stop - start != len(scan["x_points"]) * len(scan["y_points"]):
                self.fail("observation.slices.scandots", f"spans {stop - start} entries, the scandot grid has "
                                                         f"{len(scan['x_points']) * len(scan['y_points'])} points")
        return num_proprio

    def cameras(self):
        """The student's depth section against its networks' view of it."""
        depth, student = self.metadata["depth"], self.metadata["student"]
        if depth["cameras"] != student["cameras"]:
            self.fail("depth.cameras", f"{depth['cameras']} differs from student.cameras {student['cameras']}")
        if depth["remote_flag_input"] != student["use_remote_flag"]:
            self.fail("depth.remote_flag_input", "differs from student.use_remote_flag")
        if depth["latency_steps"] > depth["update_interval_steps"]:  # sensors/frame_buffer.py: one frame in flight
            self.fail("depth.latency_steps", f"is {depth['latency_steps']}, more than the "
                                             f"{depth['update_interval_steps']} steps between frames "
                                             "(depth.update_interval_steps): a frame must arrive before the next")
        res, crop = depth["resolution"], depth["crop"]
        if crop["top"] + crop["bottom"] >= res["height"] or crop["left"] + crop["right"] >= res["width"]:
            self.fail("depth.crop", f"leaves no pixel of the {res['width']}×{res['height']} image")

    def teacher_signature(self, num_proprio: int) -> dict:
        obs = self.metadata["observation"]
        scan = len(obs["scandots"]["x_points"]) * len(obs["scandots"]["y_points"])
        return {"inputs": {"proprio": [1, num_proprio], "history": [1, obs["history_len"] * num_proprio],
                           "scandots": [1, scan]},
                "outputs": {"actions": [1, NUM_JOINTS]}}

    def student_signatures(self, num_proprio: int) -> dict:
        """Each student network's inputs and outputs: their names, and the shapes the metadata fixes
        (None: the network's own size, e.g. the GRU state, as long as the two networks agree)."""
        obs, depth, modules = self.metadata["observation"], self.metadata["depth"], self.metadata["modules"]
        image = [1, 1, *depth["resize"]]
        encoder = modules["encoder"]
        latent, hidden = (encoder["outputs"].get(k) for k in ("depth_latent", "hidden_out"))
        return {
            "encoder": {"inputs": {"ego": image, "exo": image, "proprio": [1, num_proprio], "remote_flag": [1, 1],
                                   "hidden": hidden},
                        "outputs": {"depth_latent": None, "yaw": [1, 2], "hidden_out": None}},
            "actor": {"inputs": {"proprio": [1, num_proprio], "history": [1, obs["history_len"] * num_proprio],
                                 "depth_latent": latent, "yaw": [1, 2]},
                      "outputs": {"actions": [1, NUM_JOINTS]}},
        }

    def network(self, onnx_path: str, prefix: str, expected: dict) -> OnnxModule:
        """The ONNX network of one role: the metadata's record of its inputs and outputs (under `prefix`)
        against `expected`, then the file's own against the record."""
        for side in ("inputs", "outputs"):
            key, recorded, wanted = f"{prefix}{side}", self.get(f"{prefix}{side}"), expected[side]
            if _names(recorded, side) != _names(wanted, side):
                self.fail(key, f"names {list(recorded)}, this policy's network takes {list(wanted)}")
            for name, shape in wanted.items():
                if shape is not None and recorded[name] != shape:
                    self.fail(f"{key}.{name}", f"is {recorded[name]}, {SHAPE_ORIGIN[name]} makes it {shape}")
        module = OnnxModule(onnx_path)
        for side, found in (("inputs", module.input_shapes), ("outputs", module.output_shapes)):
            recorded = self.get(f"{prefix}{side}")
            if _names(found, side) != _names(recorded, side):
                raise ExportError(f"{onnx_path}: its {side} are {list(found)}, {self.path} ({prefix}{side}) "
                                  f"names {list(recorded)}: not this export's network")
            for name, shape in found.items():
                if len(shape) != len(recorded[name]) or any(
                        isinstance(d, int) and d != r for d, r in zip(shape, recorded[name])):
                    raise ExportError(f"{onnx_path}: {side[:-1]} {name} is {shape}, {self.path} "
                                      f"({prefix}{side}.{name}) records {recorded[name]}")
        return module
