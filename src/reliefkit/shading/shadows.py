"""Self-shadowing: march from each hit toward each light through the height field.

The march starts on the relief surface at the found uv, at height ``z0 = s·h(uv)`` (one fetch: the
surface height, not the ray height a method stopped at, so an inexact method does not shadow
itself), and samples ``steps`` points evenly up to where the light ray leaves the relief volume
(``z = s``): ``Q_i = uv + τ_i·L_uv`` at height ``z_i = z0 + τ_i·L_h``, ``τ_i = i·τ_top/steps``.
The blocker height at sample i is ``Δ_i = (s·h(Q_i) − z_i)/s`` (units of s).

- ``hard``: visibility 0 at the first sample with ``Δ_i > bias``, else 1.
- ``soft`` (after Tatarchuk 2006, parallax occlusion mapping's soft shadows): near blockers darken
  more than far ones, ``visibility = clamp(1 − max_i(w_i·(Δ_i − bias))/penumbra, 0, 1)`` with
  ``w_i = 1 − (i − 1)/steps``; the march stops once visibility reaches 0. Both modes ignore the
  same small blockers (``Δ_i ≤ bias``), so a soft shadow is never darker than the hard one.

Every height read counts in ``shadow_fetches``, apart from the method's own fetches (DESIGN §2).

References
----------
Tatarchuk, N. (2006). Dynamic parallax occlusion mapping with approximate soft shadows.
Proc. I3D '06, 63–69.
"""

from __future__ import annotations

import numpy as np

from .._numba import frozen, kernel, prange
from ..materials.field import HeightField
from ..materials.sampling import bilinear

SHADOW_MODES: tuple[str, ...] = ("none", "hard", "soft")
_HARD, _SOFT = 1, 2


@kernel
def _march(heights, wrap, u, v, light, s, steps, mode, bias, penumbra, visibility, fetches):
    n_lights = light.shape[1]
    for k in prange(u.shape[0]):
        count = 0
        z0 = s * bilinear(heights, wrap, u[k], v[k])
        count += 1
        for li in range(n_lights):
            lu = light[k, li, 0]
            lv = light[k, li, 1]
            lh = light[k, li, 2]
            if lh <= 0.0:  # the light is below the polygon: unlit anyway, nothing to march
                visibility[k, li] = 0.0
                continue
            tau_top = (s - z0) / lh
            seen = 1.0
            if tau_top > 0.0:
                blocker = 0.0
                for i in range(1, steps + 1):
                    tau = tau_top * i / steps
                    gap = (s * bilinear(heights, wrap, u[k] + tau * lu, v[k] + tau * lv)
                           - (z0 + tau * lh)) / s
                    count += 1
                    if mode == _HARD:
                        if gap > bias:
                            seen = 0.0
                            break
                    else:
                        weighted = (gap - bias) * (1.0 - (i - 1) / steps)
                        if weighted > blocker:
                            blocker = weighted
                            if blocker >= penumbra:
                                break
                if mode == _SOFT:
                    seen = min(max(1.0 - blocker / penumbra, 0.0), 1.0)
            visibility[k, li] = seen
        fetches[k] = count


def shadow_visibility(
    field: HeightField,
    uv: np.ndarray,
    light: np.ndarray,
    *,
    scale: float,
    mode: str = "hard",
    steps: int = 32,
    bias: float = 1e-3,
    penumbra: float = 0.25,
) -> tuple[np.ndarray, np.ndarray]:
    """Visibility of each light from each hit, and the shadow fetches made.

    Parameters
    ----------
    field : HeightField
    uv : (N, 2) float
        Found texture coordinates.
    light : (N, L, 3) float
        Unit tangent-space vectors toward each light.
    scale : float
        Relief depth ``s`` (texture units).
    mode : {"hard", "soft", "none"}
    steps : int
        Samples along each light ray (≥ 1).
    bias : float
        Blocker heights at or below this (units of s) do not shadow (bilinear ripples).
    penumbra : float
        Soft shadows: the weighted blocker height (units of s) that shadows fully (> 0).

    Returns
    -------
    visibility : (N, L) float64 in [0, 1]
    shadow_fetches : (N,) int32
    """
    if mode not in SHADOW_MODES:
        raise ValueError(f"shadows must be one of {SHADOW_MODES}, got {mode!r}")
    points = np.ascontiguousarray(uv, dtype=np.float64).reshape(-1, 2)
    n = points.shape[0]
    light = np.ascontiguousarray(light, dtype=np.float64).reshape(n, -1, 3)
    if mode == "none":
        return np.ones(light.shape[:2]), np.zeros(n, dtype=np.int32)
    if isinstance(steps, bool) or int(steps) != steps or not 1 <= int(steps) <= 4096:
        raise ValueError(f"shadow steps must be a whole number in [1, 4096], got {steps!r}")
    scale = float(scale)
    if not np.isfinite(scale) or scale <= 0.0:
        raise ValueError(f"scale must be a positive number, got {scale!r}")
    if not np.isfinite(penumbra) or penumbra <= 0.0:
        raise ValueError(f"penumbra must be positive, got {penumbra!r}")
    visibility = np.empty(light.shape[:2])
    fetches = np.empty(n, dtype=np.int32)
    _march(field.heights, field.wrap, frozen(points[:, 0]), frozen(points[:, 1]), frozen(light),
           scale, int(steps), _HARD if mode == "hard" else _SOFT, float(bias), float(penumbra),
           visibility, fetches)
    return visibility, fetches
