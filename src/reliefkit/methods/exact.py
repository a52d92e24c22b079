"""``exact``: the ground truth — the visible crossing of the eye ray with the bilinear relief.

The visible point is the largest ``t ∈ [0, t_max]`` with ``f(t) = s·h(P(t)) − t·V_h ≥ 0``
(DESIGN §2): the crossing nearest the eye. In shifted texel coordinates ``x = u·W − 0.5``,
``y = v·H − 0.5`` the height field is one bilinear patch per integer cell, and along a straight
ray both ``x`` and ``y`` are linear in ``t``, so on the stretch of ray inside one cell ``f`` is a
quadratic in ``t``. The walk starts at the top of the relief volume (``t = t_max``) and goes
down the ray toward ``P0``, cell by cell, solving each cell's quadratic for its largest root
in the cell's ``t`` interval (split at the quadratic's extremum into monotone pieces, so each
root is bracketed; closed-form root in the cancellation-free form, then safeguarded Newton
steps in float64). Empty space is skipped with the sliding-window min–max pyramid
(:mod:`reliefkit.materials.pyramid`): where the ray stays above a window's maximum it jumps to
where it leaves the window, or to where it comes down to the maximum's height, whichever is
first; the level goes up after two whole windows in a row were skipped and down otherwise.
The walk first comes down to the global maximum's height (one read of the top level). On a
clamped field the two edge cells of each axis reach to infinity (the field does not change
beyond the edge texel centres), so rays beside the grid cross no boundaries there.
:func:`trace_ray` is the per-ray walk, callable from other numba kernels (``iterative_robust``
hands over to it).

Cost (DESIGN §2): each pyramid query is one fetch (a read of a min–max level) and each cell
whose patch is solved is one fetch (one bilinear patch read); ``iterations`` counts the same
steps. The result is found to the precision of float64 (≈1e-12 in t), far inside the 1e-3
texel the evaluation needs. Search methods ignore the anchor, so the walk starts from
``P0 = rays.p0`` whatever the reference plane.

References
----------
Musgrave, F. K. (1988). Grid tracing: fast ray tracing for height fields. (Walking the cells of
a height field, one bilinear patch per cell.)
Tevs, A., Ihrke, I., Seidel, H.-P. (2008). Maximum mipmaps for fast, accurate, and scalable
dynamic height field rendering. I3D 2008 (min–max hierarchies to skip empty space).
"""

from __future__ import annotations

import numpy as np

from .._numba import frozen, kernel, prange
from ..materials.maps import TextureMap
from ..materials.pyramid import min_max_pyramid
from ._walk import trace_ray
from .hits import Precompute
from .registry import Method, Param, register

__all__ = ["trace_ray", "walk"]


@kernel
def _exact(heights, wrap, maxima, use_pyramid, p0u, p0v, vu, vv, vh, s, t_out, fetches, cells,
           converged):
    for k in prange(p0u.shape[0]):
        t, steps, patches, finished = trace_ray(heights, wrap, maxima, use_pyramid, p0u[k], p0v[k],
                                                vu[k], vv[k], vh[k], s, np.inf, -1)
        t_out[k] = t
        cells[k] = patches
        fetches[k] = steps
        converged[k] = finished


def _prepare(field, *, pyramid):
    built, cached = min_max_pyramid(field)
    report = Precompute(name="min-max pyramid", seconds=built.build_seconds,
                        nbytes=built.nbytes, cached=cached)
    return built, report


def _textures(field, pyramid):
    return (TextureMap("rk_pyramid", tuple(pyramid.maxima), "float32", ("window maximum",),
                       "max of h over the (2^(L+1) - 1)^2 cells centred on a cell, layer L",
                       filtering="nearest", wrap=field.wrap, rounding="float32, as built",
                       layout="array"),)


def walk(field, rays, pyramid):
    """Run the walk on flat rays: ``(t, fetches, cells, converged)``.

    ``fetches`` counts every step (pyramid reads and patch reads); ``cells`` the patch reads
    alone. ``pyramid`` is a :class:`MinMaxPyramid` of ``field``, or None to solve every cell.
    """
    p0 = rays.p0
    p0u = frozen(p0[:, 0])
    p0v = frozen(p0[:, 1])
    _, _, vu, vv, vh = rays.columns()
    n = p0u.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int64)
    cells = np.empty(n, dtype=np.int64)
    converged = np.empty(n, dtype=np.bool_)
    # Without a pyramid the walk solves every cell the ray crosses (the same roots).
    use_pyramid = pyramid is not None
    maxima = pyramid.maxima if use_pyramid else np.zeros((1, 1, 1), dtype=np.float32)
    _exact(field.heights, field.wrap, frozen(maxima), use_pyramid, p0u, p0v, vu, vv, vh,
           rays.scale, t, fetches, cells, converged)
    return t, fetches, cells, converged


def _kernel(field, rays, prepared, *, pyramid):
    t, fetches, _, converged = walk(field, rays, prepared if pyramid else None)
    # One loop step per fetch: iterations = patch reads + pyramid reads.
    return t, fetches, fetches.copy(), converged


register(Method(
    name="exact",
    kind="truth",
    summary="the largest root against the bilinear height field: cell walk, per-cell quadratic, "
            "min–max pyramid",
    reference="this project (DESIGN §5)",
    params=(
        Param("pyramid", True, "skip empty space with the min–max pyramid (false: solve every "
              "cell the ray crosses; the same roots, for checking)"),
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
))
