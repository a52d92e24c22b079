"""``pom``: parallax occlusion mapping, steep's search plus one linear interpolation.

After the linear search (``reliefkit.methods.steep``) brackets the surface between the last
sample above it and the first below, the gap ``f(t) = s·h(P(t)) − t·V_h`` is interpolated
linearly between the two and its zero is returned:
``t = t_b + (t_a − t_b)·f_b/(f_b − f_a)``. Both gaps are kept from the search, so the
interpolation costs no fetch (DESIGN §2); the count is that of the search, 8–32 layers by default.
With ``silhouettes`` the search follows the bent ray of a curved surface and may miss
(``reliefkit.methods._silhouette``); the interpolation is the same on the bent gaps.

References
----------
Tatarchuk, N. (2006). Dynamic parallax occlusion mapping with approximate soft shadows. I3D 2006.
"""

from __future__ import annotations

import numpy as np

from .._numba import kernel, prange
from ._march import (
    CHUNK,
    layer_count,
    layer_params,
    run_search,
    search,
)
from .registry import Method, register


@kernel
def _pom(heights, wrap, pu, pv, vu, vv, vh, t_max, s, n_min, n_max, layers, early_exit,
         scratch, bend, silhouettes, t_out, fetches, iterations, converged, hit):
    for c in prange((pu.shape[0] + CHUNK - 1) // CHUNK):
        gaps = np.empty(scratch)
        for i in range(c * CHUNK, min(pu.shape[0], (c + 1) * CHUNK)):
            n = layer_count(vh[i], n_min, n_max, layers)
            k, t_a, f_a, t_b, f_b, count = search(
                heights, wrap, pu[i], pv[i], vu[i], vv[i], vh[i], s, t_max[i], bend[i], n,
                early_exit, gaps, silhouettes)
            if k <= 0:
                # k == 0: the top sample is on the surface (h = 1), the root is exact;
                # k < 0: a miss, t is where the ray left the volume
                t = t_b
            else:
                # f_a < 0 ≤ f_b, so the weight lies in [0, 1) and t stays inside the bracket
                t = t_b + (t_a - t_b) * (f_b / (f_b - f_a))
            t_out[i] = t
            fetches[i] = count
            iterations[i] = count
            converged[i] = k >= 0
            hit[i] = k >= 0


def _kernel(field, rays, prepared, *, n_min, n_max, layers, early_exit, silhouettes):
    return run_search(_pom, field, rays, n_min=n_min, n_max=n_max, layers=layers,
                      early_exit=early_exit, silhouettes=silhouettes)


register(Method(
    name="pom",
    kind="peer",
    summary="steep's linear search + linear interpolation between the last two samples",
    reference="Tatarchuk 2006",
    params=layer_params(8, 32, 0),
    kernel=_kernel,
))
