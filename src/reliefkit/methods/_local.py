"""The single-step methods, defined from the anchor (DESIGN §2): one kernel, one mode each.

With ``Q = uv_mesh`` and ``g = s·h(Q) − t_ref·V_h`` (surface height minus ray height at the
anchor): ``flat``/``normal`` t = t_ref; ``parallax`` t = t_ref + g/V_h; ``offset_limiting``
t = t_ref + g; ``angle_offset`` t = t_ref + g·sqrt(1 + θ²), θ = arccos V_h.

With the ``silhouettes`` option (``reliefkit.methods._silhouette``) the ray height is the bent
one, ``z(t) = t·V_h + q·(t_max − t)²``: ``g = s·h(Q) − z(t_ref)``; ``parallax`` returns where the
bent ray comes down to the height ``s·h(Q)`` (the root of a quadratic, a miss where it never
does); ``offset_limiting`` and ``angle_offset`` keep their step; a point below ``t_lo`` has left
the volume (a miss where the ray leaves through the top; the bottom where it reaches it).
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import kernel, prange
from ..materials.sampling import bilinear
from ._silhouette import ray_height, volume_exit
from .rays import Rays

NO_OFFSET, PARALLAX, OFFSET_LIMITING, ANGLE_OFFSET = 0, 1, 2, 3


@kernel
def _single_step(heights, wrap, um, vm, vh, s, ref_factor, mode, t_out, fetches):
    for k in prange(um.shape[0]):
        t_max = s / vh[k]
        t_ref = ref_factor * t_max
        if mode == NO_OFFSET:
            t_out[k] = t_ref
            fetches[k] = 0
            continue
        g = s * bilinear(heights, wrap, um[k], vm[k]) - t_ref * vh[k]
        if mode == PARALLAX:
            t = t_ref + g / vh[k]
        elif mode == OFFSET_LIMITING:
            t = t_ref + g
        else:
            theta = math.acos(vh[k])
            t = t_ref + g * math.sqrt(1.0 + theta * theta)
        # Mathematically inside [0, t_max]; the clamp only absorbs rounding at the ends.
        t_out[k] = min(max(t, 0.0), t_max)
        fetches[k] = 1


@kernel
def _bent_single_step(heights, wrap, um, vm, vh, s, ref_factor, mode, bend, t_out, fetches, hit):
    for k in prange(um.shape[0]):
        t_max = s / vh[k]
        t_ref = ref_factor * t_max
        q = bend[k]
        t_lo, reaches_bottom = volume_exit(vh[k], s, t_max, q)
        h = bilinear(heights, wrap, um[k], vm[k])
        g = s * h - ray_height(t_ref, vh[k], t_max, q)
        inside = True
        if mode == PARALLAX:
            # the largest t at which z(t) = s·h: q·τ² − V_h·τ + s·(1 − h) = 0, τ = t_max − t
            depth = s - s * h
            disc = vh[k] * vh[k] - 4.0 * q * depth
            if disc >= 0.0:
                t = t_max - 2.0 * depth / (vh[k] + math.sqrt(disc))
            else:
                t = t_lo
                inside = False
        elif mode == OFFSET_LIMITING:
            t = t_ref + g
        else:
            theta = math.acos(vh[k])
            t = t_ref + g * math.sqrt(1.0 + theta * theta)
        if t < t_lo:  # (parallax's root is never below t_lo: only rounding lands there)
            inside = inside and (reaches_bottom or mode == PARALLAX)
            t = t_lo
        t_out[k] = min(t, t_max)
        fetches[k] = 1
        hit[k] = inside


def single_step(field, rays: Rays, mode: int, silhouettes: bool = False):
    """Run one of the single-step forms on flat rays; returns the kernel tuple (with ``hit``
    when ``silhouettes``)."""
    um, vm, _, _, vh = rays.columns()
    n = um.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    if not silhouettes:
        _single_step(field.heights, field.wrap, um, vm, vh, rays.scale, rays.ref_factor, mode, t,
                     fetches)
        return t, fetches, np.ones(n, dtype=np.int32), np.ones(n, dtype=bool)
    hit = np.empty(n, dtype=np.bool_)
    _bent_single_step(field.heights, field.wrap, um, vm, vh, rays.scale, rays.ref_factor, mode,
                      rays.bend_column(), t, fetches, hit)
    return t, fetches, np.ones(n, dtype=np.int32), hit.copy(), hit
