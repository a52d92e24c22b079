"""A maximum mipmap over the bilinear cells of a height field, shipped as one 16-bit texture.

Cells. In shifted texel coordinates ``x = u·W − 0.5``, ``y = v·H − 0.5`` the bilinear
interpolant is one bilinear patch per integer cell ``(i, j)``: ``x ∈ [j, j + 1]``,
``y ∈ [i, i + 1]``, with corner texels ``(i .. i+1, j .. j+1)`` wrapped or clamped exactly as
:func:`reliefkit.materials.sampling.texel_index` does (the cells of
:mod:`reliefkit.materials.pyramid`). A bilinear patch takes its maximum at a corner.

Levels. Level 0 is the ``(H, W)`` grid of the patches' maxima (the max of each cell's four corner
texels). Level ``k`` has OpenGL's mip size ``(max(1, ⌊H/2^k⌋), max(1, ⌊W/2^k⌋))`` and holds the
max over 2×2 texels of level ``k − 1``; where a level has an odd size, its last row (column) is
folded into the last row (column) of the next, so every cell is covered. The chain ends at 1×1
(the global maximum), ``⌊log2 max(H, W)⌋ + 1`` levels in all — a complete GL mip chain.

Footprint. Along an axis of ``n`` cells whose level ``k`` has ``n_k`` texels, texel ``c`` of
level ``k`` covers the cells ``c·2^k … (c + 1)·2^k − 1``, except the last (``c = n_k − 1``),
which reaches to cell ``n − 1`` (:func:`footprint`, :func:`node_of`). The cell under any point is
found by :func:`reliefkit.materials.sampling.texel_index` on the unwrapped cell, then the node by
``min(cell >> k, n_k − 1)``.

Guarantee. Values are rounded *up* to 16-bit unorm codes
(``quantize(..., "unorm16", "up")``), so a node's stored value is never below the field
anywhere in its footprint: for every level ``k``, node ``(a, b)`` and point ``(x, y)`` of the
cells it covers, ``h(x, y) ≤ level_k[a, b]``, where ``h`` is the bilinear height field. On a
clamped field the cells beyond the edges (the field is constant there along the clamped axis)
belong to the edge node, whose value bounds them too. A ray that stays above a node's value over
the node's footprint is above the relief there.

Shipped as one R16 unorm texture, ``rk_max_mip``, with the levels as its explicit mips, nearest
filtering, read as ``texelFetch(rk_max_mip, ivec2(j, i), k)`` (``include/maxmip.glsl``): the
format engines ship (a 16-bit texture with custom mips). On the CPU all levels are packed into
one flat float32 array with per-level offsets and sizes (:class:`MaxMip`), since numba kernels
take plain arrays; :func:`node_max` reads one node (one fetch, DESIGN §2).

References
----------
Tevs, A., Ihrke, I., Seidel, H.-P. (2008). Maximum mipmaps for fast, accurate, and scalable
dynamic height field rendering. I3D 2008.
Drobot, M. (2010). Quadtree displacement mapping with height blending. In W. Engel (ed.),
GPU Pro, pp. 117–148. A K Peters.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._numba import device
from ._memo import FieldMemo
from .field import HeightField
from .maps import TextureMap, quantize
from .precompute import Precompute
from .sampling import texel_index


def level_shapes(shape: tuple[int, int]) -> tuple[tuple[int, int], ...]:
    """OpenGL's mip sizes of an ``(H, W)`` texture, level 0 first, down to 1×1."""
    rows, cols = int(shape[0]), int(shape[1])
    if rows < 1 or cols < 1:
        raise ValueError(f"shape must be positive, got {shape}")
    count = max(rows, cols).bit_length()  # ⌊log2 max(H, W)⌋ + 1
    return tuple((max(1, rows >> k), max(1, cols >> k)) for k in range(count))


def footprint(shape: tuple[int, int], level: int, i: int, j: int) -> tuple[int, int, int, int]:
    """The level-0 cells covered by texel ``(i, j)`` of ``level``: ``(i0, i1, j0, j1)``, inclusive.

    Examples
    --------
    >>> footprint((5, 7), 1, 1, 2)   # the last row and column of level 1 take the odd ones
    (2, 4, 4, 6)
    """
    shapes = level_shapes(shape)
    if not 0 <= level < len(shapes):
        raise ValueError(f"level must lie in [0, {len(shapes) - 1}], got {level}")
    rows, cols = shapes[level]
    if not (0 <= i < rows and 0 <= j < cols):
        raise ValueError(f"texel ({i}, {j}) is outside level {level} of size {rows}x{cols}")
    i0, i1 = _axis_footprint(i, level, rows, shape[0])
    j0, j1 = _axis_footprint(j, level, cols, shape[1])
    return i0, i1, j0, j1


