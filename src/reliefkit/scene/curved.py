"""Curved built-in surfaces: a sphere and a torus, with analytic frames, curvature and scale.

Both carry *conformal* texture coordinates — the texture's scale changes over the surface but is
the same along u and v at every point — so that the tangent-space methods' one assumption about
texture units (isotropy, DESIGN §2) holds exactly and what the curved measurements see is the
curvature, not a stretched parametrisation. The local scale ``w`` (world units per texture
unit) is reported per point, and the relief depth is ``s·w`` there.

- :class:`Sphere`: Mercator coordinates. At longitude λ (from +z toward +x, around the world y
  axis) and latitude φ, ``u = (λ/2π + 1/2)·tiling``, ``v = ln tan(π/4 + φ/2)·tiling/2π``;
  ``w = (2πR/tiling)·cos φ``. The caps beyond ``|φ| > cap`` are open (Mercator's v grows without
  bound at the poles).
- :class:`Torus`: around the world z axis, tube angle β (0 on the outer equator). ``u`` runs
  around the axis, ``v`` around the tube with ``dv = tiling/2π · r dβ/(R + r cos β)``; the tube
  is one whole number of repeats around, which fixes ``R = r·sqrt(1 + (tiling/tube_tiling)²)``.
  ``w = (2π/tiling)·(R + r cos β)``.

References
----------
do Carmo, M. P. (1976). Differential Geometry of Curves and Surfaces (the second fundamental
forms of the sphere and the torus; conformal coordinates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._implicit import first_crossing, ray_sphere_span
from .surfaces import Projection, SurfaceHits, _positive


def _frame(t: np.ndarray, b: np.ndarray, n: np.ndarray) -> np.ndarray:
    return np.stack([t, b, n], axis=1)


def _offset_intersect(surface, origin: np.ndarray, directions: np.ndarray,
                      offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Rays against the surface moved out by ``offset·w`` (``w`` varies): ``(hit, distance)``."""
    bound = surface.bounding_radius + max(offset, 0.0) * surface.max_scale
    enter, leave = ray_sphere_span(origin, directions, np.zeros(3), bound * 1.001)

    def g(points: np.ndarray, index: np.ndarray) -> np.ndarray:
        foot = surface.project(points)
        value = foot.height - offset * foot.scale
        # where the foot point is off the surface (the sphere's open caps) there is nothing
        return np.where(foot.valid, value, np.maximum(np.abs(value), surface.hole_margin))

    lipschitz = 1.0 + abs(offset) * surface.scale_gradient
    hit, distance = first_crossing(origin, directions, g, lipschitz, enter, leave,
                                   min_step=1e-5 * surface.bounding_radius, tol=1e-13)
    return hit, distance


