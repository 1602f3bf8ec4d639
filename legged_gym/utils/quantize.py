"""int8 weights for finished student checkpoints (pretrained/ travels with every GPU call, so size counts).

Each float weight matrix (ndim ≥ 2) is stored as int8 q with one float32 scale per output row,
w ≈ q · s, s = max|w_row| / 127; vectors (biases, norms) as float16. A checkpoint in this form
carries ``int8_scales`` ({name: scales}); `dequantize` turns it back into a float32 state dict,
so loaders never see int8 weights.
"""

import torch


def quantize_int8(weights: dict) -> tuple[dict, dict]:
    """(stored weights, scales) of a float state dict (see the module docstring)."""
    stored, scales = {}, {}
    for name, w in weights.items():
        if w.is_floating_point() and w.ndim >= 2:
            s = w.float().abs().amax(dim=tuple(range(1, w.ndim)), keepdim=True).clamp(min=1e-12) / 127.0
            stored[name] = torch.round(w.float() / s).clamp(-127, 127).to(torch.int8)
            scales[name] = s
        else:
            stored[name] = w.half() if w.is_floating_point() else w
    return stored, scales


def dequantize(weights: dict, scales: dict) -> dict:
    """The float32 state dict of int8-stored `weights` (float16 entries widened to float32)."""
    return {name: w.float() * scales[name] if name in scales else (w.float() if w.is_floating_point() else w)
            for name, w in weights.items()}
