"""Cone maps for cone stepping, built in O(N² log N) from a hierarchy of square maxima.

A cone stands on each texel ``p`` with its apex at the surface point ``(p, h_p)`` and opens
upward; its ratio ``c`` is horizontal distance (texture units) per unit of normalised height, so
it depends on the height field only, not on the relief scale ``s``. A cone step from a point
above ``p`` moves the ray to the cone's boundary.

Two kinds are built:

- **conservative** (Dummer 2006): no relief inside the cone, ``c_p ≤ |q − p|/(h_q − h_p)`` for
  every texel ``q`` higher than ``p``: a step to the cone's boundary never touches the surface.
  ``iterative_robust`` steps on it.
- **relaxed** (Policarpo & Oliveira 2007): relief may lie inside the cone, but a ray travelling
  down inside it may enter the solid, never leave it again, so a step passes at most one
  crossing. A ray leaves the solid only past a *ridge* — a point highest so far along its
  direction after which the relief falls — so ``c_p ≤ |r − p|/(h_r − h_p)`` for every ridge
  ``r`` of ``p`` higher than it (on texels: no texel strictly between them on the digital line
  is higher, and the next texel beyond ``r`` is lower). The ``cone`` peer steps on it; its
  published range is a unit channel, so it is capped at :data:`RELAXED_MAX_RATIO`.

The build (after Valasek & Bán 2022). Near ``p`` — the texels within :data:`NEAR_RADIUS`
(Chebyshev) — the rule is applied exactly to every texel pair. Farther away the texels are taken
in square rings: the maxima ``M_k`` of the field over the squares of half-width ``r_k``
centred on every texel come from the previous level by three shifted copies per axis (a shift of
``r_{k+1} − r_k ≤ r_k + 1``, like the sliding-window filters of image processing), and every
texel outside the square of half-width ``r`` is at least ``r + 1`` texels from ``p``; so
``c_p ≤ (r_k + 1)·texel / (M_{k+1}(p) − h_p)`` bounds the cone by everything in the ring between
the two squares. A ridge is a texel, so the bound holds for relaxed cones too. Each bound is at
most the exact one, so the map is never wider than the rule (the tests compare it with brute
force). A ring's texels are all taken at its inner distance, so the half-widths grow by
:data:`RING_GROWTH` (1.25), not 2: a texel of a ring is then taken at most 1.25× nearer (in
Chebyshev distance) than it is, where doubling took it up to 2× nearer. The work is
O(N² log N): 36 passes of each axis over the texels at 4096².

Between texel centres the runtime's apex is the interpolated surface. ``iterative_robust``
reads the **conservative** map a texel quad at a time: the point's cone is the narrowest of the
quad's four (no wider than the rule's cone at any corner of the cell), and a step may also go to
where the ray leaves the own cone of the corner it heads for, so each texel keeps its own cone.
The ``cone`` peer reads the **relaxed** map bilinearly, so there each texel keeps the narrowest
cone of its 3×3 neighbourhood (the cone read anywhere in a cell is then no wider than any
corner's). The rule itself is applied to texels; between them the bilinear surface can rise
above a chord of a cone (a cone's surface is convex, the bilinear patch between points on it
lies above it), so the conservative cones are narrowed by :data:`TEXEL_MARGIN` (5 %), and
none is wider than the steepest rise of the bilinear surface from its texel into its own cells
(:func:`apex_bound`: in a concave corner the patch rises along the diagonal faster than toward
any texel, right at the apex, where no margin helps): a step then rarely grazes the solid
(0–1 of 3000 random steps on the test fields; 6–8 without the margin; on a grid of walls
11–18 with the margin alone), and never passes through it (the tests check both).

Both maps are cached on disk by the field's content hash.

References
----------
Dummer, J. (2006). Cone step mapping: an iterative ray-heightfield intersection algorithm.
Policarpo, F., Oliveira, M. M. (2007). Relaxed cone stepping for relief mapping. GPU Gems 3,
ch. 18. Valasek, G., Bán, R. (2022). Quick cone map generation on the GPU. Eurographics 2022
short papers (cones bounded level by level from a maximum mip, regions already visited left out).
"""

from __future__ import annotations

import itertools
import math
import os
import time
from pathlib import Path
from typing import Literal

import numpy as np
from scipy import ndimage

from .._atomic import atomic_path
from .._numba import device, frozen, kernel, prange
from .._progress_delayed import LazyProgress
from .field import HeightField
from .precompute import Precompute