def _axis_footprint(c: int, level: int, size: int, cells: int) -> tuple[int, int]:
    last = c == size - 1
    return c << level, cells - 1 if last else ((c + 1) << level) - 1


def _cell_maxima(heights: np.ndarray, wrap: bool) -> np.ndarray:
    """Max of the four corner texels of every cell, the corners indexed as sampled."""
    across = np.empty_like(heights)  # max of texels j and j + 1 of each row: a cell's x corners
    np.maximum(heights[:, :-1], heights[:, 1:], out=across[:, :-1])
    np.maximum(heights[:, -1], heights[:, 0] if wrap else heights[:, -1], out=across[:, -1])
    out = np.empty_like(heights)
    np.maximum(across[:-1], across[1:], out=out[:-1])
    np.maximum(across[-1], across[0] if wrap else across[-1], out=out[-1])
    return out


def _quantize_up(values: np.ndarray, block: int = 1 << 15) -> np.ndarray:
    """``quantize(values, "unorm16", "up")``, a block at a time (so that its float64
    temporaries stay in cache)."""
    flat = values.ravel()
    out = np.empty(flat.shape, dtype=np.float32)
    for start in range(0, flat.size, block):
        out[start:start + block] = quantize(flat[start:start + block], "unorm16", "up")
    return out.reshape(values.shape)


def _halve(level: np.ndarray) -> np.ndarray:
    """The next level: max over 2×2 texels (GL's ⌊n/2⌋ per axis, at least 1), the odd last row
    and column folded into the last ones."""
    for axis in (0, 1):
        n = level.shape[axis]
        if n == 1:
            continue
        half = n // 2
        pick = [slice(None), slice(None)]
        pick[axis] = slice(0, 2 * half, 2)
        even = level[tuple(pick)]
        pick[axis] = slice(1, 2 * half, 2)
        reduced = np.maximum(even, level[tuple(pick)])
        if n % 2:
            last = [slice(None), slice(None)]
            last[axis] = -1
            np.maximum(reduced[tuple(last)], level[tuple(last)], out=reduced[tuple(last)])
        level = reduced
    return level


