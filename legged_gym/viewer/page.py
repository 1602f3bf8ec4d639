"""The page's controls and read-outs (viser's GUI panel, shared by every open page).

viser runs the controls' callbacks on its own threads, so they only record what was asked, under a
lock, and wake the loop; the loop applies it between env steps in its own thread (`take`), and the
env is only ever touched by that one thread.
"""

import threading

import numpy as np

from legged_gym.sensors.dropout import DropoutMode
from legged_gym.utils.video import panel_column

DEPTH_ROWS = 116  # each depth image at twice the policy's 58 rows
MAX_RS = 1.0  # m, the R_s slider's range (the paper trains and tests 0 … 0.5 m)


class ControlPanel:
    """Pause / resume, single step, reset, the followed world, remote dropout and R_s (student tasks
    with the exo camera); the status line and the depth images as the policy receives them.

    `image_shape` (H, W) is the policy's depth images' (a dropped one is shown black at that shape), or
    None for a policy without cameras; `dropout_mode` and `sphere_radius` the env's settings at the
    start, or None without an exo camera.
    """

    def __init__(self, server, num_worlds: int, image_shape=None, dropout_mode=None, sphere_radius=None,
                 paused: bool = False):
        gui = server.gui
        gui.configure_theme(show_share_button=False)  # viser's share link is a public tunnel: localhost only here
        self.image_shape = image_shape
        self._lock, self._wake = threading.Lock(), threading.Event()
        self._requests, self._pending_steps = {}, 0
        self.paused = paused
        self.pause = gui.add_button("Resume" if paused else "Pause")
        self.step = gui.add_button("Step", disabled=not paused)
        self.reset = gui.add_button("Reset")
        self.world = gui.add_number("World", initial_value=0, min=0, max=num_worlds - 1, step=1,
                                    disabled=num_worlds == 1)
        self.follow = gui.add_checkbox("Follow the robot", initial_value=True)
        self.pause.on_click(lambda _: self._toggle_pause())
        self.step.on_click(lambda _: self._ask_step())
        self.reset.on_click(lambda _: self._ask("reset", True))
        self.world.on_update(lambda _: self._ask("world", int(self.world.value)))
        if dropout_mode is not None:
            self.dropout = gui.add_dropdown("Remote dropout", [m.value for m in DropoutMode],
                                            initial_value=DropoutMode.parse(dropout_mode).value)
            self.rs = gui.add_slider("R_s (m)", min=0.0, max=max(MAX_RS, sphere_radius), step=0.01,
                                     initial_value=sphere_radius)
            self.dropout.on_update(lambda _: self._ask("dropout", self.dropout.value))
            self.rs.on_update(lambda _: self._ask("rs", float(self.rs.value)))
        self.status = gui.add_markdown("")
        self.depth = []
        if image_shape is not None:
            with gui.add_folder("Depth, as the policy receives it"):
                blank = np.zeros((DEPTH_ROWS, DEPTH_ROWS, 3), np.uint8)
                self.depth = [gui.add_image(blank, label=name, format="png") for name in ("ego", "exo")]
        self._shown = [None] * len(self.depth)

    def _toggle_pause(self):
        """Also a request, so the loop redraws the status with the new state: a click landing after
        the loop's last frame was drawn would otherwise leave "N steps/s" on a paused page."""
        with self._lock:
            self.paused = not self.paused
            self.pause.label = "Resume" if self.paused else "Pause"
            self.step.disabled = not self.paused
            self._requests["paused"] = self.paused
        self._wake.set()

    def _ask_step(self):
        with self._lock:
            self._pending_steps += 1
        self._wake.set()

    def _ask(self, what: str, value):
        with self._lock:
            self._requests[what] = value
        self._wake.set()

    def take(self) -> tuple[dict, bool]:
        """(what was asked since the last call: {"paused", "reset", "world", "dropout", "rs": value}, whether to
        make one single step). One step per call, so each click of Step is exactly one control step."""
        with self._lock:
            requests, self._requests = self._requests, {}
            step = self._pending_steps > 0
            self._pending_steps -= step
        return requests, step

    def wait(self, timeout: float):
        """Sleep until a control is used or `timeout` s have passed."""
        self._wake.wait(timeout)
        self._wake.clear()

    def show(self, status: str, depth_slots=()):
        """The status text (markdown) and the depth images (slots of `video.depth_slots`), each image
        sent only when it changed (a new frame arrives at 10 Hz, the loop runs at 50)."""
        self.status.content = status
        for k, (handle, (image, label, color)) in enumerate(zip(self.depth, depth_slots)):
            image = panel_column([(np.zeros(self.image_shape) if image is None else image, label, color)], DEPTH_ROWS)
            if self._shown[k] is None or not np.array_equal(image, self._shown[k]):
                handle.image, self._shown[k] = image, image
