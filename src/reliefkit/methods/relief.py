"""``relief``: relief mapping, a linear search then a binary search in the bracket.

The linear search (``reliefkit.methods.steep``; 10 fixed layers by default) brackets the surface
between the last sample above and the first below; ``binary_steps`` bisections (5 by default,
one fetch each) halve the bracket, keeping a sample under the surface as its lower end. The
returned point is the final bracket's point under the surface (the paper's ``best_depth``), so
it is never in front of the surface. With ``silhouettes`` both searches follow the bent ray of a
curved surface and the linear one may miss (``reliefkit.methods._silhouette``).

References
----------
Policarpo, F., Oliveira, M. M., Comba, J. L. D. (2005). Real-time relief mapping on arbitrary
polygonal surfaces. I3D 2005.
"""

from __future__ import annotations

import numpy as np

from .._numba import kernel, prange
from ..materials.sampling import bilinear
from ._march import (
    CHUNK,
    layer_count,
    layer_params,
    run_search,
    search,
)
from ._silhouette import bent_gap
from .registry import Method, Param, register


@kernel
def _relief(heights, wrap, pu, pv, vu, vv, vh, t_max, s, n_min, n_max, layers, early_exit,
            scratch, bend, silhouettes, binary_steps, t_out, fetches, iterations, converged, hit):
    for c in prange((pu.shape[0] + CHUNK - 1) // CHUNK):
        gaps = np.empty(scratch)
        for i in range(c * CHUNK, min(pu.shape[0], (c + 1) * CHUNK)):
            n = layer_count(vh[i], n_min, n_max, layers)
            q = bend[i] if silhouettes else 0.0
            k, t_a, _, t_b, _, count = search(
                heights, wrap, pu[i], pv[i], vu[i], vv[i], vh[i], s, t_max[i], q, n,
                early_exit, gaps, silhouettes)
            steps = count
            if k > 0:  # k == 0: the top sample is on the surface, nothing to refine; k < 0: miss
                for _ in range(binary_steps):
                    t = 0.5 * (t_a + t_b)
                    h = bilinear(heights, wrap, pu[i] + t * vu[i], pv[i] + t * vv[i])
                    f = bent_gap(h, t, vh[i], t_max[i], q, s)  # s·h − t·V_h when q = 0
                    count += 1
                    steps += 1
                    if f >= 0.0:
                        t_b = t
                    else:
                        t_a = t
            t_out[i] = t_b
            fetches[i] = count
            iterations[i] = steps
            converged[i] = k >= 0
            hit[i] = k >= 0


def _kernel(field, rays, prepared, *, n_min, n_max, layers, early_exit, silhouettes,
            binary_steps):
    return run_search(_relief, field, rays, n_min=n_min, n_max=n_max, layers=layers,
                      early_exit=early_exit, silhouettes=silhouettes, extra=(binary_steps,))


register(Method(
    name="relief",
    kind="peer",
    summary="linear search (10 layers) + binary search in the bracket (5 steps)",
    reference="Policarpo, Oliveira, Comba 2005",
    params=(
        *layer_params(10, 10, 10),
        Param("binary_steps", 5, "bisection steps in the bracket, one fetch each", minimum=0,
              maximum=64),
    ),
    kernel=_kernel,
))
