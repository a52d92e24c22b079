"""The height field: a tiling (or clamped) bilinear height texture in [0, 1]."""

from __future__ import annotations

import hashlib
from functools import cached_property
from typing import Literal

import numpy as np
import numpy.typing as npt

from .._numba import frozen
from . import sampling

Addressing = Literal["wrap", "clamp"]
ADDRESSING: tuple[str, ...] = ("wrap", "clamp")


def as_points(uv: npt.ArrayLike) -> np.ndarray:
    """``uv`` as a float64 array of shape (..., 2); a ``ValueError`` otherwise."""
    points = np.asarray(uv, dtype=np.float64)
    if points.ndim == 0 or points.shape[-1] != 2:
        raise ValueError(f"texture coordinates must have shape (..., 2), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("texture coordinates must be finite")
    return points


class HeightField:
    """A height map ``h(u, v)`` in [0, 1], bilinearly filtered, 1 = highest.

    Parameters
    ----------
    heights : (H, W) array_like
        Heights in [0, 1]. Row ``i``, column ``j`` is the texel centred at
        ``u = (j + 0.5)/W, v = (i + 0.5)/H``. Stored as float32, as a GPU texture would be.
    addressing : {"wrap", "clamp"}, optional
        ``wrap`` tiles the texture (the default); ``clamp`` clamps to the edge texels.
    name : str, optional
        A label used in reports.

    Notes
    -----
    ``fetches`` counts the filtered reads made through :meth:`sample`, and methods add the
    per-pixel reads of their kernels to it, so every cost in reliefkit is counted by one rule.

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> field = rk.HeightField(np.full((4, 4), 0.5))
    >>> float(field.sample([0.3, 0.7]))
    0.5
    """

    def __init__(
        self,
        heights: npt.ArrayLike,
        addressing: Addressing = "wrap",
        *,
        name: str | None = None,
    ) -> None:
        array = np.asarray(heights)
        if array.ndim != 2:
            raise ValueError(f"heights must be a 2-D array, got shape {array.shape}")
        if array.shape[0] < 1 or array.shape[1] < 1:
            raise ValueError(f"heights must not be empty, got shape {array.shape}")
        if not np.issubdtype(array.dtype, np.number) or np.iscomplexobj(array):
            raise ValueError(f"heights must be real numbers, got dtype {array.dtype}")
        array = np.ascontiguousarray(array, dtype=np.float32)
        if not np.all(np.isfinite(array)):
            raise ValueError("heights must be finite (found NaN or infinity)")
        if array.min() < 0.0 or array.max() > 1.0:
            raise ValueError(
                f"heights must lie in [0, 1], got [{array.min():g}, {array.max():g}]; "
                "normalise them first (reliefkit.materials.normalize)"
            )
        if addressing not in ADDRESSING:
            raise ValueError(f"addressing must be one of {ADDRESSING}, got {addressing!r}")
        array.setflags(write=False)
        self.heights: np.ndarray = array
        self.addressing: Addressing = addressing
        self.name = name
        self.fetches = 0

    def __repr__(self) -> str:
        rows, cols = self.shape
        label = f" {self.name!r}" if self.name else ""
        return f"<HeightField{label} {cols}x{rows} {self.addressing}>"

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) = (H, W)."""
        return self.heights.shape  # type: ignore[return-value]

    @property
    def wrap(self) -> bool:
        return self.addressing == "wrap"

    @property
    def texel_size(self) -> tuple[float, float]:
        """Size of one texel in texture units, (du, dv) = (1/W, 1/H)."""
        rows, cols = self.shape
        return 1.0 / cols, 1.0 / rows

    @cached_property
    def content_hash(self) -> str:
        """A hash of the heights and the addressing (cache key for precomputed maps)."""
        digest = hashlib.sha256()
        digest.update(str(self.shape).encode())
        digest.update(self.addressing.encode())
        digest.update(self.heights.tobytes())
        return digest.hexdigest()[:24]

    def sample(self, uv: npt.ArrayLike) -> np.ndarray:
        """Bilinear heights at points ``uv`` (..., 2); counts one fetch per point."""
        points = as_points(uv)
        flat = points.reshape(-1, 2)
        out = np.empty(flat.shape[0], dtype=np.float64)
        sampling.sample_many(
            self.heights, self.wrap, frozen(flat[:, 0]), frozen(flat[:, 1]), out,
        )
        self.fetches += flat.shape[0]
        return out.reshape(points.shape[:-1])

    def gradient(self, uv: npt.ArrayLike) -> np.ndarray:
        """Analytic gradient (dh/du, dh/dv) of the bilinear interpolant, shape (..., 2).

        Not counted as fetches: it is a property of the field, not a read by a method.
        """
        points = as_points(uv)
        flat = points.reshape(-1, 2)
        out = np.empty(flat.shape, dtype=np.float64)
        sampling.gradient_many(
            self.heights, self.wrap, frozen(flat[:, 0]), frozen(flat[:, 1]), out,
        )
        return out.reshape(points.shape)

    def distance_texels(self, uv_a: npt.ArrayLike, uv_b: npt.ArrayLike) -> np.ndarray:
        """Distance between two sets of points in texels (modulo the tile on a wrapping field)."""
        rows, cols = self.shape
        delta = as_points(uv_a) - as_points(uv_b)
        if self.wrap:
            delta = delta - np.round(delta)
        return np.hypot(delta[..., 0] * cols, delta[..., 1] * rows)
