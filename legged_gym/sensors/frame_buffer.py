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
    baseline fills its buffer with copies of the first frame). A frame rendered before the reset and
    still in flight is never delivered to that world, so a new episode never sees the previous
    episode's images.

    `fresh` (N,) bool marks the worlds that received a new frame at the last `step()` (the student's
    encoder steps exactly then); each delivered frame counts as fresh once per world. `may_be_fresh`
    (host bool) is False at the steps where no world can be fresh: a consumer can skip its encoder
    then without reading `fresh` back from the GPU. `arrival_slot` (host int, None where `may_be_fresh`
    is False) is the same at the steps that deliver one frame (the step it is rendered at, for the
    worlds that had none, and `delay` steps later for the others): between them each world gets it at
    most once, so a replay can encode them together.
    `step()` returns the delivery buffer itself, updated in place (clone it to keep a copy).
    """

    def __init__(self, num_worlds: int, frame_shape, update_interval: int = 5, delay: int = 1, device="cpu",
                 dtype=torch.float32, fill_value: float = 0.0):
        if not 0 <= delay <= update_interval:
            raise ValueError(f"delay must lie in [0, update_interval = {update_interval}], got {delay}")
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
        self.may_be_fresh = False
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
        self.may_be_fresh = self._deliver_pending(step) or frame is not None
        if frame is not None:
            frame_id = self._frames_rendered
            self._frames_rendered += 1
            first = ~self.valid
            self.delivered.copy_(torch.where(first.view(self._bcast), frame, self.delivered))
            self.delivered_id.copy_(torch.where(first, frame_id, self.delivered_id))
            self.valid.fill_(True)
            self.pending.copy_(frame)
            self.pending_valid.fill_(True)
            self._release = step + self.delay
            self._deliver_pending(step)
        self.fresh = self.delivered_id != before
        self.arrival_slot = self._frames_rendered if self.may_be_fresh else None  # the latest frame rendered
        return self.delivered

    def reset(self, mask: torch.Tensor):
        m = mask.view(self._bcast)
        self.delivered.copy_(torch.where(m, torch.full_like(self.delivered, self.fill_value), self.delivered))
        self.valid.copy_(self.valid & ~mask)
        self.pending_valid.copy_(self.pending_valid & ~mask)
        self.delivered_id.copy_(torch.where(mask, torch.full_like(self.delivered_id, -1), self.delivered_id))
