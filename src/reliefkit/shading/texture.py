"""Bilinear reads of RGB textures (albedo, normal maps) with the height field's conventions.

Texel ``[i, j]`` sits at ``((j + 0.5)/W, (i + 0.5)/H)`` and addressing wraps or clamps, exactly as
:func:`reliefkit.materials.sampling.bilinear` reads heights, so colour and relief line up.
"""

from __future__ import annotations

import numpy as np

from .._numba import device, frozen, kernel, prange
from ..materials.sampling import texel_cell


@device
def bilinear_rgb(texture, wrap, u, v, out):
    """Write the bilinearly filtered (3,) value of ``texture`` (H, W, 3) at (u, v) to ``out``."""
    i0, j0, i1, j1, fx, fy = texel_cell(texture.shape[0], texture.shape[1], wrap, u, v)
    for c in range(3):
        a = np.float64(texture[i0, j0, c])
        b = np.float64(texture[i0, j1, c])
        d = np.float64(texture[i1, j0, c])
        e = np.float64(texture[i1, j1, c])
        top = a + (b - a) * fx
        bottom = d + (e - d) * fx
        out[c] = top + (bottom - top) * fy


@kernel
def _sample_rgb(texture, wrap, u, v, out):
    for k in prange(u.shape[0]):
        bilinear_rgb(texture, wrap, u[k], v[k], out[k])


def sample_rgb(texture: np.ndarray, uv: np.ndarray, *, wrap: bool = True) -> np.ndarray:
    """Bilinear RGB values of ``texture`` (H, W, 3) at points ``uv`` (N, 2): (N, 3) float64."""
    texture = np.ascontiguousarray(texture, dtype=np.float32)
    if texture.ndim != 3 or texture.shape[2] != 3:
        raise ValueError(f"an RGB texture must have shape (H, W, 3), got {texture.shape}")
    points = np.ascontiguousarray(uv, dtype=np.float64).reshape(-1, 2)
    out = np.empty((points.shape[0], 3))
    _sample_rgb(frozen(texture), bool(wrap), frozen(points[:, 0]), frozen(points[:, 1]), out)
    return out
