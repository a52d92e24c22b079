"""``iterative_robust``: the paper's update made safe and cheap — reliefkit's own method.

The paper's iteration (formulas (4)–(5)) moves along the view ray by the gap ``d = h − H``:
``P += d·w, H += d·V_h`` (``w = s·V_uv``, ``H`` the ray height in units of s). Started from the
paper's bottom plane it climbs to the crossing nearest ``P0`` (a hidden one on rays that cross the
surface more than once) and oscillates on steep walls. This method keeps that multiply/add update
— every step is ``P += γ·d·w, H += γ·d·V_h`` — and chooses the gain ``γ`` so that a step can
never pass the visible crossing unnoticed, and so that it is long. Each rule is general (nothing
is tuned per material); ``budget``, the error a user accepts in texels, sets how far a step may
go unverified.

Every fetch reads one texel quad of the RG map (height, encoded *conservative* cone ratio): the
height and cone at the point, bilinear, and with them the bilinear patch of the cell the point
lies in, on which the ray's gap is a quadratic in t, solved in closed form.

1. **One fetch for rays that cross at most ``2·budget`` texels** from the top of the relief
   volume to the bottom: any point of such a ray is within ``budget`` of the hit, and Kaneko's
   step from its middle, ``t = s·h/V_h``, gives the depth. **No more fetches once the rest of
   the ray spans at most ``2·b`` texels**, ``b = min(budget, 1)`` (from the cone's boundary of 3
   down to the bottom of the volume, where the crossing must lie): the answer is where the
   tangent of the last fetch's patch (the quad in hand, at the cell's exit) meets the ray,
   clamped to within ``b`` of both ends of the rest, so that it is never more than ``b`` off
   (the middle of the rest where the tangent does not come down to the ray). A budget over a
   texel spends the part over one on the cells of 6, so the two errors add up to the budget.
2. **Start at the top** (``H = 1``), so the first crossing met is the one nearest the eye. **The
   volume ends at the map's floor**, one 16-bit code below its lowest height
   (:func:`relief_floor`; the shader's uniform ``u_relief_floor``), where a ray is under the
   surface everywhere: the spans of rule 1 and the landings of 4 end there, not at 0, so a ray
   down a groove whose bottom is the map's lowest point (mortar, grout, engraving) stops
   descending there. Not on a bent ray (silhouettes on a curved surface, below): there the
   bent ray is a model of the surface, and the rests the floor allows (answered within a texel
   of the model's crossing) left no room for the model's own error (measured, ``top`` plane:
   the pixels over a texel of the curved truth rose from 1.3 to 2.2 % on the sphere at 8
   repeats, from 2.9 to 4.6 % at 4, for 6–11 % fewer fetches), so its volume reaches 0.
3. **Cone-bounded steps.** No relief lies inside the cone that stands on each texel (its own
   conservative cone, apex at the texel's height: :mod:`reliefkit.materials.conemap`). The
   fetch's quad holds four of them: the narrowest, with its apex at the interpolated surface, is
   the point's cone, and the gain ``γ_c = c/(c·V_h + s·sin θ)`` moves the ray to its boundary
   without touching the surface (Dummer 2006; where the cone is wide, ``γ_c → 1/V_h``: Kaneko's
   step from the current point, which lands on flat ground at once, where the paper's gain of 1
   only shrinks the error by ``1 − V_h`` per step). Where longer, the step goes on to where the
   ray leaves the own cone of the cell's corner it heads for, the smaller root of
   ``|w − δ·m|² = c_k²·(g_k − δ)²`` in the drop ``δ`` (``w`` the point's offset from the
   corner, ``m`` the ray's uv travel per unit of H, ``g_k`` its height above the corner): where
   cones span a texel or two (rough maps, grazing views) that corner lies up to a texel further
   along the ray than the point, and its cone carries the step that much further.
4. **Certified by the landing's cell.** A step lands on the far side of the cell that holds the
   cone's boundary (just before the ray leaves it): the landing's patch is that cell's, so the
   part of the step past the cone is solved exactly by the quadratic at no extra fetch, and a
   root there is the hit (exact). The same solve goes on past the point, to where the ray
   leaves the cell: the quad is in hand, so a crossing ahead of the point in its cell is the
   hit too, and where the cone's boundary lies inside the point's cell the ray is free to the
   cell's far side, and the next landing is in the cell after it. Where the cone is narrow —
   beside a wall, or a ray running just above a slope — this walks the ray a cell a fetch; a
   cone step that leaves the cell moves it further.
5. **Longer steps, verified.** Where the cone step spans at least ``2·budget`` texels, or the
   gap is within ``2·budget`` texels of the ray (the surface is about to be met) and no check
   has failed since the cone was last that wide, the step is ``overrelax`` cone steps instead
   (at most ``2·budget`` texels past the cone's boundary, at least ``budget``, and none where
   the step's cone is one in which nothing rises anywhere) when that goes past the cell. Its
   landing's cone covers it backwards when ``c_n·(g_n + u) > u·r`` (``g_n`` the landing's gap,
   ``u`` the part not covered, ``r = s·tan θ``), as over-relaxed sphere tracing verifies its
   steps (Keinert et al. 2014), or where the own cone of the landing cell's corner behind it
   (the one the ray comes from) holds both ends of that part, and so all of it. Where that
   fails, the ray goes back to the cone step's landing (one fetch) and walks on from there,
   keeping what the failed landing freed ahead of it: its own cone step, and its cell where the
   quad holds no root; a cone step of the walk that reaches that stretch goes on to its far end
   (at budgets up to a texel: where landings pass cells, 6, a bracket past it would take its
   secant from a point further off).
   A landing under the surface brackets the visible crossing within the step's uncovered part
   (at most ``2·budget`` texels): the root of the landing's cell where the ray enters that cell
   above the surface, else the secant point of the step, kept within ``b = min(budget, 1)``
   texels of both ends of that part where it spans at most ``2·b`` (so never more than ``b``
   off; at budgets up to a texel, always), else within the part.
6. **A budget over a texel** moves the landing of 4 on by ``budget − 1`` texels, to the far
   side of the cell that holds the point that far past the cone's boundary: the cells it passes
   are taken as empty (a bump thinner than that may be missed, the error accepted), the
   landing's cell is solved from where the ray enters it. A longer step is taken only where it
   goes past that landing, and one that fails its check goes back to it. At the default (one
   texel) nothing is skipped; this is what the error budget trades (``reliefkit tune`` picks it
   per texture).

There is no threshold on ``|d|`` (the paper's method stops below one): a ray that passes a hair
above the surface has not met it, and the cell's quadratic tells the two apart. ``converged`` is
false where ``max_steps`` ran out.

A step costs the paper's 3 multiplications and 4 additions plus the gain, the cell's patch and
its bound (``reliefkit ops`` counts them from the compiled shader).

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
- *the check of a longer step.* The landing point's cone covers the uncovered part ``u``
  when ``c·(g_n + σ·u) > u·r``, with ``σ`` the slope of a line under the bent ray over that part:
  its tangent at the landing point, ``1 − 2λτ_n`` (convex), or its chord, ``1 − 2λτ_n + λ·u``
  (concave);
- *the cell's patch.* The bent ray height is a quadratic in ``t``, so the cell's equation is
  still a quadratic (:func:`reliefkit.methods._walk._solve_cell` takes the bend);
- *the end of the volume.* A step that goes below ``t_lo`` stops there: where the ray reaches the
  bottom of the volume that point is under the surface by definition; where it leaves through
  the top, the point is verified like any landing and, nothing found above it, the ray has
  **missed** (``hit`` false, ``t = t_lo``). Rule 1 returns where the bent ray comes down to the
  height read at the middle of ``[t_lo, t_max]`` (a miss where it turns above it).

With ``q = 0`` each of these is the flat rule to the bit.

References
----------
The paper: "An iterative method for improving the realism of relief-surface image synthesis that
takes the occlusion of bumps (the parallax effect) into account", formulas (4)–(5).
Dummer, J. (2006). Cone step mapping: an iterative ray-heightfield intersection algorithm.
Valasek, G., Bán, R. (2022). Quick cone map generation on the GPU. Eurographics short papers.
Keinert, B., Schäfer, H., Korndörfer, J., Ganse, U., Stamminger, M. (2014). Enhanced sphere
tracing. STAG 2014 (over-relaxed steps, verified by the next step's bound).
Amanatides, J., Woo, A. (1987). A fast voxel traversal algorithm for ray tracing. Eurographics
(the cells a ray crosses, boundary by boundary).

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

from .._numba import device, frozen, kernel, prange
from ..materials import conemap
from ..materials.maps import TextureMap
from ..materials.precompute import Precompute
from ..materials.sampling import bilinear, texel_index
from ._silhouette import SILHOUETTES, plane_crossing, volume_exit
from ._walk import _axis_step, _cell_poly, _clamp_cell, _solve_cell
from .registry import Method, Param, register

#: how far past a cell boundary (in texels along the ray) a point is taken to be in the next
#: cell: the cone's boundary is nudged by it into the cell it is about to enter, and a landing
#: sits half of it before its cell's far side
NUDGE_TEXELS = 1e-3


@device
def _cell_at(t, n, wrap, p0, velocity):
    """The cell (its lower texel index along one axis) that holds the ray's point at ``t``."""
    return _clamp_cell(np.int64(math.floor((p0 + t * velocity) * n - 0.5)), n, wrap)