Kind = Literal["conservative", "relaxed"]

#: the widest relaxed cone (the published map stores the ratio in a unit channel)
RELAXED_MAX_RATIO = 1.0
#: texels (Chebyshev) around each texel where the rule is applied to every pair
NEAR_RADIUS = 3
#: the half-widths of the far squares grow by this factor from one ring to the next: a texel in
#: the ring between two squares is taken at the inner square's distance, at most this much
#: nearer than it is (doubling: up to 2×; the built cone on 128² maps, against brute force, in
#: the mean: 0.70 of it on `sine` with doubling, 0.94 with 1.25)
RING_GROWTH = 1.25
#: a conservative cone is this fraction of the rule's: the rule holds on texels, and between
#: them the bilinear surface can rise above a chord of the cone (module docstring)
TEXEL_MARGIN = 0.95
#: bump when a rule changes, so cached maps of an older rule are not reused
VERSION = 6


@device
def _index(i, n, wrap):
    if wrap:
        i = i % n
        return i + n if i < 0 else i
    return min(max(i, 0), n - 1)


@device
def _along(k, d, n):
    """The k-th step of the digital line to offset d in n steps: round(k·d/n), half up."""
    return (2 * k * d + n) // (2 * n)


@device
def _is_ridge(heights, wrap, i, j, di, dj):
    """Whether texel (i + di, j + dj) is a ridge seen from (i, j) (module docstring)."""
    rows, cols = heights.shape
    n = max(abs(di), abs(dj))
    h_r = heights[_index(i + di, rows, wrap), _index(j + dj, cols, wrap)]
    after = heights[_index(i + _along(n + 1, di, n), rows, wrap),
                    _index(j + _along(n + 1, dj, n), cols, wrap)]
    if not after < h_r:
        return False
    for k in range(n - 1, 0, -1):
        if heights[_index(i + _along(k, di, n), rows, wrap),
                   _index(j + _along(k, dj, n), cols, wrap)] > h_r:
            return False
    return True


def _near_offsets(radius: int, du: float, dv: float):
    """Offsets (di, dj) ≠ 0 within Chebyshev ``radius``, nearest first, with their lengths."""
    di, dj = np.meshgrid(np.arange(-radius, radius + 1), np.arange(-radius, radius + 1),
                         indexing="ij")
    keep = (di != 0) | (dj != 0)
    di, dj = di[keep], dj[keep]
    dist = np.hypot(di * dv, dj * du)
    order = np.argsort(dist, kind="stable")
    return (np.ascontiguousarray(di[order], dtype=np.int64),
            np.ascontiguousarray(dj[order], dtype=np.int64),
            np.ascontiguousarray(dist[order], dtype=np.float64))


@kernel
def _near(heights, wrap, radius, di, dj, dist, h_max, relaxed, out):
    """Cones from every texel within ``radius`` (Chebyshev) of each texel, nearest first."""
    rows, cols = heights.shape
    for i in prange(rows):
        inner_i = radius <= i < rows - radius
        for j in range(cols):
            h_p = np.float64(heights[i, j])
            best = out[i, j]
            reach = h_max - h_p
            inner = inner_i and radius <= j < cols - radius
            for o in range(di.shape[0]):
                if dist[o] >= best * reach:
                    break  # farther texels can narrow the cone only by rising above the field
                if inner:
                    qi = i + di[o]
                    qj = j + dj[o]
                else:
                    qi = _index(i + di[o], rows, wrap)
                    qj = _index(j + dj[o], cols, wrap)
                rise = np.float64(heights[qi, qj]) - h_p
                if rise <= 0.0 or dist[o] >= best * rise:
                    continue
                if not relaxed or _is_ridge(heights, wrap, i, j, di[o], dj[o]):
                    best = dist[o] / rise
            out[i, j] = best


@kernel
def _min3(src, wrap, dst):
    """``dst`` = the minimum of ``src`` over each texel's 3×3 neighbourhood (one pass each way)."""
    rows, cols = src.shape
    tmp = np.empty_like(src)
    for i in prange(rows):
        a = _index(i - 1, rows, wrap)
        b = _index(i + 1, rows, wrap)
        for j in range(cols):
            tmp[i, j] = min(src[a, j], src[i, j], src[b, j])
    for i in prange(rows):
        for j in range(cols):
            dst[i, j] = min(tmp[i, _index(j - 1, cols, wrap)], tmp[i, j],
                            tmp[i, _index(j + 1, cols, wrap)])


