"""The linear search from the top of the relief volume, shared by steep, pom, relief and secant.

The ray is sampled at ``n + 1`` layers ``t_k = t_max·(1 − k/n)``, k = 0..n, from the top
(``t_max = s/V_h``) down to the bottom plane, and the search stops at the first sample under the
surface, ``f(t_k) = s·h(P(t_k)) − t_k·V_h ≥ 0`` (McGuire & McGuire 2005). The bottom sample
(k = n, t = 0) always satisfies it, so every ray finds a bracket.

Fetch rule (DESIGN §2): each sampled layer is one height fetch. The height read at the previous
layer is kept (as its gap ``f``), so the bracket handed to a refinement — the last sample above and
the first below — costs nothing more; interpolating between them (pom, the first secant step's
end points) re-reads nothing.

With ``early_exit=False`` every layer is sampled, as GPU shaders with a fixed-count loop do: the
gaps of all layers are kept, then the first one under the surface is picked, so the bracket is the
same and every sample feeds the result (none can be optimised away, which keeps the cost honest).

With the ``silhouettes`` option (:mod:`reliefkit.methods._silhouette`) the search runs on the bent
ray: the same n + 1 layers spread over ``[t_lo, t_max]``, the gap taken against the bent ray
height, and no bracket (a miss) when the ray leaves the volume through its top with every sample
above the surface. One function, :func:`bent_linear_search`, does both: with no bend its samples
and gaps are the straight ray's to the bit.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import device, frozen
from ..materials.sampling import bilinear
from ._silhouette import SILHOUETTES, bent_gap, ray_height, volume_exit
from .registry import Param

#: the most layers a search may be asked for
MAX_LAYERS = 4096


def layer_params(n_min: int, n_max: int, layers: int) -> tuple[Param, ...]:
    """The layer-count parameters shared by every linear-search method, with its defaults."""
    return (
        Param("n_min", n_min, "layers at normal incidence (adaptive count, V_h = 1)", minimum=1,
              maximum=MAX_LAYERS),
        Param("n_max", n_max, "layers at grazing incidence (adaptive count, V_h → 0)", minimum=1,
              maximum=MAX_LAYERS),
        Param("layers", layers, "a fixed layer count for every ray; 0 = adaptive "
              "n = round(mix(n_max, n_min, V_h))", minimum=0, maximum=MAX_LAYERS),
        Param("early_exit", True, "stop at the first sample under the surface; false samples "
              "every layer (the same result, n + 1 fetches)"),
        SILHOUETTES,
    )


def search_columns(rays) -> tuple[np.ndarray, ...]:
    """(P0_u, P0_v, V_u, V_v, V_h, t_max) as read-only contiguous float64 columns: search
    methods start at P0 and end at the top of the volume."""
    p0 = rays.p0
    _, _, vu, vv, vh = rays.columns()
    return frozen(p0[:, 0]), frozen(p0[:, 1]), vu, vv, vh, frozen(rays.t_max)


#: rays per work item of a search kernel (one scratch buffer each)
CHUNK = 64


def scratch_size(n_min: int, n_max: int, layers: int, early_exit: bool) -> int:
    """Scratch values per ray that :func:`bent_linear_search` needs."""
    if early_exit:
        return 1
    return (layers if layers > 0 else max(n_min, n_max)) + 1


def check_layers(n_min: int, n_max: int) -> None:
    """A ``ValueError`` when the adaptive range is reversed."""
    if n_max < n_min:
        raise ValueError(f"n_max ({n_max}) must be ≥ n_min ({n_min})")


def run_search(search_kernel, field, rays, *, n_min: int, n_max: int, layers: int,
               early_exit: bool, silhouettes: bool = False, extra: tuple = ()):
    """Run a linear-search method's kernel on flat rays; returns the registry's kernel tuple.

    Every such kernel takes ``(heights, wrap, pu, pv, vu, vv, vh, t_max, s, n_min, n_max,
    layers, early_exit, scratch, bend, silhouettes, *extra, t, fetches, iterations, converged,
    hit)``; a method that has no stopping test of its own is converged wherever it hit
    (DESIGN §3). Without ``silhouettes`` every ray hits and the fifth array is left out.
    """
    check_layers(n_min, n_max)
    scratch = scratch_size(n_min, n_max, layers, early_exit)
    pu, pv, vu, vv, vh, t_max = search_columns(rays)
    n = pu.shape[0]
    t = np.empty(n)
    fetches = np.empty(n, dtype=np.int32)
    iterations = np.empty(n, dtype=np.int32)
    converged = np.empty(n, dtype=np.bool_)
    hit = np.empty(n, dtype=np.bool_)
    search_kernel(field.heights, field.wrap, pu, pv, vu, vv, vh, t_max, rays.scale, n_min, n_max,
                  layers, early_exit, scratch, rays.bend_column(), silhouettes, *extra, t,
                  fetches, iterations, converged, hit)
    if silhouettes:
        return t, fetches, iterations, converged, hit
    return t, fetches, iterations, converged


@device
def layer_count(vh, n_min, n_max, layers):
    """``layers`` if fixed, else ``round(mix(n_max, n_min, V_h))``, rounded half up."""
    if layers > 0:
        return layers
    n = math.floor(n_max + (n_min - n_max) * vh + 0.5)
    return max(n, 1)


@device
def bent_linear_search(heights, wrap, pu, pv, vu, vv, vh, s, t_max, q, n, early_exit, gaps):
    """March ``n`` layers from the top of the bent ray; return the bracket around the first
    sample under the surface (:mod:`reliefkit.methods._silhouette`; ``q = 0``: the straight ray).

    The n + 1 layers are ``t_k = t_lo + (n − k)·(t_max − t_lo)/n`` (k = 0 is ``t_max``); where the
    ray reaches the bottom its last sample is under the surface by definition (height 0), so
    there is always a bracket, as on the plane. Where it leaves through the top and no sample is
    under the surface, ``k = −1`` (a miss) with ``t_below = t_lo``. With ``q = 0``, ``t_lo = 0``
    and every sample and gap is the straight ray's, ``t_k = t_max·(1 − k/n)`` and
    ``s·h − t_k·V_h``, to the bit (``tests/methods/test_silhouettes.py`` checks it).

    ``gaps`` is scratch space for at least ``n + 1`` values (used without early exit).
    Returns ``(k, t_above, f_above, t_below, f_below, fetches)``: ``k`` the index of the first
    sample under the surface (0 when the top sample already is: then ``h = 1`` there and the
    above-sample is meaningless), its ``t``/gap, the previous (above) sample's, and the fetches.
    """
    t_lo, reaches_bottom = volume_exit(vh, s, t_max, q)
    dt = (t_max - t_lo) / n
    found = -1
    t_below = t_lo
    f_below = 0.0
    t_above = t_max
    f_above = -1.0
    fetches = 0
    if early_exit:
        for k in range(n + 1):
            t = t_max if k == 0 else t_lo + (n - k) * dt
            h = bilinear(heights, wrap, pu + t * vu, pv + t * vv)
            fetches += 1
            if k == n and reaches_bottom:
                f = s * h  # the bottom of the volume: under the surface by definition
            else:
                f = bent_gap(h, t, vh, t_max, q, s)
            if f >= 0.0:
                found = k
                t_below = t
                f_below = f
                break
            t_above = t
            f_above = f
    else:
        for k in range(n + 1):
            t = t_max if k == 0 else t_lo + (n - k) * dt
            z = 0.0 if (k == n and reaches_bottom) else ray_height(t, vh, t_max, q)
            gaps[k] = s * bilinear(heights, wrap, pu + t * vu, pv + t * vv) - z
        fetches = n + 1
        for k in range(n + 1):
            if gaps[k] >= 0.0:
                found = k
                break
        if found >= 0:
            t_below = t_max if found == 0 else t_lo + (n - found) * dt
            f_below = gaps[found]
            if found > 0:
                t_above = t_max if found == 1 else t_lo + (n - found + 1) * dt
                f_above = gaps[found - 1]
    return found, t_above, f_above, t_below, f_below, fetches


@device
def search(heights, wrap, pu, pv, vu, vv, vh, s, t_max, q, n, early_exit, gaps, silhouettes):
    """The search of ``steep``, ``pom``, ``relief`` and ``secant``: :func:`bent_linear_search`
    on the bent ray with ``silhouettes``, else on the straight one (``q`` unused)."""
    return bent_linear_search(heights, wrap, pu, pv, vu, vv, vh, s, t_max,
                              q if silhouettes else 0.0, n, early_exit, gaps)
