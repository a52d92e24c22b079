"""The cell walk of ``exact``: the eye ray against the bilinear relief, one cell at a time.

Within one texel cell the bilinear patch along a straight ray is a quadratic in ``t``; the walk
goes down the ray from a start point known to lie above the surface, skips empty space with the
min–max pyramid and solves each cell's quadratic for its largest root. ``exact`` walks every ray
from the top of the relief; ``iterative_robust`` hands a ray over to it where its cone steps
become short. See :mod:`reliefkit.methods.exact` for the algorithm and its references.

The cell solve also takes the bend ``q`` of a curved reference surface (the ``silhouettes``
option, :mod:`reliefkit.methods._silhouette`): the bent ray's height ``t·V_h + q·(t_max − t)²`` is
itself a quadratic in ``t``, so the cell's equation stays a quadratic, solved the same way
(``maxmip`` and ``iterative_robust`` use it; with ``q = 0`` nothing changes).
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import device, njit
from ..materials.pyramid import window_max, window_radius
from ..materials.sampling import texel_index

# Along an axis that the whole ray crosses by less than this many cells, the ray is taken to
# stay in one column of cells (a boundary there would be crossed in a sliver of t; the patch is
# continuous across it, so the error is of the same size).
_STATIONARY_CELLS = 1e-9


def _routine(fn):
    """Compile one of the larger per-ray routines once, to be called rather than inlined by
    numba into every caller (IR-level inlining made the compile several times slower)."""
    return njit(cache=True, nogil=True, fastmath=False)(fn)


@device
def _axis_step(velocity, n, t_max):
    """Cell index change per crossing as t decreases: −1, +1 or 0 (the axis does not move)."""
    if abs(velocity) * n * t_max < _STATIONARY_CELLS:
        return 0
    return -1 if velocity > 0.0 else 1


@device
def _boundary_t(b, n, p0, velocity):
    """The t at which the shifted coordinate ``(p0 + t·velocity)·n − 0.5`` equals ``b``."""
    return ((b + 0.5) / n - p0) / velocity


@device
def _exit_t(c, step, n, wrap, p0, velocity):
    """The t at which the ray, going down, leaves cell ``c`` along this axis (−1: never).

    On a clamped field the cells −1 and n − 1 reach to infinity: beyond the edge texel centres
    the field does not change along the axis, so a ray off the grid crosses no boundaries there.
    """
    if step == 0:
        return -1.0
    if step > 0:
        if not wrap and c >= n - 1:
            return -1.0
        return _boundary_t(c + 1, n, p0, velocity)
    if not wrap and c <= -1:
        return -1.0
    return _boundary_t(c, n, p0, velocity)


@device
def _entry_t(c, step, n, wrap, p0, velocity):
    """The t at which the ray, going down, enters cell ``c`` along this axis (inf: never)."""
    if step == 0:
        return math.inf
    if step > 0:
        if not wrap and c <= -1:
            return math.inf
        return _boundary_t(c, n, p0, velocity)
    if not wrap and c >= n - 1:
        return math.inf
    return _boundary_t(c + 1, n, p0, velocity)


@device
def _clamp_cell(c, n, wrap):
    """Cell index on the walk's grid: any integer on a wrapping field, −1 … n − 1 when clamped."""
    if wrap:
        return c
    return min(max(c, np.int64(-1)), np.int64(n - 1))


@device
def _locate(t, step, n, wrap, p0, velocity):
    """The cell that the ray occupies just below ``t`` along one axis.

    The same boundary formula as :func:`_exit_t` decides, so the walk never re-enters a cell it
    has left (the formula is monotone in the boundary index).
    """
    c = _clamp_cell(np.int64(math.floor((p0 + t * velocity) * n - 0.5)), n, wrap)
    if step == 0:
        return c
    while _exit_t(c, step, n, wrap, p0, velocity) >= t:
        c += step
    while _entry_t(c, step, n, wrap, p0, velocity) < t:
        c -= step
    return c


