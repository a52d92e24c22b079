"""``qdm``: quadtree displacement mapping — a descent on the max mip, then a short refinement.

Drobot's traversal on the max mip (:mod:`reliefkit.materials.maxmip`), from its coarsest level
(the 1×1 global maximum), the ray going down from the top of the relief volume. At each step
it reads the max ``M`` of the node over its position:

- the ray above ``M``: it moves down to ``M``'s height, or to the node's boundary if it leaves
  the node first; in the first case it goes down one level, in the second it stays at the level
  (the published base variant never goes up again);
- the ray at or below ``M``: it goes down one level.

Drobot's quadtree holds point-sampled heights, where reaching level 0 is the hit. Here level 0
holds the max of each cell's bilinear patch, so the ray at or below it is a candidate only: the
height under the ray where it leaves the cell is read (one fetch), and if the ray is under the
surface there the cell brackets the crossing, refined by ``refinement_steps`` bisections
(10 by default); otherwise the ray passed over the patch and the descent goes on from the cell's
exit, at level 0. The result is the final bracket's point under the surface (``converged``);
where ``max_iterations`` (64 by default) ends the descent first, the ray is still above the
surface (``converged`` false, ``t`` where it stopped). Every skip is conservative (a node's value
is never below the field in its footprint); a crossing can be missed only where the ray dips
under a patch and leaves the cell above it again.

Defaults: the GLSL port of Drobot's sample (FlightGear) caps the descent at 64 iterations
(``gIterationCap``, for 1024² maps) and defines 10 binary-search steps (``BINARY_SEARCH_COUNT``);
its QDM path then smooths the point-sampled hit with two bilinear reads, which the bisection of
the bracket replaces here.

Fetch rule (DESIGN §2): each node read is one fetch, each height read (the candidate's test,
each bisection) one more. ``iterations`` counts descent steps and bisections. The max mip is
built once per height field and reported as precomputation. The reference plane is ignored.

With ``silhouettes`` (:mod:`reliefkit.methods._silhouette`) the descent follows the bent ray of a
curved surface over ``[t_lo, t_max]``: the ray comes down to a node's max where the bent ray
does (:func:`~reliefkit.methods._silhouette.plane_crossing`; one that turns above it leaves the
node), a node's exit is at least ``t_lo``, and the cell test and the bisections take the gap
against the bent ray height (at ``t_lo``, where the ray reaches the bottom of the volume, the
point is under the surface by definition). A ray that goes past ``t_lo`` where it leaves through
the top has missed.

References
----------
Drobot, M. (2010). Quadtree displacement mapping with height blending. In W. Engel (ed.),
GPU Pro, pp. 117–148. A K Peters. (Also ShaderX 8 sample code, QDM.cgfx.)
"""

from __future__ import annotations

import numpy as np

from .._numba import frozen, kernel, prange
from ..materials.maxmip import max_mip, node_max
from ..materials.sampling import bilinear
from ._quadtree import columns, locate, node_exit, routine
from ._silhouette import SILHOUETTES, bent_gap, plane_crossing, ray_height, ray_volume
from ._walk import _axis_step, _exit_t
from .registry import Method, Param, register


