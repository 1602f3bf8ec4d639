"""Export the deployable student as TorchScript and ONNX, with JSON metadata.

Three modules, each as ``<stem>.pt`` and ``<stem>.onnx`` in one folder, plus ``<name>.json``:
  * ``<name>``          one step with a new frame:
                        (proprio (1,50), history (1,500), ego (1,1,58,87), exo (1,1,58,87), b_t (1,1),
                        h (1,1,512)) → (action (1,12), h');
  * ``<name>_encoder``  10 Hz, on each new frame: (ego, exo, proprio, b_t, h) → (z (1,32), Δψ̂ (1,2), h');
  * ``<name>_actor``    50 Hz, with the latest (z, Δψ̂): (proprio, history, z, Δψ̂) → action.
Images are normalised depth in [−0.5, 0.5] (a dropped remote stream is zeros, b_t = 0); history is the
last 10 proprio frames, oldest first, Δψ zeroed; h starts at zeros and is reset to zeros on a new
episode. The action is the mean action before action scale and clip. Inputs a variant does not use
(exo for cameras="ego", ego for "exo", b_t without the remote flag) are accepted and not read.
"""

from __future__ import annotations

import json
from pathlib import Path

from rsl_rl_ext.export import export_module
from rsl_rl_ext.modules.student import MultiViewStudent
from rsl_rl_ext.modules.student_export import ExportedStudent, ExportedStudentActor, ExportedStudentEncoder


def export_student(
    student: MultiViewStudent, out_dir: str | Path, metadata: dict, name: str = "student"
) -> dict[str, Path]:
    """Export the three modules; returns paths under ``policy``/``encoder``/``actor`` (``*_onnx``) and ``metadata``.

    ``metadata`` (joint order, gains, action scale, clip, camera settings, ...) must be JSON-serialisable;
    the keys ``modules`` (exported files and I/O shapes) and ``student`` (its cameras and remote flag)
    are filled in here.
    """
    if {"modules", "student"} & metadata.keys():
        raise ValueError("metadata keys 'modules' and 'student' are reserved for the export")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    modules = {
        "policy": (ExportedStudent(student), name),
        "encoder": (ExportedStudentEncoder(student), f"{name}_encoder"),
        "actor": (ExportedStudentActor(student), f"{name}_actor"),
    }
    entries = {key: export_module(module, out_dir, stem) for key, (module, stem) in modules.items()}
    info = {"cameras": list(student.cameras), "use_remote_flag": student.use_remote_flag}
    paths = {"metadata": out_dir / f"{name}.json"}
    paths["metadata"].write_text(json.dumps({**metadata, "student": info, "modules": entries}, indent=2))
    for key, entry in entries.items():
        paths[key] = out_dir / entry["jit"]
        paths[f"{key}_onnx"] = out_dir / entry["onnx"]
    return paths