@device
def _cell_exit(c, step, n, wrap, k, o):
    """The t at which the ray, going down, leaves cell ``c`` along one axis (−inf: never).

    The boundary between cells ``b − 1`` and ``b`` is crossed at ``t = (b + 0.5)·k − o``
    (``k = 1/(n·V)``, ``o = p0/V``); on a clamped field the cells −1 and n − 1 reach to infinity
    (as :func:`reliefkit.methods._walk._exit_t` has them).
    """
    if step == 0:
        return -math.inf
    if step > 0:
        if not wrap and c >= n - 1:
            return -math.inf
        return (c + 1.5) * k - o
    if not wrap and c <= -1:
        return -math.inf
    return (c + 0.5) * k - o


@device
def _cell_entry(c, step, n, wrap, k, o):
    """The t at which the ray, going down, enters cell ``c`` along one axis (inf: never)."""
    if step == 0:
        return math.inf
    if step > 0:
        if not wrap and c <= -1:
            return math.inf
        return (c + 0.5) * k - o
    if not wrap and c >= n - 1:
        return math.inf
    return (c + 1.5) * k - o


@device
def _cone_drop(c, gap, a, b, lift, ray_h):
    """Rule 3's conservative cone step from a point ``gap`` above the surface: its drop in H.

    ``c`` is the encoded cone read there, ``a = V_h``, ``b = s·sin θ``; ``lift`` the bend
    (``Z(H) = H + lift·(1 − H)²``, 0 on the plane) and ``ray_h`` the point's H.
    """
    if lift < 0.0:
        # concave: the bent ray falls faster, by slope·δ + |lift|·δ²; the drop at which it meets
        # the cone, a quadratic's positive root (cancellation-free)
        slope = (1.0 - 2.0 * lift * (1.0 - ray_h)) * c * a + b * (1.0 - c)
        return 2.0 * c * gap * a / (slope + math.sqrt(
            slope * slope - 4.0 * lift * gap * (c * a) * (c * a)))
    # flat or convex: the bent ray lies above the straight one, the flat step holds
    return c * gap * a / (c * a + b * (1.0 - c))


