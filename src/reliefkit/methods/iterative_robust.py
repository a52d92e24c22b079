"""``iterative_robust``: the paper's update made safe — reliefkit's own method.

The paper's iteration (formulas (4)–(5)) moves along the view ray by the gap ``d = h − h_V``:
``P += d·w, H += d·V_h`` (``w = s·V_uv``, ``H`` the ray height in units of s). Started from the
paper's bottom plane it climbs to the crossing nearest ``P0`` (a hidden one on rays that cross the
surface more than once) and oscillates on steep walls. This method keeps that multiply/add update
and changes four things, each a general rule (nothing is tuned per material):

1. **Start at the top** of the relief volume (``H = 1``), so the first crossing met is the one
   nearest the eye — the visible one.
2. **Bound each step by the relaxed cone map** (precomputed from the height field, DESIGN §4's
   contract). Above the surface ``d < 0``; the update is applied with a gain
   ``γ = c / (c·V_h + s·sin θ)``, where ``c`` is the relaxed cone ratio read with the height (one
   RG texture read: one fetch). ``γ·d`` is exactly the relaxed cone step of Policarpo & Oliveira
   (2007): it never passes more than one crossing, and where the cone is wide (``c → ∞``) it is
   Kaneko's step from the current point (``γ → 1/V_h``), which lands on flat ground at once — where
   the paper's own gain of 1 only shrinks the error by ``(1 − V_h)`` per step.
3. **Hand over to the min–max pyramid walk** where a cone step would be shorter than
   ``walk_below`` texels: narrow cones mean relief at texel scale (photographed materials) or a
   ridge the ray grazes, where cone steps creep geometrically and a forced longer step could skip a
   thin crossing. From that point, which is above the surface, the exact cell walk
   (:mod:`reliefkit.methods._walk`) finds the first crossing.
4. **Refine inside the bracket** once a step lands under the surface: the last point above and the
   first below bracket the visible root; the same update with the secant gain
   ``γ = (t_a − t_b) / (s·(d_b − d_a))`` (regula falsi, Illinois-safeguarded, with a bisection
   whenever a step did not halve the bracket) converges fast and can neither leave the bracket nor
   oscillate.

It stops when ``|d| < threshold`` (as the paper's method does) or when the bracket is narrower than
``tolerance`` texels; the final estimate is the secant point of the last bracket (no extra fetch).
``converged`` is false where the descent ran out of ``max_steps`` above the surface or the bracket
was still wide after ``refine_steps``.

A descent step costs 5 multiplications, 5 additions and 1 division besides its fetch — the
paper's 3 and 4 plus the gain (``reliefkit ops`` counts them from the compiled shader); the
pyramid walk, where a ray is handed over, costs far more per step.

References
----------
The paper: "An iterative method for improving the realism of relief-surface image synthesis that
takes the occlusion of bumps (the parallax effect) into account", formulas (4)–(5).
Policarpo, F., Oliveira, M. M. (2007). Relaxed cone stepping for relief mapping. GPU Gems 3,
ch. 18. Tevs, A., Ihrke, I., Seidel, H.-P. (2008). Maximum mipmaps for fast, accurate, and
scalable dynamic height field rendering. I3D 2008. Dowell, M., Jarratt, P. (1971). A modified
regula falsi method for computing the root of an equation. BIT 11 (the Illinois rule).

Examples
--------
>>> import numpy as np, reliefkit as rk
>>> field = rk.materials.builtin("bricks", size=64).height
>>> hits = rk.trace("iterative_robust", field, [[0.3, 0.6]], rk.view_vector(80, 30), scale=0.1)
>>> truth = rk.trace("exact", field, [[0.3, 0.6]], rk.view_vector(80, 30), scale=0.1)
>>> bool(field.distance_texels(hits.uv, truth.uv)[0] < 1.0)
True
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import kernel, prange
from ..materials import conemap
from ..materials.maps import TextureMap
from ..materials.pyramid import min_max_pyramid
from ..materials.sampling import bilinear_rg
from ._walk import trace_ray
from .hits import Precompute
from .registry import Method, Param, register


@kernel
def _robust(heights, texture, maxima, wrap, p0u, p0v, vu, vv, vh, s, max_steps, walk_below,
            refine_steps, threshold, tolerance, t_out, fetches, iterations, converged):
    rows, cols = heights.shape
    top_level = maxima.shape[0] - 1
    for k in prange(p0u.shape[0]):
        a = vh[k]
        b = s * math.sqrt(vu[k] * vu[k] + vv[k] * vv[k])  # s·sin θ, per ray
        wu = s * vu[k]
        wv = s * vv[k]
        t_max = s / a
        texels_per_t = math.sqrt((vu[k] * cols) ** 2 + (vv[k] * rows) ** 2)
        t_tol = tolerance / texels_per_t if texels_per_t > 0.0 else 0.0
        # A cone step shorter than ``walk_below`` texels hands the ray over (in units of γ·d).
        step_floor = walk_below / (s * texels_per_t) if texels_per_t > 0.0 else -1.0
        # 1. start at the top of the relief volume: H = 1, t = t_max
        ray_h = 1.0
        pu = p0u[k] + t_max * vu[k]
        pv = p0v[k] + t_max * vv[k]
        ray_h_a = 1.0
        d_a = -1.0
        n_fetch = 0
        done = False
        bracket = False
        stalled = False
        d = 0.0
        # 2. relaxed-cone-bounded descent with the paper's update
        for _ in range(max_steps):
            h, c = bilinear_rg(texture, wrap, pu, pv)
            n_fetch += 1
            d = h - ray_h
            if d >= 0.0:
                bracket = True
                break
            if -d < threshold:
                done = True
                break
            step = c / (c * a + b) * d  # the gain γ times d
            if -step < step_floor:
                stalled = True
                break
            ray_h_a = ray_h
            d_a = d
            pu = pu + step * wu  # formula (4)
            pv = pv + step * wv
            ray_h = ray_h + step * a  # formula (5)
        # (5) keeps t·V_h = s·H, so t is recovered from the ray height, as in ``iterative``
        t = s * ray_h / a
        t_a = s * ray_h_a / a
        if stalled:
            # Cones this narrow mean relief at texel scale (or a grazed ridge): from this point,
            # which is above the surface, the min–max pyramid walk finds the first crossing.
            t, walked, _, done = trace_ray(heights, wrap, maxima, True, p0u[k], p0v[k], vu[k],
                                           vv[k], a, s, t, min(1, top_level))
            n_fetch += walked
        elif bracket:
            # 3. the same update with the secant gain inside [t_b, t_a]; Illinois halving, and
            # a bisection whenever the last step did not halve the bracket (walls, kinks)
            t_b = t
            d_b = d
            side = 0
            width = t_a - t_b
            bisect = False
            if d_b < threshold:
                done = True
            for _ in range(refine_steps):
                if done or t_a - t_b <= t_tol:
                    done = True
                    break
                if bisect:
                    t = 0.5 * (t_a + t_b)
                    side = 0
                else:
                    gain = (t_a - t_b) / (s * (d_b - d_a))
                    t = t_b + s * gain * d_b
                pu = p0u[k] + t * vu[k]
                pv = p0v[k] + t * vv[k]
                h, c = bilinear_rg(texture, wrap, pu, pv)
                n_fetch += 1
                d = h - t * a / s
                if abs(d) < threshold:
                    done = True
                    break
                if d >= 0.0:  # still under: the new point is the lower end
                    t_b = t
                    d_b = d
                    if side == 1:
                        d_a *= 0.5
                    side = 1
                else:
                    t_a = t
                    d_a = d
                    if side == -1:
                        d_b *= 0.5
                    side = -1
                bisect = t_a - t_b > 0.5 * width
                width = t_a - t_b
            if not (abs(d) < threshold):
                # final estimate: the secant point of the last bracket (no further fetch)
                t = t_b + (t_a - t_b) * d_b / (d_b - d_a)
                if t_a - t_b <= t_tol:
                    done = True
        t_out[k] = min(max(t, 0.0), t_max)
        fetches[k] = n_fetch
        iterations[k] = n_fetch
        converged[k] = done


def _prepare(field, **params):
    # The cone map already keeps each texel's narrowest cone of its 3×3 neighbourhood, so a
    # cone read bilinearly anywhere in a cell is never wider than any of the cell's corners'.
    cones, built = conemap.cone_map(field)
    # heights and cone ratios as one (H, W, 2) texture: one read gives both (one fetch)
    texture = np.ascontiguousarray(np.stack([field.heights, cones], axis=-1), dtype=np.float32)
    pyramid, pyramid_cached = min_max_pyramid(field)
    report = Precompute("relaxed cone map + min–max pyramid",
                        built.seconds + (0.0 if pyramid_cached else pyramid.build_seconds),
                        int(cones.nbytes) + int(pyramid.nbytes), built.cached and pyramid_cached)
    return (texture, pyramid.maxima), report


def _textures(field, data):
    texture, maxima = data
    return (
        TextureMap("rk_cone_map", (texture,), "float32", ("height", "relaxed cone ratio"),
                   "h = R; c = G (horizontal texture units per unit of normalised height)",
                   mipmaps="auto", wrap=field.wrap, rounding="float32, as built"),
        TextureMap("rk_pyramid", tuple(maxima), "float32", ("window maximum",),
                   "max of h over the (2^(L+1) - 1)^2 cells centred on a cell, layer L",
                   filtering="nearest", wrap=field.wrap, rounding="float32, as built",
                   layout="array"),
    )


def _kernel(field, rays, prepared, *, max_steps, walk_below, refine_steps, threshold, tolerance):
    texture, maxima = prepared
    p0 = rays.p0
    _, _, vu, vv, vh = rays.columns()
    n = vu.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    _robust(field.heights, texture, maxima, field.wrap, np.ascontiguousarray(p0[:, 0]),
            np.ascontiguousarray(p0[:, 1]), vu, vv, vh, rays.scale, max_steps, walk_below,
            refine_steps, threshold, tolerance, t, fetches, iterations, converged)
    return t, fetches, iterations, converged


register(Method(
    name="iterative_robust",
    kind="own",
    summary="the paper's update from the top, each step bounded by the relaxed cone map, "
    "then secant refinement in the bracket",
    reference="this project (after the paper, formulas (4)–(5))",
    params=(
        Param("max_steps", 256, "cone-bounded descent steps at most (one fetch each)", minimum=1,
              maximum=4096),
        Param("refine_steps", 16, "secant steps at most inside the bracket", minimum=0,
              maximum=64),
        Param("threshold", 1e-4, "stop when |h − h_V| is below this, in units of the scale s",
              minimum=0.0),
        Param("walk_below", 1.0, "hand over to the min–max pyramid walk when a cone step is "
              "shorter than this, in texels along the ray", minimum=0.0),
        Param("tolerance", 0.1, "stop refining when the bracket is narrower than this, in texels",
              minimum=0.0),
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
))
