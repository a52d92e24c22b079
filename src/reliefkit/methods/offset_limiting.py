"""``offset_limiting``: Welsh's parallax mapping with offset limiting, the paper's formula (2).

``(u', v') = (u, v) + g·(V_u, V_v)`` — no division, so the shift never exceeds the height. With
``reference="top"`` this is the engines' depth-map form (three.js "basic": ``uv − s·depth·V_uv``).

References
----------
Welsh, T. (2004). Parallax mapping with offset limiting: a per-pixel approximation of uneven
surfaces. Infiscape Corporation.
"""

from __future__ import annotations

from ._local import OFFSET_LIMITING, single_step
from ._silhouette import SILHOUETTES
from .registry import Method, register


def _kernel(field, rays, prepared, *, silhouettes):
    return single_step(field, rays, OFFSET_LIMITING, silhouettes)


register(Method(
    name="offset_limiting",
    kind="seed",
    summary="Welsh's offset limiting, formula (2), from the anchor",
    reference="Welsh 2004",
    params=(SILHOUETTES,),
    kernel=_kernel,
    local=True,
))
