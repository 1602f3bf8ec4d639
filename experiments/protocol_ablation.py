"""Which difference between the paper and the reference evaluation protocols moves a model's score?

Evaluates one checkpoint under the paper protocol, under the paper protocol with one group of the
reference protocol's settings swapped in (the terrain layout: 10 × 20 tiles of six types by column,
envs by column; the randomisation: pushes that set the velocity every 6 s, mass and CoM off, the rest
drawn once per env, the contacts' friction averaged with the terrain's; the camera laws: the exo pose
held for the run, the released angle, dropout and sphere laws; the friction, the pushes or the mass
and CoM draws alone), under the reference protocol, and under the reference protocol with the drawn
friction as the contact's (the protocol as defined before `friction_law`), and under the reference protocol
with the frames delivered 20 ms or 100 ms after their render (the paper's latency and the released code's,
whichever the model trained with), in one RD mode, each `--runs` times on the same tiles.
Prints a line per variant and writes ablation.json and ablation.md to --out.

    python experiments/protocol_ablation.py pretrained/go2_multiview --rd full --device cpu \
        --num_envs 48 --out results/protocol_ablation_cpu
"""

import argparse
import dataclasses
import json
import os
import shlex
import sys

from legged_gym.eval import protocols
from legged_gym.eval.runner import Rollouts, device_card, evaluate
from legged_gym.runs import Condition, Evaluation
from legged_gym.sensors.dropout import DropoutMode
from legged_gym.utils import cli

PAPER, REFERENCE = protocols.get_protocol("paper"), protocols.get_protocol("reference")
GROUPS = {  # variant → (what it swaps in, the reference's fields it takes)
    "terrain": ("10 × 20 tiles of six types by column, envs by column",
                ("grid", "proportions", "types_by_column", "env_assignment")),
    "randomisation": ("pushes that set the velocity every 6 s, mass and CoM randomisation off, the rest drawn once "
                      "per env", ("randomization",)),
    "camera_laws": ("the exo pose held for the run, the released angle, dropout and sphere laws",
                    ("exo_angle_law", "exo_resample", "dropout_law", "sphere_law")),
}


def with_randomization(protocol: protocols.Protocol, name: str, fields) -> protocols.Protocol:
    """`protocol` with these fields of its randomisation taken from the reference protocol's."""
    taken = {f: getattr(REFERENCE.randomization, f) for f in fields}
    return dataclasses.replace(protocol, name=name, randomization=dataclasses.replace(protocol.randomization, **taken))


def with_friction_law(protocol: protocols.Protocol, law: str, name: str) -> protocols.Protocol:
    return dataclasses.replace(protocol, name=name,
                               randomization=dataclasses.replace(protocol.randomization, friction_law=law))


VARIANTS = {
    "paper": ("nothing", PAPER),
    **{name: (swapped, dataclasses.replace(PAPER, name=f"paper+{name}", **{f: getattr(REFERENCE, f) for f in fields}))
       for name, (swapped, fields) in GROUPS.items()},
    "friction": ("the contacts' friction averaged with the terrain's 1.0, as the released simulator's",
                 with_friction_law(PAPER, "average", "paper+friction")),
    "pushes": ("pushes that set the velocity every 6 s (the randomisation's pushes alone)",
               with_randomization(PAPER, "paper+pushes", ("push_interval_s", "push_mode"))),
    "body_draws": ("mass and CoM randomisation off (the randomisation's body draws alone)",
                   with_randomization(PAPER, "paper+body_draws", ("randomize_base_mass", "randomize_base_com"))),
    "reference": ("all of the reference protocol (also its env count)", REFERENCE),
    "reference_contact": ("the reference protocol with the drawn friction as the contact's",
                          with_friction_law(REFERENCE, "contact", "reference+contact_friction")),
    **{f"reference_latency_{steps * 20}ms": (
        f"the reference protocol with each depth frame delivered {steps * 20} ms after its render ({source}), "
        "whatever the model trained with",
        dataclasses.replace(REFERENCE, name=f"reference+latency_{steps * 20}ms", depth_latency_steps=steps))
       for steps, source in ((1, "the paper's latency"), (5, "the released code's"))},
}
METRICS = ("AER", "TSR", "TSR_goal", "MXD", "MEV")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoint", help="run folder or model_N.pt")
    p.add_argument("--rd", choices=[m.value for m in DropoutMode], default="off", help="RD mode of every variant")
    p.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    p.add_argument("--device", type=cli._device, default="cpu", help="cpu or cuda[:N]")
    p.add_argument("--num_envs", type=cli._positive_int, help="parallel runs (default: each protocol's)")
    p.add_argument("--steps", type=cli._positive_int, default=1500)
    p.add_argument("--runs", type=cli._positive_int, default=1, help="runs per variant on the same tiles")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    results = {}
    for name in args.variants:
        swapped, protocol = VARIANTS[name]
        summary = evaluate(args.checkpoint, Evaluation(protocol, (Condition(args.rd),), args.num_envs),
                           Rollouts(args.steps, args.device, runs=args.runs, label=name))[0]
        overall = summary["overall"]
        results[name] = {"swapped_in": swapped, "num_episodes": overall["num_episodes"],
                         **{m: overall[m] for m in METRICS},
                         "TSR_per_terrain": {t: b["TSR"]["mean"] for t, b in summary["per_terrain"].items()},
                         "TSR_per_friction": summary["per_friction"], "TSR_per_difficulty": summary["per_difficulty"]}
        spread = f" ± {overall['TSR']['run_sd']:.1f} (run SD)" if "run_sd" in overall["TSR"] else ""
        print(f"[ablation] {name:17s} TSR {overall['TSR']['mean']:5.1f}{spread} %  MXD {overall['MXD']['mean']:.2f}  "
              f"over {overall['num_episodes']} episodes  ({swapped})", flush=True)
    header = {"card": device_card(args.device), "checkpoint": args.checkpoint, "rd": args.rd,
              "num_envs": args.num_envs, "steps": args.steps, "runs": args.runs,
              "command": shlex.join(["python", "experiments/protocol_ablation.py", *(argv or sys.argv[1:])])}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "ablation.json"), "w") as f:
        json.dump({"header": header, "variants": results}, f, indent=1)
    lines = [f"# Protocol ablation: {args.checkpoint}, RD {args.rd}", "",
             *(f"- {k}: {v}" for k, v in header.items()), "",
             "| variant | swapped into the paper protocol | episodes | TSR (%) | TSR run SD | MXD |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {n} | {r['swapped_in']} | {r['num_episodes']} | {r['TSR']['mean']:.1f} | "
              f"{r['TSR'].get('run_sd', float('nan')):.1f} | {r['MXD']['mean']:.2f} |" for n, r in results.items()]
    with open(os.path.join(args.out, "ablation.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"[ablation] {args.out}/ablation.json, ablation.md")


if __name__ == "__main__":
    main()
