"""A min–max pyramid over the bilinear cells of a height field, for skipping empty space.

Cells. In shifted texel coordinates ``x = u·W − 0.5``, ``y = v·H − 0.5`` the bilinear
interpolant is one bilinear patch per integer cell ``(i, j)``: ``x ∈ [j, j + 1]``,
``y ∈ [i, i + 1]``, with corner texels ``(i .. i+1, j .. j+1)`` wrapped or clamped exactly as
:func:`reliefkit.materials.sampling.texel_index` does. A bilinear patch takes its extremes at its
corners, so the min and max of the four corner texels bound the patch exactly.

Levels. Level ``L`` holds, for every cell ``(i, j)`` of the ``(H, W)`` cell grid, the max (and
min) over the sliding window of ``(2r + 1)²`` cells centred on it, ``r = 2^L − 1``: level 0 is the
cell itself, level 1 a 3×3 window, level 2 7×7, … The window is centred on *any* cell, so a ray
can query a window around its own cell with no alignment; wrap, clamp and sizes that are not
powers of two need no special case. Each level is built from the one below by doubling (a max
of three shifted copies per axis), as in the sliding-window max filters of image processing; the
top level spans the whole tile and holds the global extremes.

Guarantee. For every level ``L``, every integer cell ``(ci, cj)`` — unwrapped, anywhere on the
plane — and every point ``(x, y)`` with ``x ∈ [cj − r, cj + r + 1]``, ``y ∈ [ci − r, ci + r + 1]``::

    minima[L, k(ci, H), k(cj, W)] ≤ h(x, y) ≤ maxima[L, k(ci, H), k(cj, W)]

where ``k = texel_index`` (wrap: modulo; clamp: clamp to the edge) and ``h`` is the bilinear
height field (:func:`reliefkit.materials.sampling.bilinear`). On a wrapping field the bounds are
the exact extremes of ``h`` over the window. On a clamped field they are exact for windows whose
cells lie in the grid and conservative otherwise (a cell off the grid is bounded by the clamped
cell, which contains all its values).

Used by ``exact`` (the ground truth) and available to any method through the numba device
helpers below; the arrays are plain ``float32`` so kernels take them as arguments.

References
----------
Tevs, A., Ihrke, I., Seidel, H.-P. (2008). Maximum mipmaps for fast, accurate, and scalable
dynamic height field rendering. I3D 2008 (min–max hierarchies over height-field cells).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._numba import device
from ._memo import FieldMemo
from .field import HeightField, as_points
from .sampling import texel_index


def _axis_index(n: int, offset: int, wrap: bool) -> np.ndarray:
    """Indices ``k + offset`` for ``k`` in ``[0, n)``, wrapped or clamped like ``texel_index``."""
    index = np.arange(n) + offset
    return index % n if wrap else np.clip(index, 0, n - 1)


def _window_extreme(base: np.ndarray, shift: int, wrap: bool, reduce) -> np.ndarray:
    """``reduce`` over ``base`` shifted by ``−shift, 0, +shift`` along both axes (one doubling)."""
    rows, cols = base.shape
    out = base
    for axis, n in ((0, rows), (1, cols)):
        lower = np.take(out, _axis_index(n, -shift, wrap), axis=axis)
        upper = np.take(out, _axis_index(n, shift, wrap), axis=axis)
        out = reduce(reduce(lower, out), upper)
    return out


def level_count(shape: tuple[int, int], wrap: bool) -> int:
    """Levels needed for the top window to cover the whole tile from every cell.

    Wrap: ``2r + 1 ≥ n``; clamp: ``r ≥ n − 1`` (a window at the edge must reach the far edge).
    """
    n = max(shape)
    need = n // 2 if wrap else n - 1
    levels = 1
    while (1 << (levels - 1)) - 1 < need:
        levels += 1
    return levels


@dataclass(frozen=True, eq=False)
class MinMaxPyramid:
    """Sliding-window min–max levels over the bilinear cells of one height field.

    Attributes
    ----------
    maxima, minima : (levels, H, W) float32
        ``maxima[L, i, j]`` is the max of the height field over the ``(2r + 1)²`` cells centred
        on cell ``(i, j)``, ``r = 2^L − 1`` (see the module docstring for the exact guarantee).
    wrap : bool
        The field's addressing (wrap, or clamp to the edge); queries index cells the same way.
    levels : int
        Number of levels; the top level is constant (the global extremes).
    nbytes : int
        Bytes held by both arrays (reported as precomputation): ``8·levels·H·W``, with
        ``levels ≈ log2(max(H, W)) + 1`` — 20 MiB at 512², 1.6 GiB at 4096² (every level is
        kept at full resolution so that a window can be centred on any cell).
    build_seconds : float
        Wall time of the build.
    content_hash : str
        The field's :attr:`HeightField.content_hash`.
    """

    maxima: np.ndarray
    minima: np.ndarray
    wrap: bool
    build_seconds: float
    content_hash: str

    @property
    def levels(self) -> int:
        return int(self.maxima.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        """The cell grid, (H, W) — the same as the height field's."""
        return self.maxima.shape[1], self.maxima.shape[2]  # type: ignore[return-value]

    @property
    def nbytes(self) -> int:
        return int(self.maxima.nbytes + self.minima.nbytes)

    @staticmethod
    def radius(level: int) -> int:
        """Half-width ``r = 2^L − 1`` (in cells) of the window at ``level``."""
        return (1 << level) - 1

    @classmethod
    def build(cls, field: HeightField) -> MinMaxPyramid:
        """Build the pyramid of ``field`` (uncached; prefer :func:`min_max_pyramid`)."""
        start = time.perf_counter()
        heights = field.heights
        rows, cols = heights.shape
        wrap = field.wrap
        i1 = _axis_index(rows, 1, wrap)
        j1 = _axis_index(cols, 1, wrap)
        # Corner texels of cell (i, j): (i, j), (i, j+1), (i+1, j), (i+1, j+1), indexed as sampled.
        right = heights[:, j1]
        below = heights[i1, :]
        diagonal = below[:, j1]
        cell_max = np.maximum(np.maximum(heights, right), np.maximum(below, diagonal))
        cell_min = np.minimum(np.minimum(heights, right), np.minimum(below, diagonal))
        levels = level_count((rows, cols), wrap)
        maxima = np.empty((levels, rows, cols), dtype=np.float32)
        minima = np.empty((levels, rows, cols), dtype=np.float32)
        maxima[0] = cell_max
        minima[0] = cell_min
        for level in range(1, levels):
            # r_{L} = r_{L-1} + 2^{L-1}: the window of radius r_{L-1} shifted by ±2^{L-1} per axis.
            shift = 1 << (level - 1)
            maxima[level] = _window_extreme(maxima[level - 1], shift, wrap, np.maximum)
            minima[level] = _window_extreme(minima[level - 1], shift, wrap, np.minimum)
        maxima.setflags(write=False)
        minima.setflags(write=False)
        return cls(
            maxima=maxima,
            minima=minima,
            wrap=wrap,
            build_seconds=time.perf_counter() - start,
            content_hash=field.content_hash,
        )

    def cells(self, uv: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Unwrapped integer cells ``(ci, cj)`` containing the points ``uv`` (..., 2)."""
        points = as_points(uv)
        rows, cols = self.shape
        ci = np.floor(points[..., 1] * rows - 0.5).astype(np.int64)
        cj = np.floor(points[..., 0] * cols - 0.5).astype(np.int64)
        return ci, cj

    def _index(self, ci: npt.ArrayLike, cj: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        rows, cols = self.shape
        ci = np.asarray(ci, dtype=np.int64)
        cj = np.asarray(cj, dtype=np.int64)
        if self.wrap:
            return ci % rows, cj % cols
        return np.clip(ci, 0, rows - 1), np.clip(cj, 0, cols - 1)

    def window_max(self, level: int, ci: npt.ArrayLike, cj: npt.ArrayLike) -> np.ndarray:
        """Max of the field over the level's window centred on unwrapped cells ``(ci, cj)``."""
        self._check_level(level)
        i, j = self._index(ci, cj)
        return self.maxima[level, i, j]

    def window_min(self, level: int, ci: npt.ArrayLike, cj: npt.ArrayLike) -> np.ndarray:
        """Min of the field over the level's window centred on unwrapped cells ``(ci, cj)``."""
        self._check_level(level)
        i, j = self._index(ci, cj)
        return self.minima[level, i, j]

    def _check_level(self, level: int) -> None:
        if not 0 <= level < self.levels:
            raise ValueError(f"level must lie in [0, {self.levels - 1}], got {level}")


_CACHE: FieldMemo[MinMaxPyramid] = FieldMemo(8)


def min_max_pyramid(field: HeightField) -> tuple[MinMaxPyramid, bool]:
    """The min–max pyramid of ``field``, built once per content hash and kept in memory.

    Returns
    -------
    pyramid : MinMaxPyramid
    cached : bool
        True when it came from the cache (``build_seconds`` is then the original build's).

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> from reliefkit.materials.pyramid import min_max_pyramid
    >>> pyramid, _ = min_max_pyramid(rk.HeightField(np.eye(4)))
    >>> pyramid.levels, float(pyramid.maxima[0, 0, 0]), float(pyramid.minima[-1, 2, 1])
    (3, 1.0, 0.0)
    """
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    return _CACHE.get(field, MinMaxPyramid.build)


# --- numba device helpers: kernels take ``pyramid.maxima`` / ``pyramid.minima`` as arguments.


@device
def window_radius(level):
    """Half-width ``2^L − 1`` in cells of the window at ``level``."""
    return (np.int64(1) << level) - 1


@device
def cell_coordinate(u, n):
    """Unwrapped cell index ``floor(u·n − 0.5)`` along an axis of ``n`` texels."""
    return np.int64(np.floor(u * n - 0.5))


@device
def window_max(maxima, level, ci, cj, wrap):
    """Max over the window of ``level`` centred on unwrapped cell ``(ci, cj)``: one fetch."""
    _, rows, cols = maxima.shape
    return np.float64(maxima[level, texel_index(ci, rows, wrap), texel_index(cj, cols, wrap)])


@device
def window_min(minima, level, ci, cj, wrap):
    """Min over the window of ``level`` centred on unwrapped cell ``(ci, cj)``: one fetch."""
    _, rows, cols = minima.shape
    return np.float64(minima[level, texel_index(ci, rows, wrap), texel_index(cj, cols, wrap)])
