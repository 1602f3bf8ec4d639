"""Remote-camera dropout ("RD"): a per-world two-state connection process stepped once per depth frame.

Why a process and not i.i.d. frame drops: a real drone link fails in spells (seconds), and the
student has to learn to carry on on the ego camera for that long; the flag b_t tells it when.

Time is counted in depth frames (`frame_dt`, 0.1 s at 10 Hz). A world's state at frame j is decided
once, from its state before j, so every frame belongs to exactly one spell. `spell_len` is the
number of frames of the current spell before the frame being decided.

Laws (`law`):
- "paper" (the paper's text): a connected stream drops with P_drop per frame; at the drop a minimum
  T_d ~ N(mean, std) s is drawn; the stream stays dropped while spell_len·frame_dt < T_d and then
  reconnects with P_reconnect per frame. Disconnected spells last ceil(T_d/frame_dt) + G frames,
  G ~ Geometric(P_reconnect) on {0, 1, ...}; connected spells G' ~ Geometric(P_drop) on {1, 2, ...}
  (on {0, 1, ...} for the first one of an episode, which may drop at its first frame).
- "reference" (the released code): the state toggles when U ≤ p AND the time since the last toggle
  ≥ a sample of N(mean, std) s (drawn here at each toggle and at reset), so connected spells have the
  same minimum as disconnected ones.
Modes (`mode`): "random" (the law above), "full" (never connected: P_drop = 1, P_reconnect = 0, from
the episode's start), "off" (always connected); a tuple of modes gives each equal block of worlds
its own (legged_gym/sensors/world_blocks.py: one evaluation env for all three).

Expected disconnected fractions (derived in legged_gym/sensors/README.md): paper 0.747, reference 0.5.

Episode resets (masked) put the world back to connected with a cleared timer (disconnected for
"full"); the spell cut by a reset is not counted as completed.
"""

import enum
from dataclasses import dataclass

import torch

from legged_gym.sensors.world_blocks import block_of_world, block_values


class DropoutMode(str, enum.Enum):
    """The remote-dropout modes, the one vocabulary of configs, CLIs (play --rd), evaluation and tables."""

    RANDOM = "random"  # the dropout law: what RD training and "RD (val.) ✓" use
    FULL = "full"  # never connected ("RD (val.) ✓*")
    OFF = "off"  # always connected

    @classmethod
    def parse(cls, value) -> "DropoutMode":
        """The mode named by `value` (a mode or its string); ValueError naming the choices otherwise."""
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"unknown remote-dropout mode {value!r}; choose from "
                             f"{[m.value for m in cls]}") from None


@dataclass
class RemoteDropoutCfg:
    law: str = "paper"  # "paper" | "reference"
    mode: str | tuple = DropoutMode.RANDOM  # a DropoutMode, or one per equal block of worlds
    p_drop: float = 0.1  # per frame, connected → disconnected
    p_reconnect: float = 0.1  # per frame once the minimum has elapsed, disconnected → connected
    min_duration_mean: float = 2.0  # s, T_d ~ N(mean, std)
    min_duration_std: float = 0.1  # s
    frame_dt: float = 0.1  # s per depth frame (10 Hz)
    hist_bins: int = 256  # completed-spell histogram length in frames; longer spells land in the last bin


