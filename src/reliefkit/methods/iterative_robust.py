"""``iterative_robust``: the paper's update made safe and cheap — reliefkit's own method.

The paper's iteration (formulas (4)–(5)) moves along the view ray by the gap ``d = h − H``:
``P += d·w, H += d·V_h`` (``w = s·V_uv``, ``H`` the ray height in units of s). Started from the
paper's bottom plane it climbs to the crossing nearest ``P0`` (a hidden one on rays that cross the
surface more than once) and oscillates on steep walls. This method keeps that multiply/add update
— every descent step is ``P += γ·d·w, H += γ·d·V_h`` — and chooses the gain ``γ`` so that a step
can never pass the visible crossing unnoticed, and so that it is long. Each rule is general
(nothing is tuned per material); ``budget``, the error a user accepts in texels, sets where it
stops.

1. **One fetch for rays that cross at most ``2·budget`` texels** from the top of the relief
   volume to the bottom: any point of such a ray is within ``budget`` of the hit, and Kaneko's
   step from its middle, ``t = s·h/V_h``, gives the depth.
2. **Start at the top** (``H = 1``), so the first crossing met is the one nearest the eye.
3. **Cone-bounded steps.** Each fetch reads the height and the *conservative* cone ratio ``c`` of
   the point below the ray (one RG texture read): no relief lies inside that cone, so the gain
   ``γ_c = c/(c·V_h + s·sin θ)`` moves the ray to the cone's boundary without touching the
   surface (Dummer 2006; where the cone is wide, ``γ_c → 1/V_h``: Kaneko's step from the current
   point, which lands on flat ground at once, where the paper's gain of 1 only shrinks the error
   by ``1 − V_h`` per step).
4. **Longer steps, verified.** A cone step shrinks as the ray nears the surface, so the step taken
   is ``overrelax`` cone steps (but at most ``2·budget`` texels past the cone's boundary, and
   none where nothing rises anywhere: there the cone step lands on the highest plane, which the
   relief may touch) and never shorter than ``budget`` texels along the ray. Past the cone's
   boundary the step is not covered; the cone read at the landing point covers it backwards
   when ``c_n·(g_n + u) > u·r`` (``g_n`` the landing point's gap, ``u`` the part not covered,
   ``r = s·tan θ``: no relief higher than the ray can lie within it), as over-relaxed sphere
   tracing verifies its steps (Keinert et al. 2014). Where the check fails, the part not covered
   is solved exactly cell by cell (the bilinear patch along the ray is a quadratic; one patch
   read each) when it spans at most ``max(SOLVE_CELLS, ⌈2·budget⌉)`` cells, else the ray goes
   back to the cone's boundary (one fetch) and takes a plain cone step from there. The solve is
   deferred: nearly every such part holds no root, so the part is kept and the descent goes on
   from the landing as if it were covered; the parts of a run of failed checks are joined into
   one while it spans at most ``MERGE_TEXELS`` texels along the ray (a cell read once, not once
   per part), and without its lowest stretch, which the landing point's cone still covers
   (below ``u = c_n·g_n/(r − c_n)``). The kept part is solved at the next covered landing,
   when a part would not join it, and once the descent has ended; a root in it is the hit,
   before anything the descent found past it. A SIMD group then leaves the descent once a run,
   not once a part, for the solve's code, which holds the group's other lanes idle while it
   runs.
5. **Refine inside the bracket** once a step lands under the surface: the last point above (its
   cone's boundary, in fact: the cone is empty) and the point below bracket the visible root; the
   same update with the secant gain ``γ = (t_a − t_b)/(s·(d_b − d_a))`` (regula falsi with the
   Illinois rule) narrows it; it stops when the bracket spans at most ``2·budget`` texels or the
   last secant correction was under ``budget/2`` texels, and returns the secant point of the
   bracket (no further fetch).

It also stops when ``|d| < threshold`` (as the paper's method does). ``converged`` is false where
``max_steps`` ran out above the surface or the bracket was still wide after ``refine_steps``.

A descent step costs the paper's 3 multiplications and 4 additions plus the gain, its bound and
the check (``reliefkit ops`` counts them from the compiled shader).

**Silhouettes** (:mod:`reliefkit.methods._silhouette`; on by default where the render paths trace
a curved surface, off in :func:`reliefkit.trace` and on the plane). The ray height becomes the
bent one, ``Z(H) = H + λ·(1 − H)²`` with ``λ = q·t_max²/s`` (``t = t_max·H`` and the uv stay
those of the straight ray), and every gap is ``h − Z``. What keeps the steps safe:

- *the cone step.* Below the current point (``τ = 1 − H``) the bent ray falls by
  ``δ·(1 − 2λτ) + λ·δ²`` over a drop ``δ`` in H. On a convex surface (``λ > 0``) that is never
  more than ``δ``: the bent ray lies above the straight one from the same point, so the flat
  cone step on the bent gap stays conservative. On a concave one (``λ < 0``) it falls faster,
  and the step is the drop at which it meets the cone, the positive root of
  ``|λ|·δ² + (1 − 2λτ + r/c)·δ = g``;
- *the check of an over-relaxed step.* The landing point's cone covers the uncovered part ``u``
  when ``c·(g_n + σ·u) > u·r``, with ``σ`` the slope of a line under the bent ray over that part:
  its tangent at the landing point, ``1 − 2λτ_n`` (convex), or its chord, ``1 − 2λτ_n + λ·u``
  (concave);
- *the exact solve.* The bent ray height is a quadratic in ``t``, so each cell's equation is
  still a quadratic (:func:`reliefkit.methods._walk.solve_segment` takes the bend);
- *the end of the volume.* A step that goes below ``t_lo`` stops there: where the ray reaches the
  bottom of the volume that point is under the surface by definition (a bracket, as ``H = 0`` on
  the plane); where it leaves through the top, the point is verified like any landing and,
  nothing found above it, the ray has **missed** (``hit`` false, ``t = t_lo``). Rule 1 returns
  where the bent ray comes down to the height read at the middle of ``[t_lo, t_max]`` (a miss
  where it turns above it); refinement takes the bent gaps.

With ``q = 0`` each of these is the flat rule to the bit.

References
----------
The paper: "An iterative method for improving the realism of relief-surface image synthesis that
takes the occlusion of bumps (the parallax effect) into account", formulas (4)–(5).
Dummer, J. (2006). Cone step mapping: an iterative ray-heightfield intersection algorithm.
Valasek, G., Bán, R. (2022). Quick cone map generation on the GPU. Eurographics short papers.
Keinert, B., Schäfer, H., Korndörfer, J., Ganse, U., Stamminger, M. (2014). Enhanced sphere
tracing. STAG 2014 (over-relaxed steps, verified by the next step's bound).
Dowell, M., Jarratt, P. (1971). A modified regula falsi method for computing the root of an
equation. BIT 11 (the Illinois rule).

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

from .._numba import device, kernel, prange
from ..materials import conemap
from ..materials.maps import TextureMap
from ..materials.precompute import Precompute
from ..materials.sampling import bilinear_rg
from ._silhouette import SILHOUETTES, plane_crossing, ray_height, volume_exit
from ._walk import solve_segment
from .registry import Method, Param, register

#: the longest uncovered part of a step that is solved exactly, in cells along the ray (at
#: least; with a larger budget, ⌈2·budget⌉: as far as a step may go past its cone)
SOLVE_CELLS = 2
#: uncovered parts kept for their exact solve are joined while the joined part spans at most
#: this many texels along the ray (the descent leaves to solve it once it would span more)
MERGE_TEXELS = 8.0


@device
def _height_cone(texture, wrap, u, v):
    """Height and encoded cone ``g = c/(1 + c)`` at (u, v): one read of the RG map (one fetch).

    The kernel never decodes ``c``: the cone step's gain is ``g/(g·V_h + s·sin θ·(1 − g))``, and
    the check of a step's cover multiplies through by ``1 − g`` (``g = 1``: nothing rises).
    """
    return bilinear_rg(texture, wrap, u, v)


@device
def _covered_back(c, gap, r, rise, cover):
    """How far above a landing its cone covers the ray backwards, in H, at most ``cover``.

    The ray point ``u`` above the landing is inside the cone (no relief there) while
    ``c·(gap + u·rise) > u·r·(1 − c)`` (``c`` encoded as g = c/(1 + c), ``rise`` a lower bound
    on the ray's rise per unit of H over the part): below ``u = c·gap/(r·(1 − c) − c·rise)``.
    """
    den = r * (1.0 - c) - c * rise
    if not den > 0.0:
        return 0.0  # (the part would be covered whole: never asked)
    return min(c * gap / den, cover)


@kernel
def _robust(texture, heights, wrap, p0u, p0v, vu, vv, vh, s, max_steps, refine_steps,
            threshold, budget, overrelax, bend, silhouettes, t_out, fetches, iterations,
            converged, hit):
    rows = texture.shape[0]
    cols = texture.shape[1]
    for k in prange(p0u.shape[0]):
        a = vh[k]
        b = s * math.sqrt(vu[k] * vu[k] + vv[k] * vv[k])  # s·sin θ
        wu = s * vu[k]
        wv = s * vv[k]
        t_max = s / a
        inv_a = 1.0 / a
        r = b / a  # uv travel per unit of ray height H
        per_t = math.sqrt((vu[k] * cols) ** 2 + (vv[k] * rows) ** 2)  # texels per unit t
        per_h = per_t * t_max  # texels per unit of H
        q = 0.0
        lift = 0.0  # the bend in units of s per unit of H²: Z(H) = H + lift·(1 − H)²
        t_end = 0.0  # where the ray leaves the volume: its bottom on a flat surface
        bottom = True
        span = per_h  # texels the ray crosses inside the volume
        if silhouettes:
            q = bend[k]
            lift = q * t_max * t_max / s
            t_end, bottom = volume_exit(a, s, t_max, q)
            span = (t_max - t_end) * per_t
        h_end = t_end / t_max
        n_fetch = 0
        done = False
        missed = False
        if span <= 2.0 * budget:
            # 1. the whole ray spans at most 2·budget texels: any point of it is within budget
            # of the hit, and Kaneko's step from its middle gives the depth (one fetch)
            h, _ = _height_cone(texture, wrap, p0u[k] + 0.5 * (t_end + t_max) * vu[k],
                                p0v[k] + 0.5 * (t_end + t_max) * vv[k])
            inside = True
            if silhouettes:
                # where the bent ray comes down to s·h; a miss where it turns above it
                t = plane_crossing(h, a, s, t_max, q)
                inside = t >= t_end
                t_out[k] = min(max(t, t_end), t_max)
            else:
                t_out[k] = s * h / a
            fetches[k] = 1
            iterations[k] = 1
            converged[k] = inside
            hit[k] = inside
            continue
        floor_h = budget / per_h  # the shortest step, budget texels along the ray
        reach_h = 2.0 * budget / per_h  # the most a step goes past its cone: 2·budget texels
        # the longest uncovered part solved exactly, in cells: a forced step's whole length
        solvable = max(SOLVE_CELLS, math.ceil(2.0 * budget))
        # the most cells a kept part (joined ones included) crosses
        merge_cells = math.ceil(math.sqrt(2.0) * max(MERGE_TEXELS, solvable)) + 3
        # 2. the top of the relief volume; every pass of the loop makes one fetch
        ray_h = 1.0
        pu = p0u[k] + t_max * vu[k]
        pv = p0v[k] + t_max * vv[k]
        t = t_max
        d = -1.0
        bracket = False
        t_a = t_max
        d_a = -1.0
        top_a = t_max  # the bracket's upper end, tightened to the last cone's boundary
        h_a = 1.0
        pu_a = pu
        pv_a = pv
        drop_c = 0.0
        mode = 0  # what was fetched: 0 the top, 1 a step's landing, 2 a cone's boundary
        plain = False  # after going back to a cone's boundary: one step without overrelax
        at_end = False  # the ray is where it leaves the volume (t_end)
        skip = False  # step on from the landing unfetched (its part kept, or solved: no root)
        pending = False  # an uncovered part kept for its exact solve: [pend_lo, pend_hi]
        pend_hi = 0.0
        pend_lo = 0.0
        keep_lo = 0.0  # the lower end of the last part found uncovered
        while True:
            solve = False  # leave the descent to solve the kept part
            covered = False  # left at a covered landing (else at a part too far to join)
            while n_fetch < max_steps:
                if not skip:
                    h, c = _height_cone(texture, wrap, pu, pv)
                    n_fetch += 1
                    if not silhouettes:
                        d = h - ray_h
                    elif at_end and bottom:
                        d = h  # the bottom of the volume: under the surface by definition
                    else:
                        d = h - (ray_h + lift * ((1.0 - ray_h) * (1.0 - ray_h)))
                    t = t_max * ray_h  # (5) keeps t·V_h = s·H, as in ``iterative``
                    if d >= 0.0:
                        # under the surface after a step: a bracket; on it at the top (h = 1)
                        # or at a cone's boundary (the cone is empty): the hit itself
                        bracket = mode == 1
                        done = mode != 1
                        break
                    if mode == 1:
                        cover = (h_a - drop_c) - ray_h  # the part the first cone missed
                        # the bent ray's rise over the part, per unit of H, bounded below by a
                        # line (its tangent where convex, its chord where concave)
                        rise = 1.0
                        if silhouettes:
                            rise = 1.0 - 2.0 * lift * (1.0 - ray_h) + min(lift, 0.0) * cover
                        # covered backwards by the landing point's cone: c·(g_n + u) > u·r,
                        # × (1 − g)
                        if cover > 0.0 and not c * (-d + cover * rise) > cover * r * (1.0 - c):
                            if cover * per_h <= solvable:
                                # the landing point's cone still covers the part's lower end,
                                # up to u above the landing: c·(g_n + u·rise) > u·r·(1 − c)
                                keep_lo = t + t_max * _covered_back(c, -d, r, rise, cover)
                                if pending and (pend_hi - t) * per_t > MERGE_TEXELS:
                                    solve = True  # too far from the kept part: solve it first
                                    break
                                # kept (joined to the part kept before), and the descent goes
                                # on from the landing as if covered
                                if not pending:
                                    pend_hi = top_a
                                pending = True
                                pend_lo = keep_lo
                            else:
                                # too long to solve: back to the cone's boundary (fetched
                                # next), then a plain cone step from there
                                step = -drop_c * inv_a
                                ray_h = h_a + step * a
                                pu = pu_a + step * wu
                                pv = pv_a + step * wv
                                mode = 2
                                plain = True
                                at_end = False
                                continue
                        elif pending:
                            # covered: the run of uncovered parts is over; leave to solve it,
                            # then step on from this landing
                            solve = True
                            covered = True
                            break
                skip = False
                # a point known above the surface, with nothing missed above it (or the part
                # that was not, kept): the next step
                if at_end:
                    missed = True  # where the ray leaves the volume through its top
                    break
                if -d < threshold:
                    done = True
                    break
                gap = -d
                # 3. the conservative cone step (its drop in H), 4. the step taken: longer, at
                # least budget texels along the ray; no overrelax where nothing rises anywhere
                # (g = 1): the cone step lands on the highest plane, which the relief may touch
                if lift < 0.0:
                    # concave: the bent ray falls faster, by slope·δ + |lift|·δ²; the drop at
                    # which it meets the cone, a quadratic's positive root (cancellation-free)
                    slope = (1.0 - 2.0 * lift * (1.0 - ray_h)) * c * a + b * (1.0 - c)
                    drop_c = 2.0 * c * gap * a / (slope + math.sqrt(
                        slope * slope - 4.0 * lift * gap * (c * a) * (c * a)))
                else:
                    # flat or convex: the bent ray lies above the straight one, the flat step
                    # holds
                    drop_c = c * gap * a / (c * a + b * (1.0 - c))
                if plain:
                    # after going back: a plain cone step, forced no further than can be solved
                    drop = max(drop_c, min(floor_h, solvable / per_h))
                else:
                    drop = max(min((1.0 if c >= 1.0 else overrelax) * drop_c,
                                   drop_c + reach_h), floor_h)
                plain = False
                step = -drop * inv_a  # γ·d: the paper's update with this gain
                t_a = t
                d_a = d
                top_a = t_max * (ray_h - drop_c)
                pu_a = pu
                pv_a = pv
                h_a = ray_h
                pu = pu + step * wu  # formula (4)
                pv = pv + step * wv
                ray_h = ray_h + step * a  # formula (5)
                if ray_h <= h_end:
                    ray_h = h_end
                    pu = p0u[k] + t_end * vu[k]
                    pv = p0v[k] + t_end * vv[k]
                    at_end = True
                mode = 1
            ended = not solve
            if pending:
                # the kept part comes before anything the descent found past it: a root in it
                # is the hit
                found, t_root, read = solve_segment(heights, wrap, p0u[k], p0v[k], vu[k], vv[k],
                                                    a, s, pend_hi, pend_lo, merge_cells, q)
                n_fetch += read
                pending = False
                if found:
                    t = t_root
                    done = True
                    bracket = False
                    missed = False
                    ended = True
                elif solve:
                    # the descent goes on from the landing it left at, unfetched; the part that
                    # made it leave (if it was one) is kept next
                    pending = not covered
                    pend_hi = top_a
                    pend_lo = keep_lo
                    skip = True
            if ended:
                break
        if bracket:
            # 5. the secant gain inside [t_b, t_a]; the root lies below the cone's boundary
            t_b = t
            d_b = d
            side = 0
            estimate = t_b + (t_a - t_b) * d_b / (d_b - d_a)
            if d_b < threshold:
                estimate = t_b
                done = True
            for _ in range(refine_steps):
                if done or (min(t_a, top_a) - t_b) * per_t <= 2.0 * budget:
                    done = True
                    break
                t_s = estimate
                pu = p0u[k] + t_s * vu[k]
                pv = p0v[k] + t_s * vv[k]
                h, _ = _height_cone(texture, wrap, pu, pv)
                n_fetch += 1
                if silhouettes:
                    d = h - ray_height(t_s, a, t_max, q) / s
                else:
                    d = h - t_s * a / s
                if abs(d) < threshold:
                    estimate = t_s
                    done = True
                    break
                if d >= 0.0:  # under: the new lower end
                    t_b = t_s
                    d_b = d
                    if side == 1:
                        d_a *= 0.5
                    side = 1
                else:
                    t_a = t_s
                    d_a = d
                    top_a = t_s
                    if side == -1:
                        d_b *= 0.5
                    side = -1
                estimate = t_b + (t_a - t_b) * d_b / (d_b - d_a)
                if abs(estimate - t_s) * per_t <= 0.5 * budget:
                    done = True
                    break
            t = min(max(estimate, t_b), min(t_a, top_a))
        if missed:
            t = t_end
        t_out[k] = min(max(t, t_end), t_max)
        fetches[k] = n_fetch
        iterations[k] = n_fetch
        converged[k] = done and not missed
        hit[k] = not missed


def _prepare(field, **params):
    cones, built = conemap.cone_map(field, "conservative")
    # height and encoded cone in 16-bit channels, as shipped; the cone rounded down (narrower)
    texture = conemap.pack_rg16(field.heights, cones)
    # the exact cell solve reads the same 16-bit heights as the R channel
    heights = np.ascontiguousarray(texture[..., 0])
    report = Precompute("conservative cone map", built.seconds, int(texture.size * 2),
                        built.cached)
    return (texture, heights), report


def _textures(field, data):
    texture, _ = data
    return (TextureMap("rk_cone_map", (texture,), "unorm16", ("height", "cone ratio"),
                       "h = R; conservative cone ratio c = G/(1 - G) (horizontal texture units "
                       "per unit of normalised height; G = 1: no relief rises anywhere)",
                       wrap=field.wrap, rounding="height to nearest; G rounded down (a cone "
                       "never wider than built)"),)


def _kernel(field, rays, prepared, *, max_steps, refine_steps, threshold, budget, overrelax,
            silhouettes):
    texture, heights = prepared
    p0 = rays.p0
    _, _, vu, vv, vh = rays.columns()
    n = vu.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    _robust(texture, heights, field.wrap, np.ascontiguousarray(p0[:, 0]),
            np.ascontiguousarray(p0[:, 1]), vu, vv, vh, rays.scale, max_steps, refine_steps,
            threshold, budget, overrelax, rays.bend_column(), silhouettes, t, fetches,
            iterations, converged, hit)
    if silhouettes:
        return t, fetches, iterations, converged, hit
    return t, fetches, iterations, converged


register(Method(
    name="iterative_robust",
    kind="own",
    summary="the paper's update from the top, each step a verified, over-relaxed conservative "
    "cone step, then secant refinement to the error budget",
    reference="this project (after the paper, formulas (4)–(5))",
    params=(
        Param("budget", 1.0, "the accepted error in texels: the shortest step along the ray, "
              "and refinement stops once the bracket spans 2·budget texels (or the last secant "
              "correction was under budget/2)", minimum=0.0),
        Param("overrelax", 1.3, "each step is this many cone steps, verified by the cone at "
              "the landing point", minimum=1.0, maximum=4.0),
        Param("max_steps", 256, "fetches at most for the descent (a cap on the lanes' tail)",
              minimum=1, maximum=4096),
        Param("refine_steps", 16, "secant steps at most inside the bracket", minimum=0,
              maximum=64),
        Param("threshold", 1e-4, "stop when |h − h_V| is below this, in units of the scale s",
              minimum=0.0),
        SILHOUETTES,
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
    curved_silhouettes=True,
))
