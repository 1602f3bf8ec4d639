"""One sim-to-sim episode, stepped as training steps it: decimation, waypoints, falls; and the run config
completed as the training env would build it."""

from dataclasses import dataclass

import mujoco
import numpy as np

from legged_gym import runs
from legged_gym.deploy import ActionMapper, Command, Observer, euler_xyz, heading_error
from legged_gym.envs.base.legged_robot import FALL_ANGLE, FALL_HEIGHT
from legged_gym.eval.sim2sim_world.course import Course
from legged_gym.eval.sim2sim_world.probes import Probe, noisy
from legged_gym.utils.checkpoints import run_config
from legged_gym.utils.config import class_to_dict

@dataclass
class EpisodeResult:
    steps: int
    goals: int
    seconds: float
    outcome: str  # fell | all goals | time-out

def control_decimation(control_dt: float, timestep: float) -> int:
    """Physics steps per control step; ValueError unless control_dt is a whole number (≥ 1) of them."""
    if not timestep > 0:
        raise ValueError(f"the physics step must be > 0 s, got {timestep:g}")
    steps = round(control_dt / timestep)
    if steps < 1 or abs(steps * timestep - control_dt) > 1e-9:
        raise ValueError(f"control_dt {control_dt:g} s is not a whole number of {timestep:g} s physics steps")
    return steps


class Progress:
    """Waypoints and falls, as training counts them: a waypoint is reached once the base has stayed
    within next_goal_threshold of it for more than reach_goal_delay; a fall is a roll or pitch past
    FALL_ANGLE or the base below FALL_HEIGHT."""

    def __init__(self, course: Course, run: dict, control_dt: float):
        env = run["env_cfg"]["env"]
        self.course, self.num_goals, self.threshold = course, int(env["num_goals"]), float(env["next_goal_threshold"])
        self.delay_steps = int(round(float(env["reach_goal_delay"]) / control_dt))
        self.goal, self.timer = 0, 0

    def command(self, speed: float, heading: bool) -> Command:
        """The command of this step: the speed, and with `heading` the errors to the next two waypoints."""
        if not heading:
            return Command(speed)  # the student predicts the heading from depth
        d, last = self.course.data, self.num_goals - 1
        base, (_, _, yaw) = d.qpos[0:2], euler_xyz(d.qpos[3:7])
        cur, nxt = self.course.goals[min(self.goal, last)], self.course.goals[min(self.goal + 1, last)]
        return Command(speed=speed, delta_yaw=heading_error(cur[:2], base, yaw),
                       delta_next_yaw=heading_error(nxt[:2], base, yaw))

    def update(self) -> str | None:
        """After a control step: "fell", "all goals" or None (the episode goes on)."""
        d, goal = self.course.data, self.course.goals[min(self.goal, self.num_goals - 1)]
        inside = np.linalg.norm(goal[:2] - d.qpos[0:2]) < self.threshold
        self.timer = self.timer + 1 if inside and self.goal < self.num_goals else 0
        if self.timer > self.delay_steps:
            self.goal, self.timer = self.goal + 1, 0
        roll, pitch, _ = euler_xyz(d.qpos[3:7])
        if abs(roll) > FALL_ANGLE or abs(pitch) > FALL_ANGLE or d.qpos[2] < FALL_HEIGHT:
            return "fell"
        return "all goals" if self.goal >= self.num_goals else None


def reset_course(course: Course, metadata: dict, run: dict, rng: np.random.Generator):
    """The episode's start: training's joint noise, U(−n, n) rad about the default pose, at its base height."""
    init = run["env_cfg"]["init_state"]
    noise = float(init["joint_noise"])
    course.reset(np.asarray(metadata["default_joint_angles"]) + rng.uniform(-noise, noise, 12),
                 float(init["base_height"]))


def run_episode(course: Course, controller, observer: Observer, mapper: ActionMapper, metadata: dict,
                run: dict, speed: float, seconds: float, seed: int, on_step=None,
                probe: Probe | None = None) -> EpisodeResult:
    """One episode from reset_course; `controller` (TeacherController or StudentController) turns each
    observation into an action. `seed` draws the reset noise and sensor noise (NumPy) and the cameras'
    perturbations and dropout (torch)."""
    rng = np.random.default_rng(seed)
    probe = probe or Probe()
    control_dt = float(metadata["control_dt"])
    decimation = control_decimation(control_dt, course.model.opt.timestep)
    reset_course(course, metadata, run, rng)
    observer.reset(), mapper.reset()
    controller.reset(course, seed)
    progress, d = Progress(course, run, control_dt), course.data
    pending = [d.ctrl.copy() for _ in range(probe.action_latency)]  # targets on their way to the motors
    max_steps = int(round(seconds / control_dt))
    for step in range(max_steps):
        command = progress.command(speed, controller.heading)
        obs = observer.observe(noisy(course.robot_state(), probe.obs_noise, rng), command)
        action = controller.act(course, obs, step)
        pending.append(mapper.targets(action))
        d.ctrl[:] = pending.pop(0)
        observer.record_action(mapper.clipped(action))
        for _ in range(decimation):
            mujoco.mj_step(course.model, d)
        if on_step is not None:
            on_step(step)
        outcome = progress.update()
        if outcome is not None:
            return EpisodeResult(step + 1, progress.goal, (step + 1) * control_dt, outcome)
    return EpisodeResult(max_steps, progress.goal, max_steps * control_dt, "time-out")


def complete(run_dir: str) -> dict:
    """The run's config.json with every section: the task's registered configs under the run's saved
    values (runs.compose; a run saved before a section existed gets its defaults), as the training env
    would build it."""
    env_cfg, train_cfg, provenance = runs.compose(runs.RunSpec(checkpoint=run_dir))
    return {**run_config(run_dir), "task": provenance["task"], "env_cfg": class_to_dict(env_cfg),
            "train_cfg": class_to_dict(train_cfg)}