@device
def _quad_cones(texture, wrap, ci, cj, ki, kj):
    """The cell's narrowest corner cone, and the heights and cones (encoded, as stored) of the
    corner ``(ci + ki, cj + kj)`` and of the one across the cell from it.

    ``(ci, cj)`` is the cell (its lower texels); a corner's height is −1 where it lies off a
    clamped field (no cone stands there).
    """
    rows = texture.shape[0]
    cols = texture.shape[1]
    narrowest = 1.0
    h_k = -1.0
    c_k = 0.0
    h_b = -1.0
    c_b = 0.0
    for di in range(2):
        i = ci + di
        ti = texel_index(i, rows, wrap)
        for dj in range(2):
            j = cj + dj
            tj = texel_index(j, cols, wrap)
            g = np.float64(texture[ti, tj, 1])
            narrowest = min(narrowest, g)
            if wrap or (ti == i and tj == j):
                if di == ki and dj == kj:
                    h_k = np.float64(texture[ti, tj, 0])
                    c_k = g
                elif di != ki and dj != kj:
                    h_b = np.float64(texture[ti, tj, 0])
                    c_b = g
    return narrowest, h_k, c_k, h_b, c_b


@device
def _inside_cone(g, gap, wu, wv):
    """Whether a point ``gap`` above a texel's height, offset ``(wu, wv)`` (uv) from it, lies
    inside the texel's own cone (encoded ``g``: ``|w| < c·gap``, scaled by ``(1 − g)²``)."""
    return gap > 0.0 and (1.0 - g) * (1.0 - g) * (wu * wu + wv * wv) < g * g * gap * gap


