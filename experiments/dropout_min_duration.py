"""The released toggle law's minimum spell drawn once per spell (ours) or afresh at every frame (its code).

The released evaluate.py (Remy-Rahem-UdeS/multiview-parkour, scripts/evaluate.py line 72) toggles a
world's remote stream at a depth frame where U ≤ p and a *fresh* N(mean, std) draw ≤ the time since
the last toggle; our "reference" law (legged_gym/sensors/dropout.py) draws the minimum T_d once per
spell. Both give a spell of k frames the hazard p·P(T ≤ 0.1·k) at its k-th frame, per frame for the
released code and mixed over one T for ours, so the spell lengths differ only in the window where
the normal's CDF moves. Prints the exact mean spell length of both (a spell is a stretch of one
state; both states follow the same law, so half the time is disconnected under both), and our law's
empirical mean from RemoteDropout itself; writes results/experiments/dropout_min_duration.json.

    python experiments/dropout_min_duration.py
"""

import argparse
import json
import math
import os
import sys

import torch

from legged_gym.sensors.dropout import RemoteDropout, RemoteDropoutCfg

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "experiments")
HORIZON = 4000  # frames: the survival past it is below 1e-150 at p = 0.1


def normal_cdf(x: float, mean: float, std: float) -> float:
    return 0.5 * (1.0 + math.erf((x - mean) / (std * math.sqrt(2.0))))


def mean_frames(hazard) -> float:
    """E[L] of a spell whose k-th frame (k = 1, 2, …) toggles with probability hazard(k)."""
    alive, mean = 1.0, 0.0
    for k in range(1, HORIZON):
        h = hazard(k)
        mean += k * alive * h
        alive *= 1.0 - h
    return mean


def per_spell_mean_frames(p: float, mean: float, std: float, frame_dt: float) -> float:
    """Ours: T ~ N(mean, std), drawn at the toggle; the first frame that may toggle is m = the first k ≥ 1
    with k·frame_dt ≥ T, so E[m] = 1 + Σ_k≥1 P(T > k·frame_dt); from there Geometric(p) frames on {0, 1, …}."""
    first = 1.0 + sum(1.0 - normal_cdf(k * frame_dt, mean, std) for k in range(1, HORIZON))
    return first + (1.0 - p) / p


def simulated_mean_frames(p: float, mean: float, std: float, worlds: int, frames: int, seed: int) -> float:
    """Our RemoteDropout under law "reference": the mean length of its completed spells, both states."""
    cfg = RemoteDropoutCfg(law="reference", mode="random", p_drop=p, p_reconnect=p, min_duration_mean=mean,
                           min_duration_std=std)
    process = RemoteDropout(worlds, cfg, torch.Generator().manual_seed(seed))
    for _ in range(frames):
        process.step()
    hist = process.spell_hist.sum(dim=0).double()
    return float((hist * torch.arange(hist.numel(), dtype=torch.float64)).sum() / hist.sum())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--p", type=float, default=0.1, help="toggle probability per frame")
    p.add_argument("--mean", type=float, default=2.0, help="s, the minimum spell's mean (the README's commands)")
    p.add_argument("--std", type=float, default=0.1, help="s, its std (the README's commands)")
    p.add_argument("--frame_dt", type=float, default=0.1, help="s per depth frame")
    p.add_argument("--worlds", type=int, default=4096)
    p.add_argument("--frames", type=int, default=3000)
    p.add_argument("--out", default=os.path.join(RESULTS, "dropout_min_duration.json"))
    args = p.parse_args(argv)
    released = mean_frames(lambda k: args.p * normal_cdf(k * args.frame_dt, args.mean, args.std))
    ours = per_spell_mean_frames(args.p, args.mean, args.std, args.frame_dt)
    simulated = simulated_mean_frames(args.p, args.mean, args.std, args.worlds, args.frames, seed=0)
    row = {"released_per_frame_s": released * args.frame_dt, "ours_per_spell_s": ours * args.frame_dt,
           "ours_simulated_s": simulated * args.frame_dt}
    print(f"[dropout] mean spell: released (T drawn per frame) {row['released_per_frame_s']:.3f} s, ours (per "
          f"spell) {row['ours_per_spell_s']:.3f} s exact, {row['ours_simulated_s']:.3f} s in RemoteDropout "
          f"({args.worlds} worlds × {args.frames} frames)")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        settings = {k: v for k, v in vars(args).items() if k != "out"}
        json.dump({"benchmark": "dropout_min_duration", "device": "cpu", **settings, **row,
                   "command": "python experiments/dropout_min_duration.py"}, f, indent=1)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
