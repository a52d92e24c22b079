"""Silhouettes: the ray may leave the relief volume of a curved surface (one shared mechanism).

On a flat polygon every eye ray that enters the relief volume reaches its bottom, so every pixel
finds a crossing. On a curved surface the reference surface bends away from the tangent plane
along the ray, and a ray near the outline leaves the volume again without meeting the relief:
that pixel must be discarded, so that the outline shows the relief (curved relief mapping,
Oliveira & Policarpo 2005). reliefkit carries the bending of the reference surface as one number
per ray and adds it to the ray's height; every method that supports the ``silhouettes`` option
uses the same three pieces below.

The bent ray
------------
Tangent space and ``t`` are those of DESIGN §2: ``P(t) = P0 + t·V_uv``, ``t_max = s/V_h``, and the
ray **enters the relief volume at** ``t = t_max`` — where the renderer met the top of the volume
and took the tangent frame (with the ``top`` reference plane the mesh itself; with ``bottom`` or
``middle`` the mesh offset outward by ``(1 − k)·s``). The reference surface is the local quadric
of the mesh there, ``z = ½·II(x, y)`` with ``II`` its second fundamental form in the (T, B) frame.
Over the horizontal travel ``(t_max − t)·V_uv`` from the entry it falls below the tangent plane by
``q·(t_max − t)²``, where the per-ray **bend** is

    q = −½·(L·V_u² + 2·M·V_u·V_v + N·V_v²)·w        (texture units⁻¹)

with ``(L, M, N)`` the mesh's second fundamental form in world units⁻¹ (``L = X_TT·N``; a sphere
of radius R with its outward normal has ``L = N = −1/R``, so ``q > 0`` on convex surfaces) and
``w`` the world units per texture unit. The ray's height above the bent reference surface is

    z(t) = t·V_h + q·(t_max − t)²                                     (:func:`ray_height`)

and every method compares ``s·h(P(t))`` with ``z(t)`` instead of ``t·V_h``; the gap is
``f(t) = s·h(P(t)) − z(t)`` (:func:`bent_gap`). ``uv = P0 + t·V_uv`` still holds exactly: only
the height bends. With ``q = 0`` every formula here reduces to the flat one to the bit.

Where the ray leaves the volume
-------------------------------
Going down the ray from ``t_max`` (``τ = t_max − t ≥ 0``), ``z = s − V_h·τ + q·τ²``. With
``D = V_h² − 4·q·s ≥ 0`` the ray reaches the bottom (``z = 0``) at
``τ_end = 2s / (V_h + √D)`` (the cancellation-free root; ``t_max`` when ``q = 0``) and a crossing
is certain there (``f = s·h ≥ 0``). With ``D < 0`` (convex, grazing) it turns before the bottom
and leaves through the top (``z = s``) at ``τ_end = V_h/q``; if no sample there is under the
surface the ray **misses**. :func:`volume_exit` returns ``(t_lo, reaches_bottom)`` with
``t_lo = t_max − τ_end``: the search range is ``[t_lo, t_max]`` and ``t_lo`` may be negative
(convex surfaces) or positive (concave ones).

The interface for a method (CPU kernels and GLSL alike)
-------------------------------------------------------
- a ``Param("silhouettes", False, ...)`` (:data:`SILHOUETTES`), default off, so every method
  stays as published; with it off ``bend`` is ignored;
- per ray the bend ``q`` (the kernels take ``rays.bend_column()``; GLSL ``ray.bend`` from
  ``rk_make_bent_ray``, which also sets ``ray.t_lo`` and ``ray.reaches_bottom``);
- heights compared with :func:`ray_height` (GLSL ``rk_ray_height(ray, t)``), searched over
  ``[t_lo, t_max]``: a layered search samples ``t_k = t_lo + (n − k)·(t_max − t_lo)/n`` (k = 0
  is ``t_max`` to the bit) and takes the bottom sample's height as exactly 0 where the ray
  reaches the bottom (so that it is under the surface, as on the plane); a step method that
  moves ``t`` below ``t_lo`` has left the volume;
- a method that compares the ray with a plane of height ``s·m`` (a max mip's node) asks where
  the bent ray comes down to it (:func:`plane_crossing`; GLSL ``rk_plane_crossing``), and a
  quadratic solve per cell (``_walk._solve_cell``, GLSL ``rk_solve_cell``) takes the bend too;
- a ray that leaves the volume without a crossing is reported as a miss: the kernel returns a
  fifth array ``hit`` (false there) beside ``(t, fetches, iterations, converged)``, with ``t``
  set to ``t_lo`` (finite, so that shading stays defined) and ``converged`` false; the registry
  turns it into ``Hits.valid``; GLSL returns ``rk_miss(t_lo, iterations)``. The renderers draw the
  background there, write no depth, and count the pixel as not shown.

References
----------
Oliveira, M. M., Policarpo, F. (2005). An efficient representation for surface details.
UFRGS Technical Report RP-351 (curved relief mapping: a per-vertex quadric bends the ray's
depth; fragments whose ray leaves the shell are discarded).
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import device
from .registry import Param

#: the method option; every method that supports the mechanism lists it
SILHOUETTES = Param(
    "silhouettes", False,
    "let the ray leave the relief volume of a curved surface: the reference surface bends with "
    "the per-ray curvature and a ray that exits without a hit is discarded (curved relief "
    "mapping, Oliveira & Policarpo 2005)")


@device
def ray_height(t, vh, t_max, q):
    """Height of the bent ray above the reference surface at ``t``: ``t·V_h + q·(t_max − t)²``."""
    tau = t_max - t
    return t * vh + q * (tau * tau)


@device
def bent_gap(h, t, vh, t_max, q, s):
    """``s·h − z(t)``: positive where the point of the ray at ``t`` is under the surface."""
    return s * h - ray_height(t, vh, t_max, q)


@device
def volume_exit(vh, s, t_max, q):
    """``(t_lo, reaches_bottom)``: where the bent ray leaves the relief volume below ``t_max``."""
    disc = vh * vh - 4.0 * q * s
    if disc >= 0.0:
        return t_max - 2.0 * s / (vh + math.sqrt(disc)), True
    return t_max - vh / q, False


@device
def ray_volume(vh, s, t_max, q, silhouettes):
    """``(t_end, reaches_bottom, q)``: where a ray leaves the relief volume and the bend it
    follows — with ``silhouettes`` those of :func:`volume_exit`, else the flat ray's (its
    bottom, ``t = 0``, and no bend)."""
    if silhouettes:
        t_end, bottom = volume_exit(vh, s, t_max, q)
        return t_end, bottom, q
    return 0.0, True, 0.0


@device
def plane_crossing(m, vh, s, t_max, q):
    """The largest ``t`` at which the bent ray comes down to the height ``s·m`` (``m ≤ 1``).

    ``s·m/V_h`` on the straight ray (``q = 0``, to the bit); ``−inf`` where the ray turns above
    that height (a convex surface, ``V_h² < 4·q·s·(1 − m)``): it never comes down to it.
    """
    if q == 0.0:
        return s * m / vh
    depth = s - s * m
    disc = vh * vh - 4.0 * q * depth
    if disc < 0.0:
        return -math.inf
    return t_max - 2.0 * depth / (vh + math.sqrt(disc))


def bend_values(curvature: np.ndarray, view: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Per-ray bend ``q`` (texture units⁻¹) from the mesh's second fundamental form.

    Parameters
    ----------
    curvature : (N, 3)
        ``(L, M, N)`` in the (T, B) frame, world units⁻¹ (``L = X_TT·N``).
    view : (N, 3)
        Unit tangent-space vectors toward the eye.
    scale : (N,) or float
        World units per texture unit.
    """
    vu, vv = view[:, 0], view[:, 1]
    second = curvature[:, 0] * vu * vu + 2.0 * curvature[:, 1] * vu * vv \
        + curvature[:, 2] * vv * vv
    return -0.5 * second * scale
