"""Export the deployable teacher: (proprio, history, scandots) → actions, no privileged input.

Writes ``<name>.pt`` (TorchScript), ``<name>.onnx`` and ``<name>.json`` (caller metadata plus the I/O
shapes) into one folder. Deployment feeds proprio (1, 50), history (1, 500, oldest frame first, Δψ
zeroed) and scandots (1, 132) and gets the mean action (1, 12), before action scale and clip.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from rsl_rl_ext.modules.teacher import ParkourTeacher


def export_teacher(
    actor: ParkourTeacher, out_dir: str | Path, metadata: dict, name: str = "teacher"
) -> dict[str, Path]:
    """Export ``actor.act_deploy``; returns the paths under keys ``jit``, ``onnx``, ``metadata``.

    ``metadata`` (joint order, gains, action scale, clip, obs layout, ...) must be JSON-serialisable
    and may not use the keys ``inputs``/``outputs``, which this function fills in.
    """
    if {"inputs", "outputs"} & metadata.keys():
        raise ValueError("metadata keys 'inputs' and 'outputs' are reserved for the exported I/O shapes")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"jit": out_dir / f"{name}.pt", "onnx": out_dir / f"{name}.onnx", "metadata": out_dir / f"{name}.json"}

    policy = actor.as_jit()
    dummy = policy.get_dummy_inputs()
    torch.jit.script(policy).save(str(paths["jit"]))
    torch.onnx.export(
        policy,
        dummy,
        str(paths["onnx"]),
        input_names=policy.input_names,
        output_names=policy.output_names,
        opset_version=18,
        external_data=False,  # one self-contained .onnx file
    )
    with torch.no_grad():
        action_dim = policy(*dummy).shape[-1]
    io = {
        "inputs": {n: list(x.shape) for n, x in zip(policy.input_names, dummy)},
        "outputs": {policy.output_names[0]: [1, action_dim]},
    }
    paths["metadata"].write_text(json.dumps({**metadata, **io}, indent=2))
    return paths
