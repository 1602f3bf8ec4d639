"""The student's recurrent multi-view depth encoder: one CNN backbone per camera, the fusion MLP, the GRU
and its (z, Δψ̂) readout (the formulas are in rsl_rl_ext/modules/student.py's docstring)."""

import torch
import torch.nn as nn
from rsl_rl.modules import MLP
from rsl_rl.utils import resolve_nn_activation

from rsl_rl_ext.modules.obs_layout import ObsLayout

YAW_SCALE = 1.5  # Δψ̂ = 1.5 · tanh(·), as EP


def baseline_backbone(image_shape: tuple[int, int, int], latent_dim: int, activation: str) -> nn.Sequential:
    """EP's ``DepthOnlyFCBackbone58x87``: for (1, 58, 87) images

    Conv(1→32, k5) 32×54×83 → MaxPool 2 → 32×27×41 → ELU → Conv(32→64, k3) 64×25×39 → ELU
    → flatten 62,400 → Linear 128 → ELU → Linear latent_dim → ELU       (8.0 M parameters)
    """
    convs = nn.Sequential(
        nn.Conv2d(image_shape[0], 32, kernel_size=5),
        nn.MaxPool2d(2),
        resolve_nn_activation(activation),
        nn.Conv2d(32, 64, kernel_size=3),
        resolve_nn_activation(activation),
        nn.Flatten(),
    )
    return nn.Sequential(*convs, *MLP(_flat_dim(convs, image_shape), latent_dim, [128], activation, activation))


def compact_backbone(image_shape: tuple[int, int, int], latent_dim: int, activation: str) -> nn.Sequential:
    """Strided CNN with the baseline's output: for (1, 58, 87) images

    Conv(1→16, k5, s2, p2) 16×29×44 → Conv(16→32, k3, s2, p1) 32×15×22 → Conv(32→32, k3, s2, p1) 32×8×11
    → Conv(32→32, k3, s2, p1) 32×4×6 → flatten 768 → Linear latent_dim → ELU, ELU after every conv
    (48,160 parameters; keeps the whole checkpoint with Adam state under 16 MB).
    """
    layers = []
    channels = [image_shape[0], 16, 32, 32, 32]
    for i, (c_in, c_out) in enumerate(zip(channels[:-1], channels[1:])):
        kernel = 5 if i == 0 else 3
        layers += [nn.Conv2d(c_in, c_out, kernel, stride=2, padding=kernel // 2), resolve_nn_activation(activation)]
    convs = nn.Sequential(*layers, nn.Flatten())
    head = nn.Sequential(nn.Linear(_flat_dim(convs, image_shape), latent_dim), resolve_nn_activation(activation))
    return nn.Sequential(*convs, *head)


def pooled_backbone(image_shape: tuple[int, int, int], latent_dim: int, activation: str) -> nn.Sequential:
    """The baseline's unstrided first layer and max-pooling, one more conv stage, a small flatten: for
    (1, 58, 87) images

    Conv(1→32, k5) 32×54×83 → MaxPool 2 → ELU → Conv(32→64, k3) 64×25×39 → MaxPool 2 → ELU
    → Conv(64→64, k3) 64×10×17 → MaxPool 2 → ELU → flatten 2,560 → Linear 128 → ELU → Linear latent_dim → ELU
    (388,192 parameters: the baseline's receptive field and pooling at 1/20 of its size; its
    62,400-wide flatten holds 99.8% of the baseline's weights).
    """
    act = resolve_nn_activation
    convs = nn.Sequential(
        nn.Conv2d(image_shape[0], 32, kernel_size=5), nn.MaxPool2d(2), act(activation),
        nn.Conv2d(32, 64, kernel_size=3), nn.MaxPool2d(2), act(activation),
        nn.Conv2d(64, 64, kernel_size=3), nn.MaxPool2d(2), act(activation),
        nn.Flatten(),
    )
    return nn.Sequential(*convs, *MLP(_flat_dim(convs, image_shape), latent_dim, [128], activation, activation))


BACKBONES = {"compact": compact_backbone, "pooled": pooled_backbone, "baseline": baseline_backbone}


def _flat_dim(convs: nn.Module, image_shape: tuple[int, int, int]) -> int:
    with torch.no_grad():
        return convs(torch.zeros(1, *image_shape)).shape[-1]


class MultiViewDepthEncoder(nn.Module):
    """One step of the recurrent multi-view encoder (formulas in the module docstring).

    ``forward(ego, exo, proprio, remote_flag, hidden) → (z, Δψ̂, h')`` is also the exported 10 Hz
    encoder; an image of a camera this encoder does not use, and b_t when ``use_remote_flag`` is off,
    are not read.
    """

    def __init__(
        self,
        cameras: tuple[str, ...],
        use_remote_flag: bool,
        backbone: str,
        image_shape: tuple[int, int, int],
        layout: ObsLayout,
        latent_dim: int,
        activation: str,
        fusion_dim: int = 128,
        gru_dim: int = 512,
    ) -> None:
        super().__init__()
        self.backbones = nn.ModuleDict({c: BACKBONES[backbone](image_shape, latent_dim, activation) for c in cameras})
        self.use_remote_flag = use_remote_flag
        self.yaw_start, self.yaw_stop = layout.yaw_slice
        self.latent_dim = latent_dim
        self.yaw_scale = YAW_SCALE
        fusion_in = latent_dim * len(cameras) + layout.n_proprio + int(use_remote_flag)
        self.fusion = MLP(fusion_in, latent_dim, [fusion_dim], activation)
        self.gru = nn.GRU(latent_dim, gru_dim)
        self.output = nn.Sequential(nn.Linear(gru_dim, latent_dim + 2), nn.Tanh())

    def forward(
        self,
        ego: torch.Tensor,
        exo: torch.Tensor,
        proprio: torch.Tensor,
        remote_flag: torch.Tensor,
        hidden: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Images (B, 1, H, W), proprio (B, 50), b_t (B, 1), h (1, B, 512) → z (B, 32), Δψ̂ (B, 2), h'."""
        out, hidden = self.gru(self.fuse(ego, exo, proprio, remote_flag).unsqueeze(0), hidden)
        return (*self.readout(out.squeeze(0)), hidden)

    def fuse(self, ego: torch.Tensor, exo: torch.Tensor, proprio: torch.Tensor,
             remote_flag: torch.Tensor) -> torch.Tensor:
        """u = fusion([f_ego | f_exo | p₀ | b_t]) (B, 32): everything before the GRU, batched over frames."""
        images = {"ego": ego, "exo": exo}
        features = [backbone(images[camera]) for camera, backbone in self.backbones.items()]
        a, b = self.yaw_start, self.yaw_stop
        features.append(torch.cat([proprio[:, :a], torch.zeros_like(proprio[:, a:b]), proprio[:, b:]], dim=-1))
        if self.use_remote_flag:
            features.append(remote_flag)
        return self.fusion(torch.cat(features, dim=-1))

    def readout(self, hidden: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """GRU output (..., 512) → z (..., 32), Δψ̂ (..., 2)."""
        y = self.output(hidden)
        return y[..., : self.latent_dim], self.yaw_scale * y[..., self.latent_dim :]
