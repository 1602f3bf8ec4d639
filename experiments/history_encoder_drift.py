"""How far distillation moved each student's copies of its teacher's parts: the relative change
‖θ_student − θ_teacher‖ / ‖θ_teacher‖ (Frobenius, over all tensors of a part) of the ROA history
encoder φ and of the head, for the shipped students. φ is what infers the body draws (mass, CoM,
motor strength) from proprioception; a large change says the DAgger loss rewrote it.

    python experiments/history_encoder_drift.py --out results/onboard_ablation/history_encoder_drift.json
"""

import argparse
import json
import math
import os
import shlex
import sys

from legged_gym.runs.checkpoints import saved_run
from legged_gym.utils.checkpoints import read_checkpoint, resolve_model

TEACHER = "pretrained/go2_parkour_teacher"
STUDENTS = ("go2_multiview_ego", "go2_multiview_exo", "go2_multiview_nord", "go2_multiview")
# the student's state-dict prefix of each part → the teacher actor's
PARTS = {"history_encoder": ("actor_input.history_encoder.", "history_encoder."), "head": ("mlp.", "mlp.")}


def relative_change(student: dict, teacher: dict, prefix: str, teacher_prefix: str) -> float:
    num = den = 0.0
    for key, value in student.items():
        if key.startswith(prefix):
            reference = teacher[teacher_prefix + key[len(prefix):]].double()
            num += float(((value.double() - reference) ** 2).sum())
            den += float((reference ** 2).sum())
    return math.sqrt(num / den)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="JSON file to write")
    args = p.parse_args(argv)
    teacher = read_checkpoint(resolve_model(TEACHER))["actor_state_dict"]
    command = shlex.join(["python", "experiments/history_encoder_drift.py", *(argv or sys.argv[1:])])
    result = {"teacher": TEACHER, "command": command, "students": {}}
    for name in STUDENTS:
        path = resolve_model(os.path.join("pretrained", name))
        student = read_checkpoint(path)["student_state_dict"]
        trained = saved_run(path)  # a run saved before a key names the value it ran with
        result["students"][name] = {
            part: relative_change(student, teacher, *prefixes) for part, prefixes in PARTS.items()}
        result["students"][name]["trained_with"] = {  # what decides the drift: φ frozen or not, and the laws
            "freeze_history_encoder": trained["train_cfg"]["student"]["freeze_history_encoder"],
            "training_laws": trained["env_cfg"]["env"].get("training_laws", "paper")}
        print(f"{name:24s} " + "  ".join(f"{part} {result['students'][name][part]:.3f}" for part in PARTS))
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