@device
def _poly(c0, c1, c2, tau):
    return c0 + tau * (c1 + tau * c2)


@_routine
def _root_in(lo, hi, c0, c1, c2):
    """The root of ``c0 + c1·τ + c2·τ²`` on ``[lo, hi]`` where it is monotone, f(lo) ≥ 0 > f(hi)."""
    if c2 == 0.0:
        r = -c0 / c1
    else:
        disc = max(c1 * c1 - 4.0 * c0 * c2, 0.0)
        # Both roots without cancellation: q = −(c1 + sign(c1)·√D)/2, roots q/c2 and c0/q.
        q = -0.5 * (c1 + math.copysign(math.sqrt(disc), c1))
        r = 0.5 * (lo + hi)
        best = math.inf
        r1 = q / c2
        d1 = max(lo - r1, r1 - hi, 0.0)
        if d1 < best:
            best = d1
            r = r1
        if q != 0.0:
            r2 = c0 / q
            d2 = max(lo - r2, r2 - hi, 0.0)
            if d2 < best:
                r = r2
    if not (r >= lo):  # also catches NaN
        r = lo
    if r > hi:
        r = hi
    # Polish against the bracket: each Newton step that would leave it is a bisection instead.
    for _ in range(6):
        fr = _poly(c0, c1, c2, r)
        if fr >= 0.0:
            lo = r
        else:
            hi = r
        slope = c1 + 2.0 * c2 * r
        nxt = r - fr / slope if slope != 0.0 else 0.5 * (lo + hi)
        if not (lo <= nxt <= hi):
            nxt = 0.5 * (lo + hi)
        if nxt == r:
            break
        r = nxt
    return r


@_routine
def _cell_poly(heights, wrap, ci, cj, t_hi, p0u, p0v, vu, vv, vh, s, q, t_max):
    """The patch of cell ``(ci, cj)`` against the ray about ``t_hi``: ``(c0, c1, c2)``.

    ``f(t_hi + τ) = c0 + c1·τ + c2·τ²`` is the bilinear height of the cell's patch (extended
    past the cell where τ leaves it) less the ray height, both in units of the scale. ``q`` is
    the ray's bend (0 on a flat surface): f is then taken against the bent ray height
    ``t·V_h + q·(t_max − t)²``.
    """
    rows, cols = heights.shape
    i0 = texel_index(ci, rows, wrap)
    i1 = texel_index(ci + 1, rows, wrap)
    j0 = texel_index(cj, cols, wrap)
    j1 = texel_index(cj + 1, cols, wrap)
    h00 = np.float64(heights[i0, j0])
    h01 = np.float64(heights[i0, j1])
    h10 = np.float64(heights[i1, j0])
    h11 = np.float64(heights[i1, j1])
    # Local coordinates in the cell at t_hi, and their rates: fx = px + bx·τ, τ = t − t_hi.
    px = (p0u + t_hi * vu) * cols - 0.5 - cj
    py = (p0v + t_hi * vv) * rows - 0.5 - ci
    bx = vu * cols
    by = vv * rows
    a = h01 - h00
    b = h10 - h00
    c = h00 - h01 - h10 + h11
    c0 = s * (h00 + a * px + b * py + c * px * py) - t_hi * vh
    c1 = s * (a * bx + b * by + c * (px * by + py * bx)) - vh
    c2 = s * c * bx * by
    if q != 0.0:
        # −q·(T − τ)², T = t_max − t_hi: the bent ray's extra height, a quadratic in τ too
        big_t = t_max - t_hi
        c0 -= q * big_t * big_t
        c1 += 2.0 * q * big_t
        c2 -= q
    return c0, c1, c2