class RemoteDropout:
    """Connection state of the remote stream of every world, with on-device logging counters.

    `connected` (N,) bool is b_t. Counters (device tensors, read them only when logging):
    `frames` / `disconnected_frames` (world-frames stepped / of them disconnected), and
    `spell_hist` (2, hist_bins): completed spells by length in frames, row 0 disconnected spells,
    row 1 connected spells (a spell is completed when the state toggles, not when the episode ends).
    """

    LAWS = ("paper", "reference")

    def __init__(self, num_worlds: int, cfg: RemoteDropoutCfg, generator: torch.Generator, device="cpu"):
        if cfg.law not in self.LAWS:
            raise ValueError(f"law must be one of {self.LAWS}, got {cfg.law!r}")
        modes = [DropoutMode.parse(m) for m in block_values(cfg.mode, num_worlds, "dropout mode")]
        self.cfg, self.gen, self.device = cfg, generator, torch.device(device)
        n = num_worlds
        self.num_worlds = n
        per_world = block_of_world(len(modes), n, self.device)
        full, off = (torch.tensor([m == mode for m in modes], device=self.device)[per_world]
                     for mode in (DropoutMode.FULL, DropoutMode.OFF))
        self._full, self._off = full, off
        self.connected = ~self._full
        self.spell_len = torch.zeros(n, dtype=torch.long, device=self.device)
        self.min_duration = torch.zeros(n, device=self.device)  # s, the current spell's minimum
        self.frames = torch.zeros((), dtype=torch.long, device=self.device)
        self.disconnected_frames = torch.zeros((), dtype=torch.long, device=self.device)
        self.spell_hist = torch.zeros(2, cfg.hist_bins, dtype=torch.long, device=self.device)
        self._rows = torch.arange(n, device=self.device)
        self._cut = None  # (worlds, after_s, episode time) of force_disconnect
        self.reset(torch.ones(n, dtype=torch.bool, device=self.device))

    def force_disconnect(self, worlds: torch.Tensor, after_s: float, episode_time_s):
        """Hold the masked worlds disconnected from `after_s` into each of their episodes on (play.py
        --drop_at), whatever the mode decides. `episode_time_s()` gives each world's time into its
        episode (s). Through the process's state, not by editing images, so the policy gets exactly
        what a real link loss gives: exo zeros and b_t = 0, through the same latency. The hold is
        applied after every decision (which the process takes from the last state, and would
        reconnect: "off" at the next frame, "random" after its minimum spell); the logging counters
        keep the decisions of the mode itself."""
        self._cut = (worlds.to(self.device, torch.bool), after_s, episode_time_s)

    def set_mode(self, mode):
        """Every world in `mode` from now on (the web viewer's switch, live): "full" disconnects it and
        "off" connects it at once, "random" takes the law on from its current state. In place, so a
        captured env step reads the new mode; the logging counters keep the mode's own decisions."""
        mode = DropoutMode.parse(mode)
        self._full.fill_(mode == DropoutMode.FULL)
        self._off.fill_(mode == DropoutMode.OFF)
        self.connected = ~self._full & (self._off | self.connected)
        self.cfg.mode = mode

    def _sample_min_duration(self) -> torch.Tensor:
        c = self.cfg
        t = c.min_duration_mean + c.min_duration_std * torch.randn(
            self.num_worlds, generator=self.gen, device=self.device
        )
        return t.clamp(min=0.0)

    def reset(self, mask: torch.Tensor):
        """New episode for the masked worlds: connected (disconnected in "full" mode), timer cleared."""
        self.connected = torch.where(mask, ~self._full, self.connected)
        self.spell_len = torch.where(mask, torch.zeros_like(self.spell_len), self.spell_len)
        self.min_duration = torch.where(mask, self._sample_min_duration(), self.min_duration)

    def step(self) -> torch.Tensor:
        """Decide every world's state for the new depth frame; returns b_t, (N,) bool (True = available)."""
        c = self.cfg
        u = torch.rand(self.num_worlds, generator=self.gen, device=self.device)
        elapsed_ok = self.spell_len.float() * c.frame_dt >= self.min_duration
        if c.law == "paper":
            drop = self.connected & (u < c.p_drop)
            reconnect = ~self.connected & elapsed_ok & (u < c.p_reconnect)
            toggle = drop | reconnect
        else:  # reference: the same minimum for both states
            p = torch.where(self.connected, torch.full_like(u, c.p_drop), torch.full_like(u, c.p_reconnect))
            toggle = elapsed_ok & (u <= p)
        # "full" never toggles; "off" only back to connected (reachable only if someone forced the state)
        toggle = torch.where(self._full, False, torch.where(self._off, ~self.connected, toggle))

        # Completed spells: the spell of the old state ends with `spell_len` frames.
        bins = self.spell_len.clamp(max=c.hist_bins - 1)
        self.spell_hist.index_put_((self.connected.long(), bins), toggle.long(), accumulate=True)

        self.connected = self.connected ^ toggle
        self.spell_len = torch.where(toggle, torch.ones_like(self.spell_len), self.spell_len + 1)
        self.min_duration = torch.where(toggle, self._sample_min_duration(), self.min_duration)
        self.frames += self.num_worlds
        self.disconnected_frames += (~self.connected).sum()
        if self._cut is not None:
            worlds, after_s, episode_time_s = self._cut
            self.connected = self.connected & ~(worlds & (episode_time_s() >= after_s - 1e-6))  # 10 × 0.02 s ≠ 0.2
        return self.connected

    @staticmethod
    def apply(images: torch.Tensor, available: torch.Tensor, stream: int = 1):
        """Zero the dropped stream: images (N, S, H, W), available (N,) bool → (images', b_t (N, 1) float)."""
        streams = torch.arange(images.shape[1], device=images.device)
        dropped = (streams == stream).unsqueeze(0) & ~available.unsqueeze(1)  # (N, S)
        out = torch.where(dropped[:, :, None, None], torch.zeros((), dtype=images.dtype, device=images.device), images)
        return out, available.to(images.dtype).unsqueeze(1)

    # ---- logging -----------------------------------------------------------------------------
    def disconnected_fraction(self) -> torch.Tensor:
        return self.disconnected_frames.float() / self.frames.clamp(min=1).float()

    def mean_completed_spell_s(self, connected: bool = False) -> torch.Tensor:
        """Average duration of the completed disconnected (or connected) spells, in seconds (ADT)."""
        h = self.spell_hist[int(connected)].float()
        lengths = torch.arange(h.shape[0], device=h.device, dtype=torch.float32)
        return (h * lengths).sum() / h.sum().clamp(min=1.0) * self.cfg.frame_dt

    def dropouts_per_world_minute(self) -> torch.Tensor:
        """Completed disconnections per world and minute of camera time (a rate, unlike their count)."""
        world_minutes = self.frames.clamp(min=1).float() * self.cfg.frame_dt / 60.0
        return self.spell_hist[0].sum().float() / world_minutes

    def log_dict(self) -> dict:
        """Statistics since the process started (all worlds): logged each iteration beside the episodes'."""
        return {
            "remote_disconnected_fraction": self.disconnected_fraction(),
            "remote_mean_dropout_s": self.mean_completed_spell_s(False),
            "remote_dropouts_per_world_min": self.dropouts_per_world_minute(),
        }
