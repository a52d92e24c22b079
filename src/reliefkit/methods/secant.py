"""``secant``: a linear search then secant steps in the bracket (Unity HDRP's displacement).

The linear search (``reliefkit.methods.steep``; ``lerp(15, 5, V_h)`` layers by default, as in
Unity's ``PerPixelDisplacement.hlsl``) brackets the surface; then up to ``secant_steps`` secant
steps (3 by default, one fetch each) intersect the ray with the chord between the bracket's
ends, ``t = t_b + (t_a − t_b)·f_b/(f_b − f_a)``, sample the height there and keep the side that
still brackets the surface (regula falsi, as Unity's loop does). The loop stops early when the
ray-to-surface height gap there, ``|Δh| = |h − t·V_h/s|``, is at most ``tolerance`` (in height
units, 0.01 by default). ``converged`` reports whether that test was met at the returned point.
With ``silhouettes`` the search and the secant steps follow the bent ray of a curved surface and
the search may miss (``reliefkit.methods._silhouette``).

References
----------
Risser, E., Shah, M., Pattanaik, S. (2005). Interval mapping. University of Central Florida
technical report (the secant refinement of relief mapping); Unity Technologies,
``com.unity.render-pipelines.core/ShaderLibrary/PerPixelDisplacement.hlsl``.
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
def _secant(heights, wrap, pu, pv, vu, vv, vh, t_max, s, n_min, n_max, layers, early_exit,
            scratch, bend, silhouettes, secant_steps, tolerance, t_out, fetches, iterations,
            converged, hit):
    for c in prange((pu.shape[0] + CHUNK - 1) // CHUNK):
        gaps = np.empty(scratch)
        for i in range(c * CHUNK, min(pu.shape[0], (c + 1) * CHUNK)):
            n = layer_count(vh[i], n_min, n_max, layers)
            q = bend[i] if silhouettes else 0.0
            k, t_a, f_a, t_b, f_b, count = search(
                heights, wrap, pu[i], pv[i], vu[i], vv[i], vh[i], s, t_max[i], q, n,
                early_exit, gaps, silhouettes)
            steps = count
            t = t_b
            done = k >= 0 and abs(f_b) <= tolerance * s
            if k > 0:  # k == 0: the top sample is on the surface, nothing to refine; k < 0: miss
                for _ in range(secant_steps):
                    t = t_b + (t_a - t_b) * (f_b / (f_b - f_a))
                    h = bilinear(heights, wrap, pu[i] + t * vu[i], pv[i] + t * vv[i])
                    f = bent_gap(h, t, vh[i], t_max[i], q, s)  # s·h − t·V_h when q = 0
                    count += 1
                    steps += 1
                    done = abs(f) <= tolerance * s  # |Δh| in height units is |f|/s
                    if done:
                        break
                    if f >= 0.0:
                        t_b = t
                        f_b = f
                    else:
                        t_a = t
                        f_a = f
            t_out[i] = t
            fetches[i] = count
            iterations[i] = steps
            converged[i] = done
            hit[i] = k >= 0


def _kernel(field, rays, prepared, *, n_min, n_max, layers, early_exit, silhouettes,
            secant_steps, tolerance):
    return run_search(_secant, field, rays, n_min=n_min, n_max=n_max, layers=layers,
                      early_exit=early_exit, silhouettes=silhouettes,
                      extra=(secant_steps, tolerance))


register(Method(
    name="secant",
    kind="peer",
    summary="linear search (5–15 layers) + up to 3 secant steps, stop at |Δh| ≤ 0.01",
    reference="Risser et al. 2005; Unity HDRP PerPixelDisplacement",
    params=(
        *layer_params(5, 15, 0),
        Param("secant_steps", 3, "secant (regula falsi) steps at most, one fetch each",
              minimum=0, maximum=64),
        Param("tolerance", 0.01, "stop when the ray-to-surface gap |Δh| is at most this, in "
              "height units [0, 1]", minimum=0.0, maximum=1.0),
    ),
    kernel=_kernel,
))