@device
def _corner_drop(g, gap, wu, wv, mu, mv, r):
    """Rule 3's step in a corner texel's own cone: the drop in H at which the ray leaves it.

    ``g`` is the corner's encoded cone (``c = g/(1 − g)``), ``gap`` the ray's height above the
    corner's, ``(wu, wv)`` the point's offset from the corner (uv) and ``(mu, mv)`` the ray's uv
    travel per unit of H down (``|m| = r``). The ray is in the cone while
    ``|w − δ·m|² ≤ c²·(gap − δ)²``, a quadratic in δ scaled by ``(1 − g)²``; 0 where the point
    is not inside.
    """
    if not _inside_cone(g, gap, wu, wv):
        return 0.0
    k = (1.0 - g) * (1.0 - g)
    gg = g * g
    qc = k * (wu * wu + wv * wv) - gg * gap * gap  # < 0: the point is inside
    qa = k * r * r - gg
    qb = 2.0 * (gg * gap - k * (wu * mu + wv * mv))
    root = math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))
    # the smaller positive root (one lies in (0, gap]: the ray is inside, the cone closes at
    # the corner's height), in the form that does not cancel (qb < 0 only where qa > 0)
    if qb >= 0.0:
        num = -2.0 * qc
        den = qb + root
    else:
        num = root - qb
        den = 2.0 * qa
    if not den > 0.0:
        return 0.0
    return min(num / den, gap)


