"""A depth camera's image → the student's network input, as the training sensor makes it.

From the export's `depth` metadata: far misses and the clip range, the crop, the resize (torch's
`F.interpolate` with align_corners=False, as a pair of matrices: rows, then columns) and the
normalisation to [−0.5, 0.5]. NumPy only.
"""

import numpy as np

CUBIC_A = -0.75  # torch's bicubic convolution coefficient


def _cubic(t: np.ndarray) -> np.ndarray:
    """Keys' cubic convolution weight at distance |t| (torch's upsample_bicubic2d kernel)."""
    t, a = np.abs(t), CUBIC_A
    near = ((a + 2) * t - (a + 3)) * t * t + 1
    far = ((a * t - 5 * a) * t + 8 * a) * t - 4 * a
    return np.where(t <= 1, near, np.where(t < 2, far, 0.0))


def resize_matrix(n_in: int, n_out: int, mode: str) -> np.ndarray:
    """(n_out, n_in) M with M @ x = F.interpolate(x, n_out, mode, align_corners=False) along one axis
    (source indices clamped to the edge, as torch does)."""
    scale = n_in / n_out
    source = (np.arange(n_out) + 0.5) * scale - 0.5
    m = np.zeros((n_out, n_in))
    rows = np.arange(n_out)
    if mode == "bicubic":
        base = np.floor(source)
        for k in (-1, 0, 1, 2):
            np.add.at(m, (rows, np.clip(base + k, 0, n_in - 1).astype(int)), _cubic(source - (base + k)))
    elif mode == "bilinear":
        source = np.maximum(source, 0.0)
        lo = np.minimum(np.floor(source).astype(int), n_in - 1)
        hi = np.minimum(lo + 1, n_in - 1)
        frac = source - lo
        np.add.at(m, (rows, lo), 1.0 - frac)
        np.add.at(m, (rows, hi), frac)
    else:
        raise ValueError(f"interpolation must be 'bicubic' or 'bilinear', got {mode!r}")
    return m


class DepthProcessor:
    """`process(depth)`: planar depth (H, W) in metres, 0 or beyond range for a miss → (h, w) float32."""

    def __init__(self, depth: dict):
        self.width, self.height = int(depth["resolution"]["width"]), int(depth["resolution"]["height"])
        self.d_min, self.d_max = (float(v) for v in depth["clip_m"])
        c = depth["crop"]
        self.rows = slice(int(c["top"]), self.height - int(c["bottom"]))
        self.cols = slice(int(c["left"]), self.width - int(c["right"]))
        out_h, out_w = (int(v) for v in depth["resize"])
        mode = depth["interpolation"]
        self.resize_rows = resize_matrix(self.rows.stop - self.rows.start, out_h, mode)
        self.resize_cols = resize_matrix(self.cols.stop - self.cols.start, out_w, mode)

    def process(self, depth: np.ndarray) -> np.ndarray:
        if depth.shape != (self.height, self.width):
            raise ValueError(f"a depth image of {self.height}×{self.width} was expected, got {depth.shape}")
        metric = np.clip(np.where(depth > 0, depth, self.d_max), self.d_min, self.d_max)[self.rows, self.cols]
        resized = np.clip(self.resize_rows @ metric @ self.resize_cols.T, self.d_min, self.d_max)
        return ((resized - self.d_min) / (self.d_max - self.d_min) - 0.5).astype(np.float32)
