"""``steep``: steep parallax mapping, a linear search from the top in n layers.

The ray is sampled at ``t_k = t_max·(1 − k/n)``, k = 0..n, and the first sample under the surface
(``s·h(P(t_k)) ≥ t_k·V_h``) is returned as it is, so the answer lies on a layer. The layer count
adapts to the view angle, ``n = round(mix(n_max, n_min, V_h))`` (8–32 by default, as in
LearnOpenGL and Godot), or is fixed with ``layers``. One fetch per sampled layer (see
``reliefkit.methods._march``); the reference plane is ignored: the search spans the whole relief
volume from ``P0``. With ``silhouettes`` the layers follow the bent ray of a curved surface and a
ray that leaves the volume with every sample above the surface is a miss
(``reliefkit.methods._silhouette``).

References
----------
McGuire, M., McGuire, M. (2005). Steep parallax mapping. I3D 2005 poster.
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
def _steep(heights, wrap, pu, pv, vu, vv, vh, t_max, s, n_min, n_max, layers, early_exit,
           scratch, bend, silhouettes, t_out, fetches, iterations, converged, hit):
    for c in prange((pu.shape[0] + CHUNK - 1) // CHUNK):
        gaps = np.empty(scratch)
        for i in range(c * CHUNK, min(pu.shape[0], (c + 1) * CHUNK)):
            n = layer_count(vh[i], n_min, n_max, layers)
            k, _, _, t_below, _, count = search(
                heights, wrap, pu[i], pv[i], vu[i], vv[i], vh[i], s, t_max[i], bend[i], n,
                early_exit, gaps, silhouettes)
            t_out[i] = t_below
            fetches[i] = count
            iterations[i] = count
            converged[i] = k >= 0
            hit[i] = k >= 0


def _kernel(field, rays, prepared, *, n_min, n_max, layers, early_exit, silhouettes):
    return run_search(_steep, field, rays, n_min=n_min, n_max=n_max, layers=layers,
                      early_exit=early_exit, silhouettes=silhouettes)


register(Method(
    name="steep",
    kind="peer",
    summary="linear search from the top in n layers; the first sample under the surface",
    reference="McGuire & McGuire 2005",
    params=layer_params(8, 32, 0),
    kernel=_kernel,
))
