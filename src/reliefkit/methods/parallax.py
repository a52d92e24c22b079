"""``parallax``: Kaneko's parallax mapping, the paper's formula (1), from the anchor.

``(u', v') = (u, v) + g·(V_u, V_v)/V_h`` with ``g = s·h(uv_mesh) − t_ref·V_h``; with the paper's
``bottom`` plane ``g = s·h`` and this is formula (1) verbatim.

References
----------
Kaneko, T. et al. (2001). Detailed shape representation with parallax mapping. ICAT 2001.
"""

from __future__ import annotations

from ._local import PARALLAX, single_step
from ._silhouette import SILHOUETTES
from .registry import Method, register


def _kernel(field, rays, prepared, *, silhouettes):
    return single_step(field, rays, PARALLAX, silhouettes)


register(Method(
    name="parallax",
    kind="seed",
    summary="Kaneko's parallax mapping, formula (1), from the anchor",
    reference="Kaneko et al. 2001",
    params=(SILHOUETTES,),
    kernel=_kernel,
    local=True,
))