@kernel
def _grow_rows(src, shift, wrap, dst):
    """``dst`` = max of ``src`` shifted by −shift, 0, +shift along the rows."""
    rows, cols = src.shape
    for i in prange(rows):
        a = _index(i - shift, rows, wrap)
        b = _index(i + shift, rows, wrap)
        for j in range(cols):
            dst[i, j] = max(src[a, j], src[i, j], src[b, j])


@kernel
def _grow_cols_and_bound(src, shift, wrap, heights, dist, dst, out):
    """``dst`` = max of ``src`` shifted along the columns; narrow ``out`` by ``dist``/rise."""
    rows, cols = src.shape
    lo = min(shift, cols)
    hi = max(cols - shift, lo)
    for i in prange(rows):
        for j in range(cols):
            if lo <= j < hi:  # no wrap or clamp needed: no index arithmetic per texel
                m = max(src[i, j - shift], src[i, j], src[i, j + shift])
            else:
                m = max(src[i, _index(j - shift, cols, wrap)], src[i, j],
                        src[i, _index(j + shift, cols, wrap)])
            dst[i, j] = m
            rise = np.float64(m) - np.float64(heights[i, j])
            if rise > 0.0 and dist < out[i, j] * rise:
                out[i, j] = dist / rise


def ring_widths(size: int) -> list[int]:
    """The half-widths ``r_k`` of the squares whose rings bound the cones, up to ``size``.

    Up to :data:`NEAR_RADIUS` (where the rule is applied exactly) they double (0, 1, 3); then
    each is :data:`RING_GROWTH` times the last, rounded down, at least one more and at most
    ``2r + 1`` (the most three shifted copies of a square reach).
    """
    widths = [0]
    while widths[-1] < size:
        r = widths[-1]
        grown = 2 * r + 1 if r < NEAR_RADIUS else math.floor(RING_GROWTH * r)
        widths.append(min(2 * r + 1, max(r + 1, grown)))
    return widths


def _build(field: HeightField, kind: Kind, progress: bool) -> np.ndarray:
    heights = np.ascontiguousarray(field.heights, dtype=np.float32)
    rows, cols = heights.shape
    wrap = field.wrap
    du, dv = 1.0 / cols, 1.0 / rows
    texel = min(du, dv)  # a texel step in either axis is at least this long
    cap = RELAXED_MAX_RATIO if kind == "relaxed" else math.inf
    # float32 throughout: rounding to nearest is monotone, so keeping the running minimum in
    # float32 gives the same map as keeping it in float64 and rounding once at the end
    out = np.full((rows, cols), cap, dtype=np.float32)
    widths = ring_widths(max(rows, cols))
    with LazyProgress(f"{kind} cone map", len(widths) + 1, enabled=progress) as bar:
        square = heights.copy()  # max over the square of half-width r around each texel
        tmp = np.empty_like(square)
        grown = np.empty_like(square)
        for r, wider in itertools.pairwise(widths):
            # everything outside the square of half-width r is at least r + 1 texels away
            dist = (r + 1) * texel if r >= NEAR_RADIUS else math.inf
            _grow_rows(square, wider - r, wrap, tmp)
            _grow_cols_and_bound(tmp, wider - r, wrap, heights, dist, grown, out)
            square, grown = grown, square
            bar.advance()
        di, dj, dist_near = _near_offsets(NEAR_RADIUS, du, dv)
        _near(heights, wrap, NEAR_RADIUS, di, dj, dist_near, float(heights.max()),
              kind == "relaxed", out)
        bar.advance()
        if kind == "relaxed":
            # read bilinearly (the `cone` peer): each texel's cone narrowed to its 3×3 minimum
            cones = np.empty((rows, cols), dtype=np.float32)
            _min3(out, wrap, cones)
        else:
            # each texel's own cone (the reader takes what a point needs, above), narrowed for
            # the bilinear surface between texels
            # the bilinear surface between texels, and no wider than its steepest rise from the
            # texel into its own cells
            cones = np.minimum(out * np.float32(TEXEL_MARGIN), apex_bound(heights, wrap))
        bar.advance()
    return cones


