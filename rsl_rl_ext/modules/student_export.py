"""The student's export modules: CPU, eval-mode copies of its networks with named inputs and outputs, which
TorchScript scripts and ONNX traces (rsl_rl_ext/export_student.py writes them; legged_gym/deploy runs them)."""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import torch
import torch.nn as nn

if TYPE_CHECKING:
    from rsl_rl_ext.modules.student import MultiViewStudent


class _ExportModule(nn.Module):
    """CPU, eval-mode export wrapper: names its inputs/outputs and makes zero dummy inputs."""

    input_names: list[str]
    output_names: list[str]

    def __init__(self, student: MultiViewStudent) -> None:
        super().__init__()
        if student.head_velocity != "estimated":
            raise ValueError(f"a student whose head reads the {student.head_velocity} base velocity cannot be "
                             "deployed: a robot has only the estimator's")
        self.input_shapes = [student.export_shapes()[n] for n in self.input_names]

    def get_dummy_inputs(self) -> tuple[torch.Tensor, ...]:
        return tuple(torch.zeros(shape) for shape in self.input_shapes)


class ExportedStudentEncoder(_ExportModule):
    """10 Hz: (ego, exo, proprio, b_t, h) → (z, Δψ̂, h'). Run it on every new frame."""

    input_names = ["ego", "exo", "proprio", "remote_flag", "hidden"]
    output_names = ["depth_latent", "yaw", "hidden_out"]

    def __init__(self, student: MultiViewStudent) -> None:
        super().__init__(student)
        self.encoder = copy.deepcopy(student.depth_encoder).cpu()
        self.eval()

    def forward(self, ego, exo, proprio, remote_flag, hidden) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        return self.encoder(ego, exo, proprio, remote_flag, hidden)


class ExportedStudentActor(_ExportModule):
    """50 Hz: (proprio, history, z, Δψ̂) → action, with the latest frame's z and Δψ̂."""

    input_names = ["proprio", "history", "depth_latent", "yaw"]
    output_names = ["actions"]

    def __init__(self, student: MultiViewStudent) -> None:
        super().__init__(student)
        self.actor_input = copy.deepcopy(student.actor_input).cpu()
        self.mlp = copy.deepcopy(student.mlp).cpu()
        self.eval()

    def forward(self, proprio, history, depth_latent, yaw) -> torch.Tensor:
        return self.mlp(self.actor_input(proprio, history, depth_latent, yaw))


class ExportedStudent(_ExportModule):
    """One step with a new frame: (proprio, history, ego, exo, b_t, h) → (action, h')."""

    input_names = ["proprio", "history", "ego", "exo", "remote_flag", "hidden"]
    output_names = ["actions", "hidden_out"]

    def __init__(self, student: MultiViewStudent) -> None:
        super().__init__(student)
        self.encoder = ExportedStudentEncoder(student)
        self.actor = ExportedStudentActor(student)
        self.eval()

    def forward(self, proprio, history, ego, exo, remote_flag, hidden) -> tuple[torch.Tensor, torch.Tensor]:
        depth_latent, yaw, hidden = self.encoder(ego, exo, proprio, remote_flag, hidden)
        return self.actor(proprio, history, depth_latent, yaw), hidden