@kernel
def _robust(texture, heights, wrap, p0u, p0v, vu, vv, vh, s, max_steps, budget,
            overrelax, bend, silhouettes, floor, t_out, fetches, iterations, converged, hit):
    rows = texture.shape[0]
    cols = texture.shape[1]
    for k in prange(p0u.shape[0]):
        a = vh[k]
        b = s * math.sqrt(vu[k] * vu[k] + vv[k] * vv[k])  # s·sin θ
        t_max = s / a
        r = b / a  # uv travel per unit of ray height H
        per_t = math.sqrt((vu[k] * cols) ** 2 + (vv[k] * rows) ** 2)  # texels per unit t
        per_h = per_t * t_max  # texels per unit of H
        q = 0.0
        lift = 0.0  # the bend in units of s per unit of H²: Z(H) = H + lift·(1 − H)²
        # where the ray leaves the volume: on a flat surface its bottom, the map's floor (2.)
        ray_floor = floor
        t_end = s * floor / a
        bottom = True
        if silhouettes:
            q = bend[k]
            lift = q * t_max * t_max / s
            if q != 0.0:
                # a bent ray's volume reaches down to 0 (2.)
                ray_floor = 0.0
                t_end, bottom = volume_exit(a, s, t_max, q)
        span = (t_max - t_end) * per_t  # texels the ray crosses inside the volume
        pu = p0u[k]
        pv = p0v[k]
        du = vu[k]
        dv = vv[k]
        # 3.: the corner of each cell the ray heads for, and its uv travel per unit of H down
        ki = 1 if dv < 0.0 else 0
        kj = 1 if du < 0.0 else 0
        mu = t_max * du
        mv = t_max * dv
        if span <= 2.0 * budget:
            # 1. the whole ray spans at most 2·budget texels: any point of it is within budget
            # of the hit, and Kaneko's step from its middle gives the depth (one fetch)
            h = bilinear(heights, wrap, pu + 0.5 * (t_end + t_max) * du,
                         pv + 0.5 * (t_end + t_max) * dv)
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
        # the cells' boundaries along each axis (4. below)
        sx = _axis_step(du, cols, t_max)
        sy = _axis_step(dv, rows, t_max)
        kx = 1.0 / (cols * du) if sx != 0 else 0.0
        ox = pu / du if sx != 0 else 0.0
        ky = 1.0 / (rows * dv) if sy != 0 else 0.0
        oy = pv / dv if sy != 0 else 0.0
        nudge = NUDGE_TEXELS / per_t
        reach_h = 2.0 * budget / per_h  # the most a step goes past its cone: 2·budget texels
        floor_h = budget / per_h  # the shortest longer step, budget texels along the ray
        skip_t = max(budget - 1.0, 0.0) / per_t  # 6.: the cells a landing passes
        rest_budget = min(budget, 1.0)  # 1.: the rest's share of the budget (6. spends the rest)
        # 2. the top of the relief volume
        t_b = t_max  # the point fetched next
        t_a = t_max  # the ray is free of crossings on [t_a, t_max] (the last cone's boundary)
        t_exit = t_max  # the landing after a cone step (4., 6.), and the way back (5.)
        t_p = t_max  # the last point fetched above the surface, and its gap
        g_p = 0.0
        longer = False  # the landing is a longer step's (5.)
        creeping = False  # a longer step failed its check since the cone was last wide
        n_fetch = 0
        kept_lo = math.inf  # a stretch [kept_lo, kept_hi] free of crossings that a landing
        kept_hi = -math.inf  # whose check failed freed (5.)
        t = t_max
        done = False
        missed = False
        while n_fetch < max_steps:
            cj = _cell_at(t_b, cols, wrap, pu, du)
            ci = _cell_at(t_b, rows, wrap, pv, dv)
            h = bilinear(heights, wrap, pu + t_b * du, pv + t_b * dv)
            # the cone at the point: the narrowest of its cell's corners (the apex at the
            # interpolated surface), and the own cone of the corner ahead (3.)
            c, h_k, c_k, h_b, c_b = _quad_cones(texture, wrap, ci, cj, ki, kj)
            n_fetch += 1
            ray_h = t_b / t_max
            at_end = t_b <= t_end  # the ray is where it leaves the volume
            if at_end and bottom:
                d = h - ray_floor  # the bottom of the volume: under the surface by definition
            elif not silhouettes:
                d = h - ray_h
            else:
                d = h - (ray_h + lift * ((1.0 - ray_h) * (1.0 - ray_h)))
            t = t_b
            gap = -d
            drop_c = _cone_drop(c, gap, a, b, lift, ray_h)  # 3. the conservative cone step
            c_step = c  # the cone the step is taken in
            if lift >= 0.0 and h_k >= 0.0:
                # ... or, where longer, the step in the own cone of the cell's corner ahead
                # (flat or convex: the bent ray lies above the straight one from the point)
                drop_k = _corner_drop(c_k, gap + h - h_k, (pu + t_b * du) - (cj + kj + 0.5) / cols,
                                      (pv + t_b * dv) - (ci + ki + 0.5) / rows, mu, mv, r)
                if drop_k > drop_c:
                    drop_c = drop_k
                    c_step = c_k
            covered = longer and d < 0.0
            failed = False
            if covered:
                # 5. above the surface after a longer step: covered back to t_a by the landing
                # point's cone, c·(g_n + u·rise) > u·r (× (1 − g)), or back to the cone step's
                # landing (below)
                u = (t_a - t_b) / t_max
                rise = 1.0
                if silhouettes:
                    # the bent ray's rise over the part, per unit of H, bounded below by a line
                    # (its tangent where convex, its chord where concave)
                    rise = 1.0 - 2.0 * lift * (1.0 - ray_h) + min(lift, 0.0) * u
                failed = not c * (u * rise - d) > u * r * (1.0 - c)
                if failed and lift == 0.0 and h_b >= 0.0:
                    # ... or by the own cone of the cell's corner behind it (the one the ray
                    # comes from): a segment whose two ends lie in a cone lies in it
                    wu = (pu + t_b * du) - (cj + 1 - kj + 0.5) / cols
                    wv = (pv + t_b * dv) - (ci + 1 - ki + 0.5) / rows
                    g_b = h - h_b - d
                    failed = not (_inside_cone(c_b, g_b, wu, wv) and _inside_cone(
                        c_b, g_b + u, wu + u * mu, wv + u * mv))
                covered = not failed
            # 4. the landing's cell, exactly, on to where the ray leaves it: from the point where
            # its cone covered the step behind it (5.), else from t_a where the cell holds it,
            # else (after a longer step that landed under the surface, or a landing that passed
            # cells, 6.) from where the ray enters the cell; the quad is in hand, so the part
            # ahead of the point is solved too, and a crossing there is the hit
            if covered:
                t_hi = t_b
            else:
                entry = min(_cell_entry(cj, sx, cols, wrap, kx, ox),
                            _cell_entry(ci, sy, rows, wrap, ky, oy))
                t_hi = entry if entry < t_a - nudge else t_a
            t_free = max(max(_cell_exit(cj, sx, cols, wrap, kx, ox),
                             _cell_exit(ci, sy, rows, wrap, ky, oy)), t_end)
            found, t_root = _solve_cell(heights, wrap, ci, cj, t_free, t_hi, pu, pv, du, dv, a,
                                        s, q, t_max)
            if failed:
                # 5. the check failed: the ray goes back to the cone step's landing; what the
                # landing frees ahead of it is kept (its cone step, and its cell where its quad
                # holds no root), and a cone step of the walk that reaches it goes on to its far
                # end (3.; not where landings pass cells, 6.: a bracket past it would take its
                # secant from a point further off, measured to cost accuracy)
                if skip_t == 0.0:
                    kept_lo = t_b - drop_c * t_max
                    kept_hi = t_b
                    if not found:
                        kept_lo = min(kept_lo, t_free)
                        kept_hi = t_hi
                t_b = t_exit
                longer = False
                creeping = True
                continue
            if found:
                if t_hi < t_a and t_root >= t_hi and not covered:
                    # under already where the ray enters the cell: the crossing lies in the
                    # step's uncovered part [t_hi, t_a], at most 2·budget texels; its secant
                    # point, kept within min(budget, 1) texels of both ends where the part is
                    # at most twice that (so never more than that off; always, at budgets up
                    # to a texel), else within the part
                    half = rest_budget / per_t
                    if t_a - t_hi > 2.0 * half:
                        half = t_a - t_hi
                    t_root = min(max(t_b + (t_p - t_b) * d / (d + g_p), max(t_hi, t_a - half)),
                                 min(t_a, t_hi + half))
                t = t_root
                done = True
                break
            if at_end:
                missed = True  # where the ray leaves the volume through its top
                break
            t_p = t_b
            g_p = gap
            # the paper's update with the cone's gain, formula (5); where the cone's boundary
            # lies in the point's own cell, the cell's solve reaches further
            t_a = min(t_b - drop_c * t_max, t_free)
            if kept_lo < t_a <= kept_hi:
                t_a = kept_lo  # 5.: the stretch a failed check's landing freed
            if bottom and (t_a - t_end) * per_t <= 2.0 * rest_budget:
                # 1. again: the rest of the ray, where the crossing is, spans at most two texels
                # (two budgets below one): no further fetch; where the tangent of the point's
                # patch at the cell's exit meets the ray, kept within that share of the budget
                # of both ends
                f0, f1, _ = _cell_poly(heights, wrap, ci, cj, t_free, pu, pv, du, dv, a, s, q,
                                       t_max)
                t = t_free - f0 / f1 if f1 < 0.0 else 0.5 * (t_a + t_end)
                t = min(max(t, t_a - rest_budget / per_t), t_end + rest_budget / per_t)
                done = True
                break
            # 4. the landing: the far side of the cell that holds the cone's boundary (6.: with
            # a budget over a texel, the point budget − 1 texels past it, the cells between
            # taken as empty); where that is the end of the volume, the patch there holds the
            # rest of the ray
            t_land = t_a - skip_t - nudge
            if t_land <= t_end:
                t_a = max(t_a, t_end)
                t_b = t_end
                longer = False
                continue
            ex = _cell_exit(_cell_at(t_land, cols, wrap, pu, du), sx, cols, wrap, kx, ox)
            ey = _cell_exit(_cell_at(t_land, rows, wrap, pv, dv), sy, rows, wrap, ky, oy)
            if max(ex, ey) <= t_end:
                t_b = t_end
                longer = False
                continue
            t_exit = max(ex, ey) + 0.5 * nudge
            # 5. a longer step where the cone is wide or the surface near (none where nothing
            # rises anywhere: the cone step lands on the highest plane, which the relief may
            # touch)
            wide = drop_c * per_h >= 2.0 * budget
            if wide:
                creeping = False
            near = gap * per_h <= 2.0 * budget
            drop = max(min(overrelax * drop_c, drop_c + reach_h), drop_c + floor_h)
            t_long = t_p - drop * t_max
            longer = c_step < 1.0 and t_long < t_exit and (wide or (near and not creeping))
            t_b = max(t_long, t_end) if longer else t_exit
        if missed:
            t = t_end
        t_out[k] = min(max(t, t_end), t_max)
        fetches[k] = n_fetch
        iterations[k] = n_fetch
        converged[k] = done and not missed
        hit[k] = not missed


