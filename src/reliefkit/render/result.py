"""What a render returns: the linear image and its per-pixel AOVs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class RenderResult:
    """A rendered image with its arbitrary output values (AOVs), all (H, W, ...).

    Attributes
    ----------
    image : (H, W, 3) float32
        Linear RGB.
    mask : (H, W) bool
        Pixels showing the relief: the eye ray met the surface and the hit was not cut.
    covered : (H, W) bool
        Pixels whose eye ray met the surface (before cutting hits that leave a bordered one).
    uv : (H, W, 2) float64
        Found texture coordinate (NaN where not covered).
    t : (H, W) float64
        Found ray parameter (NaN where not covered).
    depth : (H, W) float64
        View-space depth of the found point, world units along the camera axis (inf where the
        relief is not shown), for compositing.
    fetches, iterations, shadow_fetches : (H, W) int32
        Per-pixel cost (0 where not covered); shadow rays are counted apart.
    converged, valid : (H, W) bool
        The method's stopping test was met; the hit stays on the surface.
    error : (H, W) float64 or None
        Texel distance of the found uv from ``exact``'s (NaN where not covered), when asked.
    method, material, backend, reference : str
    scale : float
    params : dict
        The method's resolved parameters.
    seconds : dict
        Wall time of the stages: ``precompute`` (the method's data — cone map, pyramid — when it
        was built or loaded; once per material), ``compile`` (the kernel's or shader's first-call
        compilation, near 0 once done), ``trace`` (the tracing alone), ``shade``, ``exact``,
        ``total``.
    """

    image: np.ndarray
    mask: np.ndarray
    covered: np.ndarray
    uv: np.ndarray
    t: np.ndarray
    depth: np.ndarray
    fetches: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    valid: np.ndarray
    shadow_fetches: np.ndarray
    error: np.ndarray | None
    method: str
    material: str
    backend: str
    reference: str
    scale: float
    params: dict[str, Any] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    AOV_NAMES = ("uv", "t", "depth", "fetches", "iterations", "converged", "valid", "mask",
                 "shadow_fetches", "error")

    def aovs(self) -> dict[str, np.ndarray]:
        """Every AOV by name (``error`` only when it was computed)."""
        out = {name: getattr(self, name) for name in self.AOV_NAMES}
        if self.error is None:
            del out["error"]
        return out

    def summary(self) -> dict[str, float]:
        """Per-pixel statistics over the covered pixels: cost, convergence and error."""
        covered = self.covered
        count = int(covered.sum())
        stats: dict[str, float] = {"pixels": float(count)}
        if count == 0:
            return stats
        fetches = self.fetches[covered].astype(np.float64)
        stats.update(
            mean_fetches=float(fetches.mean()),
            p95_fetches=float(np.percentile(fetches, 95)),
            max_fetches=float(fetches.max()),
            mean_iterations=float(self.iterations[covered].mean()),
            converged_share=float(self.converged[covered].mean()),
            cut_share=float(1.0 - self.valid[covered].mean()),
            mean_shadow_fetches=float(self.shadow_fetches[covered].mean()),
        )
        if self.error is not None:
            # on a curved surface the error is NaN where the method or the truth shows nothing
            error = self.error[covered]
            error = error[np.isfinite(error)]
            if error.size:
                stats.update(
                    mean_error=float(error.mean()),
                    p95_error=float(np.percentile(error, 95)),
                    share_over_1=float((error > 1.0).mean()),
                )
        return stats
