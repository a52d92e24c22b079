"""``iterative``: the paper's iterative parallax mapping, formulas (4)–(5), exactly as published.

Step along the view ray by the gap between the height map and the ray's height::

    P_{i+1} = P_i + d_i·V_uv,   d_i = h(P_i) − h_Vi,   h_V(i+1) = h_Vi + d_i·V_h

starting at the anchor and stopping when ``|d| < threshold``. The scale ``s`` is folded in (the
ray height ``H`` is kept in units of s and ``w = s·V_uv`` is computed once), so one iteration is
the paper's 3 multiplications and 4 additions plus one height fetch. The first step is Welsh's
offset limiting. Nothing here is "fixed": from the paper's bottom plane the iteration converges to
the crossing nearest ``P0`` (a hidden one when the ray crosses the surface more than once) and
oscillates on steep eye-facing walls, as the paper's method does; ``iterative_robust`` is where
reliefkit does better.

With ``silhouettes`` (``reliefkit.methods._silhouette``) the ray height the gap is taken against is
the bent one, ``H + (q/s)·(t_max − t)²`` with ``t = t_max·H`` (3 more multiplications and 2 more
additions per iteration); it starts at the anchor or, where the bent ray leaves the volume
before it, at ``t_lo``; an iterate below ``t_lo`` has left the volume: a miss where the ray
leaves through the top, the bottom of the volume (clamped, as the flat iteration cannot pass
``t = 0``) where it reaches it.

References
----------
The paper: "An iterative method for improving the realism of relief-surface image synthesis that
takes the occlusion of bumps (the parallax effect) into account" (``docs/paper.md``),
formulas (3)–(5).
"""

from __future__ import annotations

import numpy as np

from .._numba import kernel, prange
from ..materials.sampling import bilinear
from ._silhouette import SILHOUETTES, volume_exit
from .registry import Method, Param, register


@kernel
def _iterate(heights, wrap, um, vm, vu, vv, vh, s, ref_factor, max_iterations, threshold,
             bend, silhouettes, t_out, fetches, iterations, converged, hit):
    for k in prange(um.shape[0]):
        wu = s * vu[k]  # loop-invariant: w = s·V_uv
        wv = s * vv[k]
        vz = vh[k]
        pu = um[k]
        pv = vm[k]
        ray_h = ref_factor  # H = t_ref·V_h / s
        t_max = s / vz
        lift = 0.0
        h_lo = 0.0
        reaches_bottom = True
        if silhouettes:
            lift = bend[k] / s  # the bend in units of s
            t_lo, reaches_bottom = volume_exit(vz, s, t_max, bend[k])
            h_lo = t_lo / t_max  # H where the ray leaves the volume
            if ray_h < h_lo:  # the bent ray leaves the volume before the anchor: start there
                ray_h = h_lo
                pu = um[k] + (h_lo - ref_factor) * t_max * vu[k]
                pv = vm[k] + (h_lo - ref_factor) * t_max * vv[k]
        steps = 0
        done = False
        missed = False
        for _ in range(max_iterations):
            height = ray_h
            if silhouettes:
                tau = t_max - t_max * ray_h  # t = t_max·H
                height = ray_h + lift * (tau * tau)
            d = bilinear(heights, wrap, pu, pv) - height  # formula (5): 1 fetch, 1 add
            steps += 1
            if abs(d) < threshold:
                done = True
                break
            pu = pu + d * wu  # formula (4): 2 mul, 2 add
            pv = pv + d * wv
            ray_h = ray_h + d * vz  # formula (5): 1 mul, 1 add
            if silhouettes and ray_h < h_lo:
                if not reaches_bottom:
                    missed = True
                    break
                ray_h = h_lo  # the bottom of the volume, as the flat iteration stops at t = 0
                pu = um[k] + (h_lo - ref_factor) * t_max * vu[k]
                pv = vm[k] + (h_lo - ref_factor) * t_max * vv[k]
        # (5) keeps t·V_h = s·H, so t is recovered at the end; the clamp absorbs rounding only.
        t_out[k] = min(max(s * ray_h / vz, h_lo * t_max), t_max)
        fetches[k] = steps
        iterations[k] = steps
        converged[k] = done and not missed
        hit[k] = not missed


def _kernel(field, rays, prepared, *, max_iterations, threshold, silhouettes):
    um, vm, vu, vv, vh = rays.columns()
    n = um.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    _iterate(field.heights, field.wrap, um, vm, vu, vv, vh, rays.scale, rays.ref_factor,
             max_iterations, threshold, rays.bend_column(), silhouettes, t, fetches, iterations,
             converged, hit)
    if silhouettes:
        return t, fetches, iterations, converged, hit
    return t, fetches, iterations, converged


register(Method(
    name="iterative",
    kind="seed",
    summary="the paper's method: P += d·V_uv, d = h − h_V, h_V += d·V_h (formulas (4)–(5))",
    reference="paper §method",
    params=(
        Param("max_iterations", 16, "loop steps at most (each one height fetch)", minimum=1,
              maximum=4096),
        Param("threshold", 1e-4, "stop when |h − h_V| is below this, in units of the scale s",
              minimum=0.0),
        SILHOUETTES,
    ),
    kernel=_kernel,
    local=True,
))
