"""``maxmip``: maximum mipmaps — hierarchical stepping on a max mip, the exact patch at the end.

The ray goes down from the top of the relief volume through the nodes of the max mip
(:mod:`reliefkit.materials.maxmip`), starting at its coarsest level (the 1×1 global maximum), as
Tevs, Ihrke and Seidel traverse it. At each step it reads the max ``M`` of the node over its
position and compares the ray with it where the ray leaves the node (the lowest point of the ray
inside it):

- above ``M`` there: the ray skips the node, to its exit, and goes up one level when the node it
  enters lies under another parent;
- at or below ``M``: the ray comes down to ``M`` (if it was above) and goes down one level;
- at level 0 the node is one cell: its bilinear patch is read and intersected exactly (the
  per-cell quadratic of ``exact``, :func:`reliefkit.methods._walk._solve_cell`); a root ends the
  walk, a patch the ray passes over is skipped like a node.

Every skip is conservative (a node's value is never below the field in its footprint), so the
first root found is the visible crossing, the one ``exact`` finds. ``max_iterations`` caps the
steps; the published traversal has no cap, so the default (4096, the maximum) never binds on the
built-in materials. Where the cap ends the walk, the ray is still above the surface there
(``converged`` false, ``t`` where it stopped).

Fetch rule (DESIGN §2): each node read is one fetch, and so is each patch read (the four texels
of a cell, one gather); ``iterations`` counts the same steps. At level 0 the patch is read in
place of its node (the patch's max is its corners', so the node would tell nothing more). The
max mip is built once per height field and reported as precomputation. The reference plane is
ignored: the walk spans the relief volume from ``P0``.

With ``silhouettes`` (:mod:`reliefkit.methods._silhouette`) the walk follows the bent ray of a
curved surface over ``[t_lo, t_max]``: a node's max is compared where the bent ray comes down to
it (:func:`~reliefkit.methods._silhouette.plane_crossing`; a ray that turns above it skips the
node), a node's exit is at least ``t_lo``, and the cell's quadratic takes the bend. Where the ray
reaches the bottom of the volume the point there is the hit (the flat walk's ``t = 0``); where it
leaves through the top, skipping past ``t_lo`` or a last cell with no root is a miss. Every skip
stays conservative, so the first root found is the bent ray's visible crossing.

References
----------
Tevs, A., Ihrke, I., Seidel, H.-P. (2008). Maximum mipmaps for fast, accurate, and scalable
dynamic height field rendering. I3D 2008, pp. 183–190.
"""

from __future__ import annotations

import numpy as np

from .._numba import frozen, kernel, prange
from ..materials.maxmip import max_mip, node_max
from ._quadtree import columns, locate, node_exit, routine, same_node
from ._silhouette import SILHOUETTES, plane_crossing, ray_volume
from ._walk import _axis_step, _exit_t, _solve_cell
from .registry import Method, Param, register

#: the most steps a ray may be given
MAX_ITERATIONS = 4096


@routine
def maxmip_ray(heights, wrap, data, offsets, rows, cols, p0u, p0v, vu, vv, vh, s,
               max_iterations, q, silhouettes):
    """One ray's traversal: ``(t, steps, finished, hit)`` (see the module docstring)."""
    t_max = s / vh
    # where the ray leaves the volume (its bottom on a flat surface) and its bend
    t_end, bottom, q = ray_volume(vh, s, t_max, q, silhouettes)
    sx = _axis_step(vu, cols[0], t_max)
    sy = _axis_step(vv, rows[0], t_max)
    top = rows.shape[0] - 1
    highest = max(top - 1, 0)  # the top node covers everything: skipping it ends the ray
    t = t_max
    ci, cj = locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv)
    level = top
    steps = 0
    while steps < max_iterations:
        steps += 1
        if level > 0:
            plane = plane_crossing(node_max(data, offsets, rows, cols, level, ci, cj, wrap), vh,
                                   s, t_max, q)
            leave = node_exit(rows, cols, level, ci, cj, sx, sy, wrap, p0u, p0v, vu, vv, t_end)
            if leave > plane:
                # above the node's max all the way through it: skip to the next node
                if leave <= t_end and not bottom:
                    return t_end, steps, False, False  # out through the top of the volume
                ci_old, cj_old = ci, cj
                t = leave
                ci, cj = locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv)
                if level < highest and not same_node(rows, cols, level + 1, ci, cj, ci_old,
                                                     cj_old, wrap):
                    level += 1
            else:
                if plane < t:
                    t = plane
                    ci, cj = locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv)
                level -= 1
            continue
        ex = _exit_t(cj, sx, cols[0], wrap, p0u, vu)
        ey = _exit_t(ci, sy, rows[0], wrap, p0v, vv)
        t_lo = min(max(ex, ey, t_end), t)
        found, root = _solve_cell(heights, wrap, ci, cj, t_lo, t, p0u, p0v, vu, vv, vh, s, q,
                                  t_max)
        if found:
            return min(max(root, t_end), t_max), steps, True, True
        if t_lo <= t_end:
            # the bottom: f = s·h ≥ 0 there, only rounding hides a root; the top: a miss
            return t_end, steps, bottom, bottom
        ci_old, cj_old = ci, cj
        if ex >= t_lo:
            cj += sx
        if ey >= t_lo:
            ci += sy
        t = t_lo
        if highest >= 1 and not same_node(rows, cols, 1, ci, cj, ci_old, cj_old, wrap):
            level = 1
    return t, steps, False, True


@kernel
def _maxmip(heights, wrap, data, offsets, rows, cols, p0u, p0v, vu, vv, vh, s, max_iterations,
            bend, silhouettes, t_out, fetches, converged, hit):
    for k in prange(p0u.shape[0]):
        t, steps, finished, inside = maxmip_ray(heights, wrap, data, offsets, rows, cols, p0u[k],
                                                p0v[k], vu[k], vv[k], vh[k], s, max_iterations,
                                                bend[k], silhouettes)
        t_out[k] = t
        fetches[k] = steps
        converged[k] = finished
        hit[k] = inside


def _prepare(field, *, max_iterations):
    mip, cached = max_mip(field)
    return mip, mip.precompute(cached)


def _textures(field, mip):
    return (mip.texture(),)


def _kernel(field, rays, mip, *, max_iterations, silhouettes):
    p0u, p0v, vu, vv, vh = columns(rays)
    n = p0u.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    _maxmip(field.heights, field.wrap, frozen(mip.data), frozen(mip.offsets), frozen(mip.rows),
            frozen(mip.cols), p0u, p0v, vu, vv, vh, rays.scale, max_iterations,
            rays.bend_column(), silhouettes, t, fetches, converged, hit)
    if silhouettes:
        return t, fetches, fetches.copy(), converged, hit
    return t, fetches, fetches.copy(), converged


register(Method(
    name="maxmip",
    kind="peer",
    summary="maximum mipmaps: hierarchical stepping on a max mip from its coarsest level, the "
            "exact bilinear patch at the finest",
    reference="Tevs, Ihrke, Seidel 2008 (I3D)",
    params=(
        Param("max_iterations", MAX_ITERATIONS, "steps at most (node and patch reads, one fetch "
              "each); the published traversal has none, so the default never binds",
              minimum=1, maximum=MAX_ITERATIONS),
        SILHOUETTES,
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
))
