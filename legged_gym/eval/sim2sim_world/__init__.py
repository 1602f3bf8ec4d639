"""The sim-to-sim world: a policy's course in plain MuJoCo (the C engine), what a robot would measure on
it, the controllers that run an export there through the deploy runtime, and one episode.

`Course`: one tile of terrain/'s boxes with the Go2, the export's joint order and PD gains, the
physics options a `Probe` changes. `TeacherController` feeds the scandot teacher's ONNX network;
`StudentController` renders the student's two cameras (`CameraRig`: mujoco.Renderer's OpenGL depth,
driven by the training's own vision pipeline of legged_gym/sensors/) and runs its encoder and actor
in `StudentRuntime`. `run_episode` steps one episode as training does (decimation, waypoints, falls).
Used by legged_gym/scripts/sim2sim.py and experiments/sim2sim_compare.py.

Modules: `probes` (what a robustness run changes), `course`, `camera_rig`, `controllers`, `episode`
(one episode, the completed run config) and `frames` (video and strip).
"""

from legged_gym.eval.sim2sim_world.camera_rig import CameraRig
from legged_gym.eval.sim2sim_world.controllers import StudentController, TeacherController
from legged_gym.eval.sim2sim_world.course import Course, tile_set
from legged_gym.eval.sim2sim_world.episode import (EpisodeResult, Progress, complete, control_decimation, reset_course,
                                                   run_episode)
from legged_gym.eval.sim2sim_world.frames import Frames
from legged_gym.eval.sim2sim_world.probes import NOISE_SCALES, Probe, VisionProbe, noisy

__all__ = ["NOISE_SCALES", "CameraRig", "Course", "EpisodeResult", "Frames", "Probe", "Progress", "StudentController",
           "TeacherController", "VisionProbe", "complete", "control_decimation", "noisy", "reset_course", "run_episode",
           "tile_set"]