def relief_floor(heights: np.ndarray) -> float:
    """The bottom of the relief volume the method traces in (2.): one 16-bit code below the
    lowest height of the map, as its R channel stores it (to the nearest code), so that a ray at
    that height is under the surface everywhere, by at least a code (0 where the map reaches 0).

    The shader reads it as the uniform ``u_relief_floor`` (0, its value where an integration
    does not set it, is always safe: the bottom of the normalised heights).
    """
    code = int(np.rint(float(np.min(heights)) * 65535.0))
    return max(code - 1, 0) / 65535.0


def _map_uniforms(field):
    return {"u_relief_floor": relief_floor(field.heights)}


def _prepare(field, **params):
    cones, built = conemap.cone_map(field, "conservative")
    # height and encoded cone in 16-bit channels, as shipped; the cone rounded down (narrower)
    texture = conemap.pack_rg16(field.heights, cones)
    # the exact cell solve reads the same 16-bit heights as the R channel
    heights = frozen(texture[..., 0])
    report = Precompute("conservative cone map", built.seconds, int(texture.size * 2),
                        built.cached)
    return (texture, heights, relief_floor(field.heights)), report


def _textures(field, data):
    texture = data[0]
    return (TextureMap("rk_cone_map", (texture,), "unorm16", ("height", "cone ratio"),
                       "h = (texel & 0xFFFF)/65535; encoded cone G = (texel >> 16)/65535, the "
                       "texel's own conservative cone ratio c = G/(1 - G) (horizontal texture "
                       "units per unit of normalised height; G = 1: no relief rises anywhere); "
                       "the shader reads a texel quad: the height bilinear, the point's cone the "
                       "narrowest of the four, and the own cone of the corner the ray heads for",
                       filtering="nearest", wrap=field.wrap,
                       rounding="height to nearest; G rounded down (a cone never wider than "
                       "built)", upload="packed"),)


