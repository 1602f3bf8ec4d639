"""An exported policy on the same tiles in both simulators: the training one (play.py: MuJoCo Warp, env k
on tile k of the 5 × 5 evaluation set of --seed, no randomisation or pushes) and sim2sim (C MuJoCo through
the deploy runtime, episode k on tile k; past 25, the tiles again with other reset noise). Each env's first
episode, side by side; prints a table and writes JSON.

    python experiments/sim2sim_compare.py --terrains gap step --difficulty 1.0 --envs 32 --out teacher.json
    python experiments/sim2sim_compare.py --run pretrained/go2_multiview --envs 32 --out student.json

The commands differ: play.py's envs draw their speed from training's range (and redraw it every 6 s),
sim2sim commands the middle of that range. The reset noise has the same law, other draws; so have a
student's camera perturbations and remote dropout (both at the run's training settings).
"""

import argparse
import json
import os
import tempfile

from legged_gym.scripts import play, sim2sim
from legged_gym.utils import checkpoints

STEPS = 1000  # 20 s: the episode length; an episode still running then is a time-out


def training_sim(task: str, run: str, terrain: str, difficulty: float, envs: int, seed: int,
                 control_dt: float) -> list[dict]:
    """Each env's first episode in play.py (env k on tile k)."""
    with tempfile.TemporaryDirectory() as tmp:
        result = play.main(["--task", task, "--load_run", run, "--terrain", terrain,
                            "--difficulty", str(difficulty), "--num_envs", str(envs), "--steps", str(STEPS),
                            "--seed", str(seed), "--device", "cpu", "--headless", "--no_export",
                            "--video", os.path.join(tmp, "play.mp4")])
    first = {}
    for ep in result.episodes:  # finished episodes in the order they ended, then the running ones
        first.setdefault(ep.env, ep)
    return [{"outcome": "time-out" if first[k].outcome == "running" else first[k].outcome,
             "goals": first[k].goals, "seconds": round(first[k].steps * control_dt, 2)} for k in range(envs)]


def in_sim2sim(terrain: str, difficulty: float, envs: int, seed: int, export: str) -> list[dict]:
    results = sim2sim.main(["--policy", export, "--terrain", terrain, "--difficulty", str(difficulty),
                            "--episodes", str(envs), "--course", "eval", "--seed", str(seed)])
    return [{"outcome": r.outcome, "goals": r.goals, "seconds": r.seconds} for r in results]


def summary(episodes: list[dict]) -> dict:
    return {"episodes": len(episodes), "all_goals": sum(e["outcome"] == "all goals" for e in episodes),
            "fell": sum(e["outcome"] == "fell" for e in episodes),
            "mean_goals": round(sum(e["goals"] for e in episodes) / len(episodes), 2)}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--terrains", nargs="+", default=["hurdle", "step", "gap", "parkour"])
    p.add_argument("--difficulty", type=float, default=1.0)
    p.add_argument("--envs", type=int, default=25, help="episodes per terrain: env k on tile k % 25")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--run", default="pretrained/go2_parkour_teacher", help="a run folder with its export")
    p.add_argument("--export", help="written by play.py (default: <run>/exported/<teacher|student>.json)")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    task = checkpoints.run_config(args.run)["task"]
    exports = (os.path.join(args.run, "exported", f"{kind}.json") for kind in ("teacher", "student"))
    found = [path for path in exports if os.path.isfile(path)]
    if not (args.export or found):
        raise SystemExit(f"error: no export in {args.run}/exported: export it with play.py first")
    export = args.export or found[0]
    with open(export) as f:
        control_dt = float(json.load(f)["control_dt"])
    rows = {}
    for terrain in args.terrains:
        train = training_sim(task, args.run, terrain, args.difficulty, args.envs, args.seed, control_dt)
        deploy = in_sim2sim(terrain, args.difficulty, args.envs, args.seed, export)
        rows[terrain] = {"training_sim": summary(train), "sim2sim": summary(deploy),
                         "same_outcome": sum(a["outcome"] == b["outcome"] for a, b in zip(train, deploy)),
                         "tiles": [{"tile": k, "training_sim": a, "sim2sim": b}
                                   for k, (a, b) in enumerate(zip(train, deploy))]}
    print(f"| terrain, difficulty {args.difficulty:g} | training sim: every waypoint / fell | "
          "sim2sim: every waypoint / fell | same outcome |")
    for terrain, r in rows.items():
        a, b = r["training_sim"], r["sim2sim"]
        print(f"| {terrain} | {a['all_goals']} / {a['fell']} of {a['episodes']} | "
              f"{b['all_goals']} / {b['fell']} of {b['episodes']} | {r['same_outcome']} |")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        command = (f"python experiments/sim2sim_compare.py --run {args.run} --terrains {' '.join(args.terrains)} "
                   f"--difficulty {args.difficulty:g} --envs {args.envs} --seed {args.seed} --out {args.out}")
        json.dump({"command": command, "task": task, "steps": STEPS, "rows": rows}, f, indent=1)
    print(f"[compare] {args.out}")


if __name__ == "__main__":
    main()
