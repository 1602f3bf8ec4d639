"""Export the deployable teacher: (proprio, history, scandots) → actions, no privileged input.

Writes ``<name>.pt`` (TorchScript), ``<name>.onnx`` and ``<name>.json`` (caller metadata plus the I/O
shapes) into one folder. Deployment feeds proprio (1, 50), history (1, 500, oldest frame first, Δψ
zeroed) and scandots (1, 132) and gets the mean action (1, 12), before action scale and clip.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
import torch.nn as nn

from rsl_rl_ext.modules.teacher import ParkourTeacher


def export_module(module: nn.Module, out_dir: Path, stem: str) -> dict:
    """Script and ONNX-export a module with ``input_names``, ``output_names`` and ``get_dummy_inputs()``.

    Returns its metadata entry: file names and the batch-1 shapes of its inputs and outputs.
    """
    dummy = module.get_dummy_inputs()
    torch.jit.script(module).save(str(out_dir / f"{stem}.pt"))
    torch.onnx.export(
        module,
        dummy,
        str(out_dir / f"{stem}.onnx"),
        input_names=module.input_names,
        output_names=module.output_names,
        opset_version=18,
        external_data=False,  # one self-contained .onnx file
    )
    with torch.no_grad():
        outputs = module(*dummy)
    outputs = outputs if isinstance(outputs, tuple) else (outputs,)
    return {
        "jit": f"{stem}.pt",
        "onnx": f"{stem}.onnx",
        "inputs": {n: list(x.shape) for n, x in zip(module.input_names, dummy)},
        "outputs": {n: list(y.shape) for n, y in zip(module.output_names, outputs)},
    }


def export_teacher(
    actor: ParkourTeacher, out_dir: str | Path, metadata: dict, name: str = "teacher"
) -> dict[str, Path]:
    """Export ``actor.act_inference``; returns the paths under keys ``jit``, ``onnx``, ``metadata``.

    ``metadata`` (joint order, gains, action scale, clip, obs layout, ...) must be JSON-serialisable
    and may not use the keys ``inputs``/``outputs``, which this function fills in.
    """
    if {"inputs", "outputs"} & metadata.keys():
        raise ValueError("metadata keys 'inputs' and 'outputs' are reserved for the exported I/O shapes")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    entry = export_module(actor.as_jit(), out_dir, name)
    paths = {"jit": out_dir / entry["jit"], "onnx": out_dir / entry["onnx"], "metadata": out_dir / f"{name}.json"}
    io = {"inputs": entry["inputs"], "outputs": entry["outputs"]}
    paths["metadata"].write_text(json.dumps({**metadata, **io}, indent=2))
    return paths
