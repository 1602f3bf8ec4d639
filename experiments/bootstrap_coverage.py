"""Coverage of the evaluation's 95% intervals on synthetic evaluations with a known success rate.

Each trial draws an evaluation of TILES tiles × EPISODES episodes whose success rate is p plus a
per-tile effect N(0, tile_sd), and asks whether the TSR interval holds 100·p. Two schemes: the
cluster bootstrap the tables use (`legged_gym.eval.metrics.bootstrap_intervals`: tiles drawn with
replacement, each with all of its episodes) and a two-stage one (the episodes of each drawn tile
drawn again), which counts the episodes' spread twice. Prints a line per setting and writes
results/experiments/bootstrap_coverage.json.

    python experiments/bootstrap_coverage.py
"""

import argparse
import json
import os
import sys

import numpy as np

from legged_gym.eval import metrics
from legged_gym.eval.episodes import EpisodeSet

RESULTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results", "experiments")


def synthetic(rng, tiles: int, episodes: int, p: float, tile_sd: float) -> EpisodeSet:
    rate = np.clip(p + rng.normal(0.0, tile_sd, tiles), 0.0, 1.0)
    tile = np.repeat(np.arange(tiles), episodes)
    n, zeros = tile.size, np.zeros(tile.size)
    return EpisodeSet(reward_sum=zeros, failed=rng.random(n) >= rate[tile], goal_index=np.zeros(n, int),
                      terrain_type=np.zeros(n, int), length_steps=np.ones(n, int), time_since_change=zeros,
                      tile=tile, edge_contacts=np.zeros(n, int), edge_contacts_sq=np.zeros(n, int), spell_sum=zeros,
                      spell_sq=zeros, spell_count=np.zeros(n, int), spell_duration=zeros[:0], num_unfinished=0, dt=0.02)


def two_stage_interval(ep: EpisodeSet, resamples: int, rng) -> list:
    """TSR interval when the episodes of every drawn tile are drawn again with replacement."""
    success = 100.0 * ~ep.failed
    tiles = np.unique(ep.tile)
    drawn = rng.multinomial(len(tiles), np.full(len(tiles), 1.0 / len(tiles)), size=resamples)
    weights = np.zeros((resamples, ep.num_episodes))
    for t, tile in enumerate(tiles):
        members = np.flatnonzero(ep.tile == tile)
        draws = drawn[:, t] * len(members)
        picks = members[rng.integers(0, len(members), draws.sum())]
        np.add.at(weights, (np.repeat(np.arange(resamples), draws), picks), 1.0)
    values = weights @ success / weights.sum(axis=1)
    return [float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=300)
    p.add_argument("--resamples", type=int, default=500)
    p.add_argument("--tiles", type=int, default=25)
    p.add_argument("--episodes", type=int, default=10, help="per tile")
    p.add_argument("--p", type=float, default=0.7, help="true success rate")
    p.add_argument("--out", default=os.path.join(RESULTS, "bootstrap_coverage.json"))
    args = p.parse_args(argv)
    rows = []
    for tile_sd in (0.0, 0.15):
        rng = np.random.default_rng(0)
        hits = {"cluster": 0, "two_stage": 0}
        for trial in range(args.trials):
            ep = synthetic(rng, args.tiles, args.episodes, args.p, tile_sd)
            intervals = {"cluster": metrics.bootstrap_intervals(ep, args.resamples, seed=trial)["TSR"],
                         "two_stage": two_stage_interval(ep, args.resamples, rng)}
            for scheme, (low, high) in intervals.items():
                hits[scheme] += low <= 100.0 * args.p <= high
        row = {"tile_sd": tile_sd, **{f"coverage_{k}": v / args.trials for k, v in hits.items()}}
        rows.append(row)
        print(f"[coverage] tile effect sd {tile_sd:.2f}: cluster {row['coverage_cluster']:.3f}, "
              f"two-stage {row['coverage_two_stage']:.3f} (nominal 0.95, {args.trials} trials)")
    with open(args.out, "w") as f:
        settings = {k: v for k, v in vars(args).items() if k != "out"}
        json.dump({"benchmark": "bootstrap_coverage", "device": "cpu", "nominal": 0.95, **settings, "rows": rows,
                   "command": "python experiments/bootstrap_coverage.py"}, f, indent=1)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
