"""Stop training at the next control step on SIGTERM or SIGINT, keeping the last complete iteration.

Preemptible machines, batch schedulers and `timeout` end a run with SIGTERM, a person with Ctrl-C. The
signal handler only records the signal (and tells the person so); the runner's logger, which rsl-rl
calls at every control step of the rollout and once per iteration after the update, raises
`TrainingStopped` at its next call. The rollout in progress is dropped: the weights, optimiser state
and iteration count are those of the last iteration that finished (`TrainingStopped.iteration`,
None if none did since the start), which train.py then makes sure is saved. A second signal ends the
process at once: the first one put back the default action.
"""

from __future__ import annotations

import contextlib
import os
import signal


class TrainingStopped(Exception):
    def __init__(self, signum: int, iteration: int | None):
        done = "no iteration finished" if iteration is None else f"the last complete iteration is {iteration}"
        super().__init__(f"stopped by {signal.Signals(signum).name}: {done}")
        self.signum, self.iteration = signum, iteration


class StopRequest:
    """The signal received (None until one arrives); `check(iteration)` raises TrainingStopped once it has."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def check(self, iteration: int | None) -> None:
        """`iteration`: the last complete one, None if none finished since the start."""
        if self.signum is not None:
            raise TrainingStopped(self.signum, iteration)

    @contextlib.contextmanager
    def installed(self, signals=(signal.SIGTERM, signal.SIGINT)):
        """Record the first of these signals instead of its default action while the block runs."""
        self._signals = signals
        previous = {sig: signal.signal(sig, self._record) for sig in signals}
        try:
            yield self
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def _record(self, signum, frame) -> None:
        self.signum = signum
        for sig in self._signals:  # the next one ends the process, wherever it is
            signal.signal(sig, signal.SIG_DFL)
        name = signal.Signals(signum).name
        os.write(2, f"[train] {name}: stopping at the next control step; the last complete iteration is kept "
                    f"(send it again to quit at once)\n".encode())