def apex_bound(heights: np.ndarray, wrap: bool) -> np.ndarray:
    """The widest cone the bilinear surface allows at each texel's apex: 1 / its steepest rise
    from the texel into one of its four cells.

    In the cell that has the texel as a corner, with the two neighbours along its edges higher
    by ``a`` and ``b`` (per texel), the patch leaves the texel at the gradient ``(a, b)``: it
    rises ``√(a² + b²)`` per texel in the steepest direction into the cell (``a``, ``b`` taken
    as 0 where they fall), faster than toward any texel where the diagonal texel rises no
    more than the two (a low texel in the corner of a wall grid: 0.85 of the step per texel
    along the diagonal, against 0.60 toward each neighbour). A cone wider than the inverse of
    that rise holds a sliver of the patch at its apex, which the texel-by-texel rule and the
    5 % margin do not exclude.

    Returns
    -------
    (H, W) float32
        Cone ratios (horizontal texture units per unit of normalised height), ``inf`` where
        nothing rises into any of the four cells.
    """
    heights = frozen(np.ascontiguousarray(heights, dtype=np.float32))
    out = np.empty(heights.shape, dtype=np.float32)
    _apex(heights, wrap, out)
    return out


@kernel
def _apex(heights, wrap, out):
    rows, cols = heights.shape
    for i in prange(rows):
        # a clamped field's edge texel repeats: nothing rises past it
        up = _index(i - 1, rows, wrap)
        down = _index(i + 1, rows, wrap)
        for j in range(cols):
            left = _index(j - 1, cols, wrap)
            right = _index(j + 1, cols, wrap)
            h = np.float64(heights[i, j])
            # the steepest of the four cells' gradients at the texel: the larger rise along
            # each axis (per uv unit) makes the steepest pair
            rise_u = max(heights[i, left], heights[i, right], h) - h
            rise_v = max(heights[up, j], heights[down, j], h) - h
            steepest = math.hypot(rise_u * cols, rise_v * rows)
            out[i, j] = 1.0 / steepest if steepest > 0.0 else math.inf


def _check_kind(kind: str) -> None:
    if kind not in ("conservative", "relaxed"):
        raise ValueError(f"cone map kind must be 'conservative' or 'relaxed', got {kind!r}")


def build_cone_map(field: HeightField, kind: Kind = "conservative", *,
                   progress: bool = False) -> np.ndarray:
    """The cone map of ``field`` (uncached; prefer :func:`cone_map`).

    Parameters
    ----------
    field : HeightField
        The height field (its addressing decides whether rays wrap around the tile).
    kind : {"conservative", "relaxed"}
        No relief inside a cone, or at most one crossing per step (module docstring).
    progress : bool
        Show a progress bar on stderr when the build lasts more than a second.

    Returns
    -------
    (H, W) float32 array
        Cone ratios ``c`` (horizontal texture units per unit of normalised height); ``inf``
        where nothing in the tile rises above the texel (conservative only).
    """
    _check_kind(kind)
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    return _build(field, kind, progress)


@kernel
def _brute(heights, wrap, relaxed, cap, out):
    rows, cols = heights.shape
    for p in prange(rows * cols):
        i = p // cols
        j = p - i * cols
        h_p = np.float64(heights[i, j])
        best = cap
        for qi in range(rows):
            for qj in range(cols):
                di = qi - i
                dj = qj - j
                if wrap:  # the nearest image of q on the tiling plane
                    di = di - rows * round(di / rows)
                    dj = dj - cols * round(dj / cols)
                rise = np.float64(heights[qi, qj]) - h_p
                if rise <= 0.0:
                    continue
                dist = math.hypot(di / rows, dj / cols)
                if dist >= best * rise:
                    continue
                if not relaxed or _is_ridge(heights, wrap, i, j, di, dj):
                    best = dist / rise
        out[i, j] = best


def cone_map_brute(field: HeightField, kind: Kind = "conservative") -> np.ndarray:
    """The cone map by the rule applied to every pair of texels (O(N⁴); for tests).

    On a tiling field each texel is paired with the nearest image of every other texel, which is
    all :func:`build_cone_map` can see within its hierarchy's reach of half a tile.
    """
    _check_kind(kind)
    heights = np.ascontiguousarray(field.heights, dtype=np.float32)
    out = np.empty(field.shape, dtype=np.float64)
    cap = RELAXED_MAX_RATIO if kind == "relaxed" else math.inf
    _brute(heights, field.wrap, kind == "relaxed", cap, out)
    if kind == "conservative":
        return np.minimum((out * TEXEL_MARGIN).astype(np.float32), apex_bound(heights, field.wrap))
    # the relaxed map's 3×3 minimum by an independent implementation
    return ndimage.minimum_filter(out, size=3, mode="wrap" if field.wrap else "nearest").astype(
        np.float32)


