"""``angle_offset``: the angle-based offset of the paper's reference [7], as we read it.

The paper's damaged formula is read as ``d = h·sqrt(θ² + 1)`` with ``θ = arccos(N·V)``: one step
from the anchor, ``t = t_ref + g·sqrt(1 + θ²)``. It matches Kaneko's ``h/cos θ`` to second order in
θ and stays bounded at grazing angles; it costs a square root and an arccos.

References
----------
The paper's §analysis, method 4 (``docs/paper.md``).
"""

from __future__ import annotations

from ._local import ANGLE_OFFSET, single_step
from ._silhouette import SILHOUETTES
from .registry import Method, register


def _kernel(field, rays, prepared, *, silhouettes):
    return single_step(field, rays, ANGLE_OFFSET, silhouettes)


register(Method(
    name="angle_offset",
    kind="seed",
    summary="paper ref. [7]: one step from the anchor, d = g·sqrt(1 + θ²), θ = arccos V_h",
    reference="paper §analysis",
    params=(SILHOUETTES,),
    kernel=_kernel,
    local=True,
))