@routine
def qdm_ray(heights, wrap, data, offsets, rows, cols, p0u, p0v, vu, vv, vh, s,
            max_iterations, refinement_steps, q, silhouettes):
    """One ray: ``(t, fetches, iterations, converged, hit)`` (see the module docstring)."""
    t_max = s / vh
    # where the ray leaves the volume (its bottom on a flat surface) and its bend
    t_end, bottom, q = ray_volume(vh, s, t_max, q, silhouettes)
    sx = _axis_step(vu, cols[0], t_max)
    sy = _axis_step(vv, rows[0], t_max)
    t = t_max
    ci, cj = locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv)
    level = rows.shape[0] - 1
    steps = 0
    fetches = 0
    while steps < max_iterations:
        steps += 1
        fetches += 1
        plane = plane_crossing(node_max(data, offsets, rows, cols, level, ci, cj, wrap), vh, s,
                               t_max, q)
        if plane < t:
            leave = node_exit(rows, cols, level, ci, cj, sx, sy, wrap, p0u, p0v, vu, vv, t_end)
            if leave > plane:
                # it leaves the node before coming down to its max: the next node, same level
                if leave <= t_end and not bottom:
                    return t_end, fetches, steps, False, False  # out through the top
                t = leave
                ci, cj = locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv)
                continue
            t = plane
            ci, cj = locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv)
        if level > 0:
            level -= 1
            continue
        # at or under a cell's max: is the ray under the surface where it leaves the cell?
        ex = _exit_t(cj, sx, cols[0], wrap, p0u, vu)
        ey = _exit_t(ci, sy, rows[0], wrap, p0v, vv)
        t_lo = min(max(ex, ey, t_end), t)
        fetches += 1
        h = bilinear(heights, wrap, p0u + t_lo * vu, p0v + t_lo * vv)
        # the bottom of the volume is under the surface by definition (s·h ≥ 0)
        z = 0.0 if (t_lo <= t_end and bottom) else ray_height(t_lo, vh, t_max, q)
        if s * h - z >= 0.0:
            t_hi = t
            for _ in range(refinement_steps):
                mid = 0.5 * (t_lo + t_hi)
                fetches += 1
                steps += 1
                h = bilinear(heights, wrap, p0u + mid * vu, p0v + mid * vv)
                if bent_gap(h, mid, vh, t_max, q, s) >= 0.0:
                    t_lo = mid
                else:
                    t_hi = mid
            return t_lo, fetches, steps, True, True
        if t_lo <= t_end:
            return t_end, fetches, steps, False, False  # out through the top of the volume
        if ex >= t_lo:
            cj += sx
        if ey >= t_lo:
            ci += sy
        t = t_lo
    return t, fetches, steps, False, True


@kernel
def _qdm(heights, wrap, data, offsets, rows, cols, p0u, p0v, vu, vv, vh, s, max_iterations,
         refinement_steps, bend, silhouettes, t_out, fetches, iterations, converged, hit):
    for k in prange(p0u.shape[0]):
        t, count, steps, found, inside = qdm_ray(heights, wrap, data, offsets, rows, cols,
                                                 p0u[k], p0v[k], vu[k], vv[k], vh[k], s,
                                                 max_iterations, refinement_steps, bend[k],
                                                 silhouettes)
        t_out[k] = t
        fetches[k] = count
        iterations[k] = steps
        converged[k] = found
        hit[k] = inside


def _prepare(field, *, max_iterations, refinement_steps):
    mip, cached = max_mip(field)
    return mip, mip.precompute(cached)


def _textures(field, mip):
    return (mip.texture(),)


def _kernel(field, rays, mip, *, max_iterations, refinement_steps, silhouettes):
    p0u, p0v, vu, vv, vh = columns(rays)
    n = p0u.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    _qdm(field.heights, field.wrap, frozen(mip.data), frozen(mip.offsets), frozen(mip.rows),
         frozen(mip.cols), p0u, p0v, vu, vv, vh, rays.scale, max_iterations, refinement_steps,
         rays.bend_column(), silhouettes, t, fetches, iterations, converged, hit)
    if silhouettes:
        return t, fetches, iterations, converged, hit
    return t, fetches, iterations, converged


register(Method(
    name="qdm",
    kind="peer",
    summary="quadtree displacement mapping: descent on a max mip (64 iterations at most), then "
            "bisection of the bracketing cell (10 steps)",
    reference="Drobot 2010 (GPU Pro / ShaderX 8)",
    params=(
        Param("max_iterations", 64, "descent steps at most (one node read each, one more "
              "height read where a cell is tested)", minimum=1, maximum=4096),
        Param("refinement_steps", 10, "bisections of the bracketing cell, one fetch each",
              minimum=0, maximum=64),
        SILHOUETTES,
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
))