def cache_dir() -> Path:
    """Where cone maps are cached: ``$XDG_CACHE_HOME/reliefkit/conemaps`` (``~/.cache`` default)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "reliefkit" / "conemaps"


def cone_map(field: HeightField, kind: Kind = "conservative", *, cache: bool = True,
             progress: bool = True) -> tuple[np.ndarray, Precompute]:
    """The field's cone map, loaded from the disk cache or built (and cached).

    Parameters
    ----------
    field : HeightField
        The height field; its ``content_hash`` is the cache key.
    kind : {"conservative", "relaxed"}
        Which cone map (module docstring).
    cache : bool
        Read and write the cache (an unwritable cache is skipped, not an error).
    progress : bool
        Show a progress bar on stderr when the build lasts more than a second.

    Returns
    -------
    cones : (H, W) float32 array
        Cone ratios (:func:`build_cone_map`).
    precompute : Precompute
        Build (or load) time, bytes (float32, as built), and whether it came from the cache.

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> from reliefkit.materials.conemap import cone_map
    >>> cones, info = cone_map(rk.HeightField(np.full((4, 4), 0.5)), "relaxed", cache=False)
    >>> float(cones.max()), info.cached
    (1.0, False)
    """
    _check_kind(kind)
    start = time.perf_counter()
    name = f"{kind} cone map"
    path = cache_dir() / f"{field.content_hash}-{kind}-v{VERSION}.npy"
    if cache and path.is_file():
        try:
            cones = np.load(path, allow_pickle=False)
        except (OSError, ValueError):
            cones = None  # a damaged cache entry is rebuilt below
        if cones is not None and cones.shape == field.shape and cones.dtype == np.float32:
            return cones, Precompute(name, time.perf_counter() - start, int(cones.nbytes),
                                     cached=True)
    cones = build_cone_map(field, kind, progress=progress)
    if cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(path) as tmp:
                np.save(tmp, cones)
        except OSError:
            pass  # a read-only cache costs a rebuild next time, nothing else
    return cones, Precompute(name, time.perf_counter() - start, int(cones.nbytes))


def encode_ratio(cones: np.ndarray) -> np.ndarray:
    """Cone ratios as ``g = c/(1 + c)`` in [0, 1] (``inf`` → 1), for a unorm channel.

    The map is monotone, so rounding ``g`` down (``maps.quantize(g, …, "down")``) never widens a
    cone; decode with :func:`decode_ratio`.
    """
    c = np.asarray(cones, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        g = np.where(np.isinf(c), 1.0, c / (1.0 + c))
    return g


def decode_ratio(g: np.ndarray) -> np.ndarray:
    """The cone ratio ``c = g/(1 − g)`` of an encoded value (1 → inf)."""
    g = np.asarray(g, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return np.where(g >= 1.0, np.inf, g / (1.0 - g))


@kernel
def _pack(heights, cones, encode, cap, out):
    rows, cols = heights.shape
    top = 65535.0
    for i in prange(rows):
        for j in range(cols):
            out[i, j, 0] = np.float32(math.floor(np.float64(heights[i, j]) * top + 0.5) / top)
            c = np.float64(cones[i, j])
            if encode:
                g = 1.0 if c == math.inf else c / (1.0 + c)
            else:
                g = min(c / cap, 1.0)
            code = math.floor(g * top)
            value = np.float32(code / top)
            if np.float64(value) > g:  # float32 rounding crossed g: one code lower
                value = np.float32((code - 1.0) / top)
            out[i, j, 1] = value


def pack_rg16(heights: np.ndarray, cones: np.ndarray, *, encode: bool = True) -> np.ndarray:
    """Heights and cone ratios as the RG16 map a shader reads, values exactly on 16-bit codes.

    R: the height rounded to the nearest code; G: the cone rounded down (never wider), as
    ``g = c/(1 + c)`` (``encode``, :func:`encode_ratio`) or as ``c / RELAXED_MAX_RATIO``. The same
    values as :func:`reliefkit.materials.maps.quantize` gives, in one parallel pass.

    Returns
    -------
    (H, W, 2) float32
    """
    heights = frozen(heights)
    cones = frozen(cones)
    if heights.shape != cones.shape or heights.ndim != 2:
        raise ValueError(f"heights {heights.shape} and cones {cones.shape} must be one 2-D shape")
    out = np.empty((*heights.shape, 2), dtype=np.float32)
    _pack(heights, cones, encode, RELAXED_MAX_RATIO, out)
    return out
