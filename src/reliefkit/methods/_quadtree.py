"""Stepping a ray through the nodes of the max mip, shared by ``qdm`` and ``maxmip``.

The ray goes down from the top of the relief volume (``t`` decreasing), as in ``exact``'s walk,
whose cell arithmetic it shares (:mod:`reliefkit.methods._walk`): the ray's position is the
level-0 cell ``(ci, cj)`` it occupies just below ``t`` (unwrapped integers, located by the same
boundary formula that gives the exits), and the node it reads at level ``k`` is the one over that
cell (:mod:`reliefkit.materials.maxmip`). A node's exit is where the ray leaves the node's
footprint; an axis along which a node covers every cell (its level has one texel on a tiling
field; the first and last nodes of a clamped field reach beyond the edges) is never left.
"""

from __future__ import annotations

import numpy as np

from .._numba import device, frozen, njit
from ..materials.maxmip import node_cells
from ._walk import _exit_t, _locate


def routine(fn):
    """Compile a per-ray routine once, to be called (not inlined) by the kernels that use it."""
    return njit(cache=True, nogil=True, fastmath=False)(fn)


@device
def node_key(cell, level, cells, size, wrap):
    """Identity of the node over ``cell`` along one axis (its first cell; 0 where one node
    covers every cell, so that crossing tiles on a one-texel level is no change of node)."""
    if wrap and size == 1:
        return np.int64(0)
    first, _ = node_cells(cell, level, cells, size, wrap)
    return first


@device
def axis_exit(cell, level, cells, size, step, wrap, p0, velocity):
    """The t at which the ray, going down, leaves the node over ``cell`` along one axis (−1:
    never)."""
    if step == 0 or (wrap and size == 1):
        return -1.0
    first, last = node_cells(cell, level, cells, size, wrap)
    return _exit_t(last if step > 0 else first, step, cells, wrap, p0, velocity)


@device
def node_exit(rows, cols, level, ci, cj, sx, sy, wrap, p0u, p0v, vu, vv, t_end):
    """The t at which the ray leaves the node of ``level`` over cell ``(ci, cj)`` (``t_end``:
    never, the ray leaves the relief volume inside it: 0, its bottom, on a flat surface)."""
    ex = axis_exit(cj, level, cols[0], cols[level], sx, wrap, p0u, vu)
    ey = axis_exit(ci, level, rows[0], rows[level], sy, wrap, p0v, vv)
    return max(ex, ey, t_end)


@device
def same_node(rows, cols, level, ci, cj, ci_b, cj_b, wrap):
    """Whether cells ``(ci, cj)`` and ``(ci_b, cj_b)`` lie under one node of ``level``."""
    return (node_key(ci, level, rows[0], rows[level], wrap)
            == node_key(ci_b, level, rows[0], rows[level], wrap)
            and node_key(cj, level, cols[0], cols[level], wrap)
            == node_key(cj_b, level, cols[0], cols[level], wrap))


@device
def locate(t, sx, sy, rows, cols, wrap, p0u, p0v, vu, vv):
    """The cell ``(ci, cj)`` the ray occupies just below ``t``."""
    return (_locate(t, sy, rows[0], wrap, p0v, vv), _locate(t, sx, cols[0], wrap, p0u, vu))


def columns(rays):
    """(P0_u, P0_v, V_u, V_v, V_h) as read-only contiguous float64 columns (the walk starts
    from P0)."""
    p0 = rays.p0
    _, _, vu, vv, vh = rays.columns()
    return frozen(p0[:, 0]), frozen(p0[:, 1]), vu, vv, vh
