"""The canonical ray of DESIGN §2, shared by every method.

The eye ray meets the bottom plane z = 0 at ``P0``; ``P(t) = P0 + t·V_uv`` at height ``t·V_h``,
``t ∈ [0, t_max]`` with ``t_max = s / V_h``. The mesh polygon sits at the anchor
``t_ref = k·t_max`` (k = 0, 1, 1/2 for the ``bottom``, ``top`` and ``middle`` reference planes),
where the ray meets it at the mesh texture coordinate ``uv_mesh = P0 + t_ref·V_uv``.

On a curved surface a ray may also carry a *bend* ``q``: with a method's ``silhouettes`` option
its height above the reference surface is ``t·V_h + q·(t_max − t)²`` (see
``reliefkit.methods._silhouette``); without it the bend is ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .._numba import frozen
from ..materials.field import as_points

REFERENCE_PLANES: dict[str, float] = {"bottom": 0.0, "top": 1.0, "middle": 0.5}


def as_views(view: npt.ArrayLike, shape: tuple[int, ...]) -> np.ndarray:
    """Unit view vectors broadcast to ``shape + (3,)``; a ``ValueError`` when they are not."""
    vectors = np.asarray(view, dtype=np.float64)
    if vectors.ndim == 0 or vectors.shape[-1] != 3:
        raise ValueError(f"view vectors must have shape (..., 3) or (3,), got {vectors.shape}")
    try:
        vectors = np.broadcast_to(vectors, (*shape, 3))
    except ValueError:
        raise ValueError(
            f"view vectors of shape {vectors.shape} do not match texture coordinates of shape "
            f"{(*shape, 2)}"
        ) from None
    if not np.all(np.isfinite(vectors)):
        raise ValueError("view vectors must be finite")
    if np.any(vectors[..., 2] <= 0.0):
        raise ValueError("view vectors must point away from the surface (V_h > 0)")
    norm = np.linalg.norm(vectors, axis=-1)
    if np.any(np.abs(norm - 1.0) > 1e-6):
        raise ValueError("view vectors must be unit length (see reliefkit.view_vector)")
    return vectors


def view_vector(theta_deg: npt.ArrayLike, phi_deg: npt.ArrayLike = 0.0) -> np.ndarray:
    """Unit vector toward the eye at angle θ from the normal and azimuth φ (degrees).

    ``V = (sin θ cos φ, sin θ sin φ, cos θ)``.
    """
    theta = np.radians(np.asarray(theta_deg, dtype=np.float64))
    phi = np.radians(np.asarray(phi_deg, dtype=np.float64))
    if np.any(theta < 0.0) or np.any(theta >= np.pi / 2):
        raise ValueError("the view angle θ must lie in [0°, 90°)")
    sin_theta = np.sin(theta)
    parts = np.broadcast_arrays(sin_theta * np.cos(phi), sin_theta * np.sin(phi), np.cos(theta))
    return np.stack(parts, axis=-1)


@dataclass(frozen=True)
class Rays:
    """Flat arrays (N,) describing N rays in tangent space, ready for a kernel."""

    uv_mesh: np.ndarray  # (N, 2)
    view: np.ndarray  # (N, 3)
    scale: float
    reference: str
    shape: tuple[int, ...]
    bend: np.ndarray | None = None  # (N,) texture units⁻¹; None: a flat reference surface

    @property
    def ref_factor(self) -> float:
        return REFERENCE_PLANES[self.reference]

    @property
    def t_max(self) -> np.ndarray:
        return self.scale / self.view[:, 2]

    @property
    def t_ref(self) -> np.ndarray:
        return self.ref_factor * self.t_max

    @property
    def p0(self) -> np.ndarray:
        """Where each ray meets the bottom plane z = 0."""
        return self.uv_mesh - self.t_ref[:, None] * self.view[:, :2]

    def columns(self) -> tuple[np.ndarray, ...]:
        """(u_mesh, v_mesh, V_u, V_v, V_h) as read-only contiguous float64 columns for the
        kernels (:func:`reliefkit._numba.frozen`)."""
        return (frozen(self.uv_mesh[:, 0]), frozen(self.uv_mesh[:, 1]), frozen(self.view[:, 0]),
                frozen(self.view[:, 1]), frozen(self.view[:, 2]))

    def bend_column(self) -> np.ndarray:
        """The per-ray bend as a read-only contiguous float64 column (zeros on a flat surface)."""
        if self.bend is None:
            return frozen(np.zeros(self.view.shape[0]))
        return frozen(self.bend)


def make_rays(uv: npt.ArrayLike, view: npt.ArrayLike, scale: float, reference: str,
              bend: npt.ArrayLike | None = None) -> Rays:
    """Validate and flatten the inputs of :func:`reliefkit.trace`."""
    points = as_points(uv)
    shape = points.shape[:-1]
    vectors = as_views(view, shape)
    scale = float(scale)
    if not np.isfinite(scale) or scale <= 0.0:
        raise ValueError(f"scale must be a positive number, got {scale!r}")
    if reference not in REFERENCE_PLANES:
        raise ValueError(f"reference must be one of {tuple(REFERENCE_PLANES)}, got {reference!r}")
    bends = None
    if bend is not None:
        values = np.asarray(bend, dtype=np.float64)
        try:
            values = np.broadcast_to(values, shape)
        except ValueError:
            raise ValueError(f"bend of shape {values.shape} does not match texture coordinates "
                             f"of shape {(*shape, 2)}") from None
        if not np.all(np.isfinite(values)):
            raise ValueError("bend values must be finite")
        bends = np.ascontiguousarray(values.reshape(-1))
    return Rays(
        uv_mesh=np.ascontiguousarray(points.reshape(-1, 2)),
        view=np.ascontiguousarray(vectors.reshape(-1, 3)),
        scale=scale,
        reference=reference,
        shape=shape,
        bend=bends,
    )