@_routine
def _solve_cell(heights, wrap, ci, cj, t_lo, t_hi, p0u, p0v, vu, vv, vh, s, q, t_max):
    """Largest root of f on ``[t_lo, t_hi]`` inside cell ``(ci, cj)``; ``(found, t)``.

    f is :func:`_cell_poly`'s (``q`` the ray's bend).
    """
    c0, c1, c2 = _cell_poly(heights, wrap, ci, cj, t_hi, p0u, p0v, vu, vv, vh, s, q, t_max)
    if c0 >= 0.0:
        return True, t_hi
    lo = t_lo - t_hi
    hi = 0.0
    # Split at the extremum: the upper monotone piece first (larger t is nearer the eye).
    if c2 != 0.0:
        star = -c1 / (2.0 * c2)
        if lo < star < hi:
            if _poly(c0, c1, c2, star) >= 0.0:
                return True, t_hi + _root_in(star, hi, c0, c1, c2)
            hi = star
    if _poly(c0, c1, c2, lo) >= 0.0:
        return True, t_hi + _root_in(lo, hi, c0, c1, c2)
    return False, t_lo


@_routine
def trace_ray(heights, wrap, maxima, use_pyramid, p0u, p0v, vu, vv, vh, s, t_start, start_level):
    """The largest ``t ≤ min(t_start, t_max)`` with ``f(t) ≥ 0`` on one ray, walking down.

    Parameters
    ----------
    heights, wrap
        The field's texels and addressing (``HeightField.heights``, ``HeightField.wrap``).
    maxima, use_pyramid
        ``MinMaxPyramid.maxima`` of the same field; without the pyramid every cell is solved.
    p0u, p0v, vu, vv, vh, s
        ``P0``, the unit view vector and the scale (DESIGN §2).
    t_start
        Where the walk begins: ``≥ t_max`` (``inf``) walks the whole ray from the top of the
        relief, as ``exact`` does. A smaller value gives the visible point only when no
        crossing lies above it — a caller that knows ``f < 0`` on ``(t_start, t_max]`` hands
        over there (``iterative_robust`` does); if ``f(t_start) ≥ 0`` it is returned as is.
    start_level
        < 0: read the global maximum first, then start at the level whose window covers the
        rest of the ray; otherwise start at that level (capped at the highest useful one).

    Returns
    -------
    t, steps, cells, finished
        The root, the fetches made (pyramid reads + patch reads, DESIGN §2), the patch reads
        alone, and false only if the walk hit its safety bound (not seen in any test).
    """
    rows, cols = heights.shape
    t_max = s / vh
    sx = _axis_step(vu, cols, t_max)
    sy = _axis_step(vv, rows, t_max)
    # A bound the walk cannot reach (each step leaves a cell or changes level), against a hang.
    top = maxima.shape[0] - 1 if use_pyramid else 0
    crossings = t_max * (abs(vu) * cols + abs(vv) * rows) + 4.0
    limit = np.int64(min(4.0 * (top + 2) * crossings + 64.0, 2.0**62))
    t_hi = min(t_max, t_start)
    steps = np.int64(0)
    cells = np.int64(0)
    if use_pyramid and start_level < 0:
        # The top level is the global max: the ray is above the surface until it comes down to it.
        steps += 1
        t_hi = min(t_hi, s * window_max(maxima, top, 0, 0, wrap) / vh)
        if t_hi <= 0.0:
            return 0.0, steps, cells, True
    cj = _locate(t_hi, sx, cols, wrap, p0u, vu)
    ci = _locate(t_hi, sy, rows, wrap, p0v, vv)
    # After that first read the top level can tell nothing new: the walk climbs to top − 1 at most.
    highest = max(top - 1, 0)
    if start_level < 0:
        # A window wider than the rest of the ray can only be higher: start at the level whose
        # radius first covers the cells left to cross.
        left = t_hi * max(abs(vu) * cols, abs(vv) * rows)
        level = 0
        while level < highest and window_radius(level) < left:
            level += 1
    else:
        level = min(start_level, highest)
    skipped = 0  # whole windows skipped in a row at this level
    while steps < limit:
        steps += 1
        if level > 0:
            # One read of a min–max level: is the ray above this window's maximum?
            plane = s * window_max(maxima, level, ci, cj, wrap) / vh
            r = window_radius(level)
            leave = max(_exit_t(_clamp_cell(cj + r * sx, cols, wrap), sx, cols, wrap, p0u, vu),
                        _exit_t(_clamp_cell(ci + r * sy, rows, wrap), sy, rows, wrap, p0v, vv),
                        0.0)
            t_new = max(leave, plane)
            if t_new < t_hi:
                if t_new <= 0.0:
                    # Above the surface on (0, t_hi]; f(0) = s·h(P0) ≥ 0, so P0 is the hit.
                    return 0.0, steps, cells, True
                t_hi = t_new
                cj = _locate(t_hi, sx, cols, wrap, p0u, vu)
                ci = _locate(t_hi, sy, rows, wrap, p0v, vv)
                if leave < plane:
                    # It came down to this window's max inside the window: look closer.
                    skipped = 0
                    level -= 1
                else:
                    # Climb after two whole windows in a row: one alone is often followed by
                    # higher ground that a wider window would include (measured: ~15 % fewer
                    # fetches at 60–80° than climbing after each).
                    skipped += 1
                    if skipped == 2:
                        skipped = 0
                        level = min(level + 1, highest)
            else:
                # The ray is already under this window's max; two levels down where they exist.
                skipped = 0
                level = level - 2 if level >= 3 else level - 1
            continue
        # One bilinear patch read: the cell's quadratic on [t_lo, t_hi].
        cells += 1
        ex = _exit_t(cj, sx, cols, wrap, p0u, vu)
        ey = _exit_t(ci, sy, rows, wrap, p0v, vv)
        t_lo = min(max(ex, ey, 0.0), t_hi)
        found, t = _solve_cell(heights, wrap, ci, cj, t_lo, t_hi, p0u, p0v, vu, vv, vh, s, 0.0,
                               t_max)
        if found:
            return min(max(t, 0.0), t_max), steps, cells, True
        if t_lo <= 0.0:
            # f(0) = s·h(P0) ≥ 0: only rounding can hide the crossing at P0 itself.
            return 0.0, steps, cells, True
        if ex >= t_lo:
            cj += sx
        if ey >= t_lo:
            ci += sy
        t_hi = t_lo
        level = min(1, highest)
        skipped = 0
    return t_hi, steps, cells, False