@dataclass(frozen=True, eq=False)
class MaxMip:
    """The maximum mipmap of one height field (see the module docstring for the guarantee).

    Attributes
    ----------
    levels : tuple of (h_k, w_k) float32 arrays
        Level 0 first, every value a 16-bit unorm code (rounded up).
    data : (N,) float32
        All levels packed, level after level, row after row.
    offsets, rows, cols : (levels,) int64
        Where each level starts in ``data``, and its size.
    wrap : bool
        The field's addressing; cells are indexed as it samples.
    build_seconds : float
        Wall time of the build.
    content_hash : str
        The field's :attr:`HeightField.content_hash`.
    """

    levels: tuple[np.ndarray, ...]
    data: np.ndarray
    offsets: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    wrap: bool
    build_seconds: float
    content_hash: str

    @property
    def shape(self) -> tuple[int, int]:
        """The cell grid of level 0, (H, W) — the height field's."""
        return self.levels[0].shape  # type: ignore[return-value]

    @property
    def level_count(self) -> int:
        return len(self.levels)

    @property
    def nbytes(self) -> int:
        """Bytes as shipped: 2 per texel of every level (R16)."""
        return 2 * int(self.data.size)

    @classmethod
    def build(cls, field: HeightField) -> MaxMip:
        """Build the max mip of ``field`` (uncached; prefer :func:`max_mip`)."""
        if not isinstance(field, HeightField):
            raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
        start = time.perf_counter()
        # rounding up commutes with taking maxima, so level 0 is quantised once and every
        # coarser level is a max of its codes
        levels = [_quantize_up(_cell_maxima(field.heights, field.wrap))]
        for _ in level_shapes(field.shape)[1:]:
            levels.append(_halve(levels[-1]))
        sizes = np.array([level.size for level in levels], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        data = np.concatenate([level.ravel() for level in levels]).astype(np.float32, copy=False)
        for array in (*levels, data):
            array.setflags(write=False)
        return cls(
            levels=tuple(levels),
            data=data,
            offsets=offsets,
            rows=np.array([level.shape[0] for level in levels], dtype=np.int64),
            cols=np.array([level.shape[1] for level in levels], dtype=np.int64),
            wrap=field.wrap,
            build_seconds=time.perf_counter() - start,
            content_hash=field.content_hash,
        )

    def footprint(self, level: int, i: int, j: int) -> tuple[int, int, int, int]:
        """The level-0 cells under texel ``(i, j)`` of ``level`` (see :func:`footprint`)."""
        return footprint(self.shape, level, i, j)

    def node(self, level: int, ci: npt.ArrayLike, cj: npt.ArrayLike) -> np.ndarray:
        """Value of the nodes of ``level`` over the unwrapped cells ``(ci, cj)`` (arrays)."""
        if not 0 <= level < self.level_count:
            raise ValueError(f"level must lie in [0, {self.level_count - 1}], got {level}")
        rows, cols = self.shape
        ci = np.asarray(ci, dtype=np.int64)
        cj = np.asarray(cj, dtype=np.int64)
        i = ci % rows if self.wrap else np.clip(ci, 0, rows - 1)
        j = cj % cols if self.wrap else np.clip(cj, 0, cols - 1)
        size_i, size_j = self.levels[level].shape
        return self.levels[level][np.minimum(i >> level, size_i - 1),
                                  np.minimum(j >> level, size_j - 1)]

    def texture(self) -> TextureMap:
        """The map as shipped: one R16 unorm texture, the levels as its explicit mips."""
        return TextureMap(
            "rk_max_mip", self.levels, "unorm16", ("cell maximum",),
            "h_max = R: the max of h over the texel's footprint (texelFetch at level k)",
            filtering="nearest", mipmaps="levels", wrap=self.wrap,
            rounding="rounded up to the next 16-bit code: a node is never below the field")

    def precompute(self, cached: bool) -> Precompute:
        """The build as a precomputation record (time, shipped bytes)."""
        return Precompute(name="max mip", seconds=self.build_seconds, nbytes=self.nbytes,
                          cached=cached)


_CACHE: FieldMemo[MaxMip] = FieldMemo(8)


def max_mip(field: HeightField) -> tuple[MaxMip, bool]:
    """The max mip of ``field``, built once per content hash and kept in memory.

    Returns
    -------
    mip : MaxMip
    cached : bool
        True when it came from the cache (``build_seconds`` is then the original build's).

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> mip, _ = max_mip(rk.HeightField(np.eye(4) * 0.5))
    >>> [level.shape for level in mip.levels]
    [(4, 4), (2, 2), (1, 1)]
    >>> round(float(mip.levels[0][0, 0]) * 65535), round(float(mip.levels[0][0, 2]) * 65535)
    (32768, 0)
    """
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    return _CACHE.get(field, MaxMip.build)


# --- numba device helpers: kernels take ``mip.data``, ``mip.offsets``, ``mip.rows``,
# ``mip.cols`` as arguments; cells are unwrapped integers (as the walk of ``exact`` has them).


@device
def node_of(cell, level, size):
    """Index at ``level`` (``size`` texels along the axis) of the node over level-0 ``cell``."""
    return min(cell >> level, size - 1)


@device
def node_max(data, offsets, rows, cols, level, ci, cj, wrap):
    """Value of the node of ``level`` over the unwrapped cell ``(ci, cj)``: one fetch."""
    i = node_of(texel_index(ci, rows[0], wrap), level, rows[level])
    j = node_of(texel_index(cj, cols[0], wrap), level, cols[level])
    return np.float64(data[offsets[level] + i * cols[level] + j])


@device
def node_cells(cell, level, cells, size, wrap):
    """The unwrapped cells ``(first, last)`` along one axis of the node over ``cell``.

    Wrap: the node's footprint in the tile that holds ``cell``. Clamp: the walk's cells −1 and
    ``cells − 1`` stand for everything beyond the edges (the field is constant there), so the
    first node starts at −1 and the last ends at ``cells − 1``.
    """
    index = texel_index(cell, cells, wrap)
    node = node_of(index, level, size)
    first = node << level
    last = cells - 1 if node == size - 1 else ((node + 1) << level) - 1
    if wrap:
        base = cell - index
        return base + first, base + last
    if node == 0:
        first = -1
    return first, last
