"""Stop training at an iteration boundary on SIGTERM or SIGINT, so that the last iteration is saved.

Preemptible machines, batch schedulers and `timeout` end a run with SIGTERM; without this, all since the
last `save_interval` checkpoint is lost. The signal handler only records the signal. The runner's
logger, which rsl-rl calls once per iteration after the update, raises `TrainingStopped` there, so the
weights, optimiser state and iteration count are those of one finished iteration; train.py then writes
that iteration's checkpoint.
"""

from __future__ import annotations

import contextlib
import signal


class TrainingStopped(Exception):
    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name} at an iteration boundary")
        self.signum = signum


class StopRequest:
    """The signal received (None until one arrives); `check()` raises TrainingStopped once it has."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def check(self) -> None:
        if self.signum is not None:
            raise TrainingStopped(self.signum)

    @contextlib.contextmanager
    def installed(self, signals=(signal.SIGTERM, signal.SIGINT)):
        """Record these signals instead of their default action while the block runs."""
        previous = {sig: signal.signal(sig, self._record) for sig in signals}
        try:
            yield self
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def _record(self, signum, frame) -> None:
        self.signum = signum
