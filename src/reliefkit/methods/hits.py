"""What every method returns: where each view ray met the relief, and what it cost."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..materials.precompute import Precompute

__all__ = ["Hits", "Precompute"]


@dataclass
class Hits:
    """Per-ray results of a method, all of one shape (...).

    Attributes
    ----------
    uv : (..., 2) float64
        Found texture coordinate, ``P0 + t·V_uv`` exactly (never wrapped).
    t : (...) float64
        Ray parameter of the found point, in [0, t_max].
    fetches : (...) int
        Filtered reads of textures derived from the height field.
    iterations : (...) int
        Loop steps (1 for single-step methods).
    converged : (...) bool
        The method's own stopping test was met (always true for single-step and search methods).
    valid : (...) bool
        False where the scene cuts the hit off a bordered surface, or where the ray left the
        relief volume without meeting the surface (the ``silhouettes`` option); always true on a
        tiling plane.
    method : str
        The registered name of the method.
    precompute : Precompute or None
        What the method built beforehand (cone map, pyramid), if anything.
    """

    uv: np.ndarray
    t: np.ndarray
    fetches: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    valid: np.ndarray
    method: str = ""
    precompute: Precompute | None = field(default=None)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.t.shape

    def reshape(self, shape: tuple[int, ...]) -> Hits:
        return Hits(
            uv=self.uv.reshape((*shape, 2)),
            t=self.t.reshape(shape),
            fetches=self.fetches.reshape(shape),
            iterations=self.iterations.reshape(shape),
            converged=self.converged.reshape(shape),
            valid=self.valid.reshape(shape),
            method=self.method,
            precompute=self.precompute,
        )