def _kernel(field, rays, prepared, *, max_steps, budget, overrelax, silhouettes):
    texture, heights, floor = prepared
    p0 = rays.p0
    _, _, vu, vv, vh = rays.columns()
    n = vu.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    _robust(frozen(texture), heights, field.wrap, frozen(p0[:, 0]), frozen(p0[:, 1]), vu, vv, vh,
            rays.scale, max_steps, budget, overrelax, rays.bend_column(), silhouettes,
            floor, t, fetches, iterations, converged, hit)
    if silhouettes:
        return t, fetches, iterations, converged, hit
    return t, fetches, iterations, converged


register(Method(
    name="iterative_robust",
    kind="own",
    summary="the paper's update from the top, each step a conservative cone step certified "
    "by the landing's cell (solved exactly) or, longer, verified by the landing's cone",
    reference="this project (after the paper, formulas (4)–(5))",
    params=(
        Param("budget", 1.0, "the accepted error in texels: a longer step goes at most "
              "2·budget texels past its cone and is taken where the cone step or the gap spans "
              "2·budget texels, a crossing it brackets is returned to within that; a rest of the "
              "ray within 2·min(budget, 1) texels takes no fetch, answered within min(budget, "
              "1); over a texel, each cone step's landing passes budget − 1 texels of cells "
              "taken as empty", minimum=0.0),
        Param("overrelax", 1.3, "a longer step is this many cone steps, verified by the cone at "
              "the landing point", minimum=1.0, maximum=4.0),
        Param("max_steps", 256, "fetches at most (a cap on the lanes' tail)",
              minimum=1, maximum=4096),
        SILHOUETTES,
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
    map_uniforms=_map_uniforms,
    curved_silhouettes=True,
))
