"""``cone``: relaxed cone stepping on a relaxed cone map, then a binary search.

The march works in normalised units: the ray's height ``z = t·V_h/s`` runs from 1 (the top of
the relief volume) down, and its *ray ratio* ``r = s·tan θ`` is its horizontal travel in texture
units per unit of ``z``. Each of ``cone_steps`` steps (15 by default) reads the height ``h`` and
the cone ratio ``c`` at the ray's position and moves the ray down to the boundary of the cone
standing on the surface below it, ``δ = c·(z − h)/(c + r)``; a point on or under the surface ends
the march (it would not move). A relaxed cone step never passes more than one crossing
(``reliefkit.materials.conemap``), so the last point above the surface and the first point under
it bracket the visible crossing, and ``binary_steps`` bisections (6 by default) refine it; the
result is the final bracket's point under the surface. When the steps end above the surface (the
ray approached it from above without piercing it), the bracket is the last step.

Fetch rule (DESIGN §2): the height and the cone ratio are the two channels of one RG texture, as
in the published shader, so each cone step is one fetch, and each bisection one more (only its
height channel is used). The cone map is built once per height field and reported as
precomputation (``Hits.precompute``); ``converged`` is true where a point under the surface was
found. The reference plane is ignored: the march spans the relief volume from ``P0``.

With ``silhouettes`` (:mod:`reliefkit.methods._silhouette`) the march follows the bent ray of a
curved surface: ``z`` still measures the position along the ray (``t = z·t_max``, the uv
straight), the gap in each step and test is taken against the bent ray height
``Z = z + (q·t_max²/s)·(1 − z)²``, and the march runs down to ``z_lo = t_lo/t_max``. A step
that passes ``z_lo`` stops there: where the ray reaches the bottom of the volume, that point is
under the surface by definition (a bracket, as the flat march's ``z = 0``); where it leaves
through the top, the ray missed — the top of the volume is above every relief, and a relaxed
step never passes more than one crossing, so the step did not pass into the relief and out.

References
----------
Policarpo, F., Oliveira, M. M. (2007). Relaxed cone stepping for relief mapping. In H. Nguyen
(ed.), GPU Gems 3, chapter 18. Addison-Wesley.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import device, frozen, kernel, prange
from ..materials.conemap import cone_map, pack_rg16
from ..materials.maps import TextureMap
from ..materials.precompute import Precompute
from ..materials.sampling import bilinear_rg
from ._march import search_columns
from ._silhouette import SILHOUETTES, volume_exit
from .registry import Method, Param, register


@device
def cone_step(z, h, c, ray_ratio):
    """The ray height after one relaxed cone step from height ``z`` over surface height ``h``."""
    gap = z - h
    if gap <= 0.0:
        return z
    return z - c * gap / (c + ray_ratio)


@kernel
def _cone(texture, wrap, pu, pv, vu, vv, vh, t_max, s, cone_steps, binary_steps, bend,
          silhouettes, t_out, fetches, iterations, converged, hit):
    for i in prange(pu.shape[0]):
        to_t = t_max[i]  # t per unit of normalised height: z = 1 is the registry's t_max
        ray_ratio = to_t * math.sqrt(vu[i] * vu[i] + vv[i] * vv[i])
        lift = 0.0  # the bend in units of s per unit of z², q·t_max²/s
        t_end = 0.0  # where the ray leaves the volume: its bottom on a flat surface
        bottom = True
        if silhouettes:
            lift = bend[i] * to_t * to_t / s
            t_end, bottom = volume_exit(vh[i], s, to_t, bend[i])
        z_end = t_end / to_t
        z = 1.0
        z_above = 1.0
        count = 0
        steps = 0
        below = False
        missed = False
        at_end = False
        for _ in range(cone_steps):
            t = z * to_t
            h, c = bilinear_rg(texture, wrap, pu[i] + t * vu[i], pv[i] + t * vv[i])
            count += 1
            steps += 1
            height = z
            if silhouettes:
                # the bottom of the volume is under the surface by definition
                height = 0.0 if (at_end and bottom) else z + lift * ((1.0 - z) * (1.0 - z))
            if height <= h:
                below = True
                break
            z_above = z
            if silhouettes:
                z = z - c * (height - h) / (c + ray_ratio)  # the relaxed step on the bent gap
            else:
                z = cone_step(z, h, c, ray_ratio)
            if silhouettes and z <= z_end:
                if not bottom:
                    missed = True
                    break
                z = z_end
                at_end = True
        if missed:
            t_out[i] = t_end
            below = False
        elif below and z == 1.0:
            t_out[i] = to_t  # the top of the volume is on the surface (h = 1): exact
        else:
            z_below = z
            for _ in range(binary_steps):
                z_mid = 0.5 * (z_above + z_below)
                t = z_mid * to_t
                h, _ = bilinear_rg(texture, wrap, pu[i] + t * vu[i], pv[i] + t * vv[i])
                count += 1
                steps += 1
                height = z_mid
                if silhouettes:
                    height = z_mid + lift * ((1.0 - z_mid) * (1.0 - z_mid))
                if height <= h:
                    z_below = z_mid
                    below = True
                else:
                    z_above = z_mid
            t_out[i] = min(max(z_below * to_t, t_end), to_t)
        fetches[i] = count
        iterations[i] = steps
        converged[i] = below
        hit[i] = not missed


def _prepare(field, *, cone_steps, binary_steps):
    cones, built = cone_map(field, "relaxed")
    # as the published map ships: the height and the cone ratio (≤ 1) in unorm channels, here
    # 16-bit; the ratio rounded down, so a cone is never wider than built
    texture = pack_rg16(field.heights, cones, encode=False)
    return texture, Precompute("relaxed cone map", built.seconds, int(texture.size * 2),
                               built.cached)


def _textures(field, texture):
    return (TextureMap("rk_cone_map", (texture,), "unorm16", ("height", "relaxed cone ratio"),
                       "h = R; c = G (horizontal texture units per unit of normalised height, "
                       "at most 1)", mipmaps="auto", wrap=field.wrap,
                       rounding="height to nearest; G rounded down (a cone never wider than "
                       "built)"),)


def _kernel(field, rays, prepared, *, cone_steps, binary_steps, silhouettes):
    pu, pv, vu, vv, vh, t_max = search_columns(rays)
    n = pu.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    _cone(frozen(prepared), field.wrap, pu, pv, vu, vv, vh, t_max, rays.scale, cone_steps,
          binary_steps, rays.bend_column(), silhouettes, t, fetches, iterations, converged, hit)
    if silhouettes:
        return t, fetches, iterations, converged, hit
    return t, fetches, iterations, converged


register(Method(
    name="cone",
    kind="peer",
    summary="relaxed cone stepping on a relaxed cone map (15 steps) + binary search (6 steps)",
    reference="Policarpo & Oliveira 2007 (GPU Gems 3, ch. 18)",
    params=(
        Param("cone_steps", 15, "relaxed cone steps from the top, one RG fetch (height + cone) "
              "each", minimum=1, maximum=4096),
        Param("binary_steps", 6, "bisection steps between the last point above the surface and "
              "the point below, one fetch each", minimum=0, maximum=64),
        SILHOUETTES,
    ),
    kernel=_kernel,
    prepare=_prepare,
    textures=_textures,
))