@_routine
def solve_segment(heights, wrap, p0u, p0v, vu, vv, vh, s, t_hi, t_lo, max_cells, q):
    """The largest root on ``[t_lo, t_hi]``, solving each cell the segment crosses, top down.

    Returns ``(found, t, cells)``: ``found`` false means ``f < 0`` on the whole segment (as far
    as ``max_cells`` patch reads reach; ``t`` is then where the reads stopped). ``q`` is the
    ray's bend (0: the straight ray).
    """
    rows, cols = heights.shape
    t_max = s / vh
    sx = _axis_step(vu, cols, t_max)
    sy = _axis_step(vv, rows, t_max)
    cj = _locate(t_hi, sx, cols, wrap, p0u, vu)
    ci = _locate(t_hi, sy, rows, wrap, p0v, vv)
    cells = 0
    while cells < max_cells:
        cells += 1
        ex = _exit_t(cj, sx, cols, wrap, p0u, vu)
        ey = _exit_t(ci, sy, rows, wrap, p0v, vv)
        lo = min(max(ex, ey, t_lo), t_hi)
        found, t = _solve_cell(heights, wrap, ci, cj, lo, t_hi, p0u, p0v, vu, vv, vh, s, q,
                               t_max)
        if found:
            return True, t, cells
        if lo <= t_lo:
            return False, t_lo, cells
        if ex >= lo:
            cj += sx
        if ey >= lo:
            ci += sy
        t_hi = lo
    return False, t_hi, cells
