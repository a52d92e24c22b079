"""The first crossing of rays with an implicit surface ``g(X) = 0`` (``g > 0`` outside).

Used where a surface has no closed-form intersection: the torus, the relief volume's offset top
on surfaces whose texture scale varies, and the curved ground truth (the displaced surface).
The march is sphere tracing with a Lipschitz bound ``L`` of ``g`` (``|g(X) − g(Y)| ≤ L·|X − Y|``):
a step of ``g/L`` cannot pass a crossing. Near the surface the steps are kept at least
``min_step`` long, and the first sample with ``g ≤ 0`` brackets the crossing, which bisection
then pins down to ``tol`` in the ray parameter. A crossing in and out within one ``min_step``
(a graze thinner than it) can be stepped over; callers pick ``min_step`` far below what they
resolve.

References
----------
Hart, J. C. (1996). Sphere tracing: a geometric method for the antialiased ray tracing of
implicit surfaces. The Visual Computer 12(10).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def ray_sphere_span(origin: np.ndarray, directions: np.ndarray, centre: np.ndarray,
                    radius: float) -> tuple[np.ndarray, np.ndarray]:
    """``(enter, leave)`` ray parameters of unit rays through a sphere (``enter > leave`` where
    the ray misses it); ``enter`` is at least 0."""
    offset = origin - centre
    b = directions @ offset
    c = float(offset @ offset) - radius * radius
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    enter = np.maximum(-b - root, 0.0)
    leave = np.where(disc >= 0.0, -b + root, -1.0)
    return enter, leave


def first_crossing(
    origin: np.ndarray,
    directions: np.ndarray,
    g: Callable[[np.ndarray, np.ndarray], np.ndarray],
    lipschitz: float,
    start: np.ndarray,
    stop: np.ndarray,
    *,
    min_step: float,
    tol: float = 1e-12,
    max_steps: int = 100_000,
) -> tuple[np.ndarray, np.ndarray]:
    """The smallest ``λ ∈ [start, stop]`` with ``g(origin + λ·d) ≤ 0`` for each ray.

    Parameters
    ----------
    origin : (3,)
    directions : (N, 3) unit vectors
    g : callable
        ``g(points, index)`` for points (M, 3) of the rays ``index`` (M,), vectorised.
    lipschitz : float
        A bound on ``|∇g|`` over the region marched.
    start, stop : (N,)
        Where each ray's march begins and ends.
    min_step : float
        The shortest step (world units).
    tol : float
        Bisection stops when the bracket is this narrow (world units).

    Returns
    -------
    (hit (N,) bool, distance (N,))
        Distance is meaningful only where hit.
    """
    n = directions.shape[0]
    lam = np.array(start, dtype=np.float64, copy=True)
    hit = np.zeros(n, dtype=bool)
    below = np.zeros(n)  # the first sample at or under the surface
    above = np.array(lam, copy=True)  # the last sample above it
    active = np.flatnonzero(lam <= stop)
    for _ in range(max_steps):
        if active.size == 0:
            break
        points = origin[None, :] + lam[active, None] * directions[active]
        value = g(points, active)
        under = value <= 0.0
        done = active[under]
        hit[done] = True
        below[done] = lam[done]
        going = active[~under]
        above[going] = lam[going]
        lam[going] += np.maximum(value[~under] / lipschitz, min_step)
        active = going[lam[going] <= stop[going]]
    # the march may stop past `stop` between two samples: a last sample at `stop` decides
    tail = np.flatnonzero(~hit & (above < stop) & (start <= stop))
    if tail.size:
        value = g(origin[None, :] + stop[tail, None] * directions[tail], tail)
        under = value <= 0.0
        hit[tail[under]] = True
        below[tail[under]] = stop[tail[under]]
    bracketed = np.flatnonzero(hit & (below > above))
    lo, hi = above[bracketed], below[bracketed]
    while bracketed.size:
        wide = hi - lo > tol
        if not wide.any():
            break
        mid = 0.5 * (lo + hi)
        value = g(origin[None, :] + mid[:, None] * directions[bracketed], bracketed)
        under = value <= 0.0
        hi = np.where(under & wide, mid, hi)
        lo = np.where(~under & wide, mid, lo)
    distance = below.copy()
    distance[bracketed] = hi
    return hit, distance