@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` at the origin, poles on the world y axis, Mercator texture.

    The point at longitude λ and latitude φ is ``R·(cos φ sin λ, sin φ, cos φ cos λ)``, with
    ``T = (cos λ, 0, −sin λ)``, ``B = (−sin φ sin λ, cos φ, −sin φ cos λ)`` and ``N`` radial (so
    the point ``(0, 0, R)`` has the plane's frame).

    Parameters
    ----------
    radius : float
        World units.
    tiling : float
        Texture repeats around the equator (a whole number for a seamless texture).
    cap : float
        The latitude (degrees) beyond which the sphere is open.
    """

    radius: float = 0.5
    tiling: float = 4.0
    cap: float = 85.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "sphere radius"))
        object.__setattr__(self, "tiling", _positive(self.tiling, "texture tiling"))
        cap = float(self.cap)
        if not np.isfinite(cap) or not 0.0 < cap < 90.0:
            raise ValueError(f"sphere cap latitude must lie in (0°, 90°), got {self.cap!r}")
        object.__setattr__(self, "cap", cap)

    @property
    def curved(self) -> bool:
        return True

    @property
    def world_per_uv(self) -> float:
        """At the equator (it falls as cos φ toward the poles)."""
        return 2.0 * np.pi * self.radius / self.tiling

    max_scale = world_per_uv

    @property
    def uv_bounds(self) -> None:
        return None

    @property
    def bounding_radius(self) -> float:
        return self.radius

    @property
    def scale_gradient(self) -> float:
        """A bound on ``|∇w|`` outside the sphere (``w = w_eq·cos φ``)."""
        return self.world_per_uv / self.radius

    @property
    def hole_margin(self) -> float:
        return 1e-3 * self.radius

    def project(self, points: np.ndarray) -> Projection:
        """Foot points of world ``points`` (N, 3): radially onto the sphere."""
        x, y, z = points[:, 0], points[:, 1], points[:, 2]
        rho = np.sqrt(x * x + y * y + z * z)
        lam = np.arctan2(x, z)
        phi = np.arcsin(np.clip(y / np.maximum(rho, 1e-300), -1.0, 1.0))
        uv = np.stack([(lam / (2.0 * np.pi) + 0.5) * self.tiling,
                       np.arctanh(np.sin(phi)) * self.tiling / (2.0 * np.pi)], axis=-1)
        sin_l, cos_l, sin_p, cos_p = np.sin(lam), np.cos(lam), np.sin(phi), np.cos(phi)
        zeros = np.zeros_like(lam)
        frame = _frame(np.stack([cos_l, zeros, -sin_l], axis=-1),
                       np.stack([-sin_p * sin_l, cos_p, -sin_p * cos_l], axis=-1),
                       np.stack([cos_p * sin_l, sin_p, cos_p * cos_l], axis=-1))
        return Projection(height=rho - self.radius, uv=uv, scale=self.world_per_uv * cos_p,
                          frame=frame, valid=np.abs(phi) <= np.radians(self.cap))

    def intersect(self, origin: np.ndarray, directions: np.ndarray,
                  offset: float = 0.0) -> SurfaceHits:
        """Eye rays against the outside of the sphere moved out by ``offset·w``."""
        if offset == 0.0:
            enter, leave = ray_sphere_span(origin, directions, np.zeros(3), self.radius)
            outside = float(origin @ origin) > self.radius**2
            hit = (leave >= enter) & (enter > 0.0) & outside
            distance = enter
        else:
            hit, distance = _offset_intersect(self, origin, directions, offset)
        position = origin[None, :] + np.where(hit, distance, 0.0)[:, None] * directions
        foot = self.project(position)
        n = directions.shape[0]
        curvature = np.zeros((n, 3))
        curvature[:, 0] = curvature[:, 2] = -1.0 / self.radius
        return SurfaceHits(hit=hit & foot.valid, distance=np.where(hit, distance, np.inf),
                           position=position, uv=foot.uv, frame=foot.frame, curvature=curvature,
                           scale=foot.scale)


@dataclass(frozen=True)
class Torus:
    """A ring torus around the world z axis with conformal texture coordinates.

    The point at angles α (around z, from +x) and β (around the tube, 0 outermost) is
    ``((R + r cos β) cos α, (R + r cos β) sin α, r sin β)``; ``T = (−sin α, cos α, 0)``,
    ``B = (−sin β cos α, −sin β sin α, cos β)``, ``N = (cos β cos α, cos β sin α, sin β)``.

    Parameters
    ----------
    tube : float
        The tube radius r, world units.
    tiling : float
        Texture repeats around the axis.
    tube_tiling : float
        Texture repeats around the tube (whole numbers tile seamlessly); with ``tiling`` it sets
        the ring radius ``R = r·sqrt(1 + (tiling/tube_tiling)²)``.
    """

    tube: float = 0.25
    tiling: float = 8.0
    tube_tiling: float = 4.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "tube", _positive(self.tube, "torus tube radius"))
        object.__setattr__(self, "tiling", _positive(self.tiling, "texture tiling"))
        object.__setattr__(self, "tube_tiling", _positive(self.tube_tiling, "tube tiling"))

    @property
    def curved(self) -> bool:
        return True

    @property
    def ring(self) -> float:
        """The ring radius R (centre of the tube to the axis)."""
        return self.tube * float(np.sqrt(1.0 + (self.tiling / self.tube_tiling) ** 2))

    @property
    def world_per_uv(self) -> float:
        """At the tube's top and bottom (β = ±90°, where ``w = 2πR/tiling``)."""
        return 2.0 * np.pi * self.ring / self.tiling

    @property
    def max_scale(self) -> float:
        return 2.0 * np.pi * (self.ring + self.tube) / self.tiling

    @property
    def uv_bounds(self) -> None:
        return None

    @property
    def bounding_radius(self) -> float:
        return self.ring + self.tube

    @property
    def scale_gradient(self) -> float:
        """A bound on ``|∇w|`` outside the tube (``w = (2π/tiling)(R + r cos β)``)."""
        return 2.0 * np.pi / self.tiling

    @property
    def hole_margin(self) -> float:
        return 1e-3 * self.tube

    def project(self, points: np.ndarray) -> Projection:
        """Foot points of world ``points`` (N, 3): onto the tube, through its core circle."""
        ring, tube = self.ring, self.tube
        x, y, z = points[:, 0], points[:, 1], points[:, 2]
        alpha = np.arctan2(y, x)
        radial = np.hypot(x, y) - ring
        beta = np.arctan2(z, radial)
        core = np.hypot(radial, z)
        k = np.sqrt((ring - tube) / (ring + tube))
        factor = self.tiling / (2.0 * np.pi) * 2.0 * tube / np.sqrt(ring * ring - tube * tube)
        v = factor * np.arctan2(k * np.sin(beta / 2.0), np.cos(beta / 2.0))
        uv = np.stack([(alpha / (2.0 * np.pi) + 0.5) * self.tiling, v], axis=-1)
        sin_a, cos_a, sin_b, cos_b = np.sin(alpha), np.cos(alpha), np.sin(beta), np.cos(beta)
        zeros = np.zeros_like(alpha)
        frame = _frame(np.stack([-sin_a, cos_a, zeros], axis=-1),
                       np.stack([-sin_b * cos_a, -sin_b * sin_a, cos_b], axis=-1),
                       np.stack([cos_b * cos_a, cos_b * sin_a, sin_b], axis=-1))
        scale = 2.0 * np.pi / self.tiling * (ring + tube * cos_b)
        return Projection(height=core - tube, uv=uv, scale=scale, frame=frame,
                          valid=np.ones(points.shape[0], dtype=bool))

    def curvature(self, frame: np.ndarray) -> np.ndarray:
        """(N, 3) second fundamental forms at points with these frames (N along ``frame[:, 2]``)."""
        # cos β = N · (cos α, sin α, 0), and (cos α, sin α) = (T_y, −T_x)
        cos_b = frame[:, 2, 0] * frame[:, 0, 1] - frame[:, 2, 1] * frame[:, 0, 0]
        out = np.zeros((frame.shape[0], 3))
        out[:, 0] = -cos_b / (self.ring + self.tube * cos_b)  # around the axis
        out[:, 2] = -1.0 / self.tube  # around the tube
        return out

    def intersect(self, origin: np.ndarray, directions: np.ndarray,
                  offset: float = 0.0) -> SurfaceHits:
        """Eye rays against the outside of the torus moved out by ``offset·w``."""
        if self.project(origin[None, :]).height[0] <= offset * self.max_scale:
            raise ValueError("the eye must be outside the torus")
        hit, distance = _offset_intersect(self, origin, directions, offset)
        position = origin[None, :] + np.where(hit, distance, 0.0)[:, None] * directions
        foot = self.project(position)
        return SurfaceHits(hit=hit, distance=np.where(hit, distance, np.inf), position=position,
                           uv=foot.uv, frame=foot.frame, curvature=self.curvature(foot.frame),
                           scale=foot.scale)
