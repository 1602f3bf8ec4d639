"""Sample-and-hold delivery of rendered frames at the camera rate with a fixed latency, per world.

Pure torch and independent of rendering, so the frame schedule (which steps deliver, which share a
frame) can drive the student's learning code without a simulator (tests, benchmarks/bench_dagger_update.py).
"""

import torch


class DelayedFrameBuffer:
    """Sample-and-hold with delivery delay, independent of rendering (testable with synthetic frames).

    A frame is rendered at every control step k with k % update_interval == 0 and reaches the policy
    `delay` control steps later; it is then held until the next one arrives. With update_interval 5 at
    50 Hz control and delay 1: 10 Hz frames, 20 ms visual latency, the frame of step k is seen at steps
    k+1 … k+5. `step` is the global control-step counter (all worlds render together, because one
    render launch covers every world).

    Episode start (masked `reset`): the world's buffer is emptied (`valid` False, frames read
    `fill_value`) and filled with the first frame rendered in its new episode, delivered at once (the
    baseline fills its buffer with copies of the first frame) to at most `max_first_frames` such worlds
    per frame (the lowest-numbered; None: all); the others get it `delay` steps later with every world.
    The bound lets a consumer encode the few worlds fresh at a render step in a batch of that size (the
    student's rollout pass), where one frame usually starts ~1% of the episodes but a reset of all the
    worlds at once would start every one. A frame rendered before the reset and still in flight is
    never delivered to that world, so a new episode never sees the previous episode's images.

    `fresh` (N,) bool marks the worlds that received a new frame at the last `step()` (the student's
    encoder steps exactly then); each delivered frame counts as fresh once per world. `max_fresh`
    (host int) bounds how many worlds are fresh: 0 at the steps between frames, where a consumer can
    skip its encoder without reading `fresh` back from the GPU; `max_first_frames` at a render step
    with a delay; N at a delivery. `arrival_slot` (host int, None where `max_fresh` is 0) is the same
    at the steps that deliver one frame (the step it is rendered at, for the worlds that had none, and
    `delay` steps later for the others): between them each world gets it at most once, so a replay can
    encode them together.
    `step()` returns the delivery buffer itself, updated in place (clone it to keep a copy).
    """

    def __init__(self, num_worlds: int, frame_shape, update_interval: int = 5, delay: int = 1, device="cpu",
                 dtype=torch.float32, fill_value: float = 0.0, max_first_frames: int | None = None):
        if not 0 <= delay <= update_interval:
            raise ValueError(f"delay must lie in [0, update_interval = {update_interval}], got {delay}")
        if max_first_frames is not None and max_first_frames < 1:
            raise ValueError(f"max_first_frames must be a positive count of worlds or None, got {max_first_frames}")
        self.num_worlds = num_worlds
        self.max_first_frames = num_worlds if max_first_frames is None else min(max_first_frames, num_worlds)
        self.update_interval, self.delay, self.fill_value = update_interval, delay, fill_value
        shape = (num_worlds, *frame_shape)
        self.delivered = torch.full(shape, fill_value, dtype=dtype, device=device)
        self.pending = torch.full(shape, fill_value, dtype=dtype, device=device)
        self.valid = torch.zeros(num_worlds, dtype=torch.bool, device=device)
        self.pending_valid = torch.zeros(num_worlds, dtype=torch.bool, device=device)  # in flight, this episode
        self.delivered_id = torch.full((num_worlds,), -1, dtype=torch.long, device=device)  # -1: filler
        self.fresh = torch.zeros(num_worlds, dtype=torch.bool, device=device)
        self._frames_rendered = 0  # id of the next frame (host int: all worlds render together)
        self._release = None  # control step at which `pending` is delivered
        self.max_fresh = 0
        self.arrival_slot: int | None = None
        self._bcast = (num_worlds,) + (1,) * len(frame_shape)

    def is_frame_step(self, step: int) -> bool:
        return step % self.update_interval == 0

    def _deliver_pending(self, step: int) -> bool:
        if self._release is None or step < self._release:
            return False
        take = self.pending_valid
        self.delivered.copy_(torch.where(take.view(self._bcast), self.pending, self.delivered))
        self.delivered_id.copy_(torch.where(take, self._frames_rendered - 1, self.delivered_id))
        self._release = None
        return True

    def step(self, step: int, frame: torch.Tensor | None = None) -> torch.Tensor:
        """Advance to control step `step`; `frame` (N, …) is the frame rendered at this step (frame steps only)."""
        if (frame is not None) != self.is_frame_step(step):
            raise ValueError(f"a frame is rendered exactly at the steps k % {self.update_interval} == 0 (step {step})")
        before = self.delivered_id.clone()
        delivery = self._deliver_pending(step)
        if frame is not None:
            frame_id = self._frames_rendered
            self._frames_rendered += 1
            first = ~self.valid
            if self.max_first_frames < self.num_worlds:  # the lowest-numbered max_first_frames of them
                first &= torch.cumsum(first, 0) <= self.max_first_frames
            self.delivered.copy_(torch.where(first.view(self._bcast), frame, self.delivered))
            self.delivered_id.copy_(torch.where(first, frame_id, self.delivered_id))
            self.valid.fill_(True)
            self.pending.copy_(frame)
            self.pending_valid.fill_(True)
            self._release = step + self.delay
            delivery = self._deliver_pending(step) or delivery
        self.fresh = self.delivered_id != before
        self.max_fresh = self.num_worlds if delivery else self.max_first_frames if frame is not None else 0
        self.arrival_slot = self._frames_rendered if self.max_fresh else None  # the latest frame rendered
        return self.delivered

    def reset(self, mask: torch.Tensor):
        m = mask.view(self._bcast)
        self.delivered.copy_(torch.where(m, torch.full_like(self.delivered, self.fill_value), self.delivered))
        self.valid.copy_(self.valid & ~mask)
        self.pending_valid.copy_(self.pending_valid & ~mask)
        self.delivered_id.copy_(torch.where(mask, torch.full_like(self.delivered_id, -1), self.delivered_id))
