"""Surfaces the relief is mapped onto: a textured plane and a cylinder, with analytic tangents.

Each surface turns eye rays into :class:`SurfaceHits`: where the ray meets the mesh (the polygon
the relief is drawn on), the mesh texture coordinate, the unit tangent frame
``(T, B, N) = (+u, +v, outward normal)`` there (DESIGN §2), the surface's curvature (its second
fundamental form ``(L, M, N)`` in the (T, B) frame, world units⁻¹, ``L = X_TT·N``: a convex
surface with its outward normal has negative entries) and the local scale ``w`` (world units per
texture unit). Texture coordinates scale isotropically with world distance, so a tangent-space
direction is the world direction written in ``(T, B, N)`` and the relief depth ``s`` (texture
units) is ``s·w`` in the world. ``intersect(..., offset=c)`` meets the surface moved along its
normal by ``c·w`` (the top of a relief volume that sits above the mesh); ``project`` maps world
points back to the foot point on the surface (the curved ground truth's coordinates).

The sphere, the torus and loaded meshes live in :mod:`reliefkit.scene.curved` and
:mod:`reliefkit.scene.mesh`; they follow the same interface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfaceHits:
    """Where N eye rays meet a surface (entries where ``hit`` is false are meaningless)."""

    hit: np.ndarray  # (N,) bool
    distance: np.ndarray  # (N,) along the unit eye ray
    position: np.ndarray  # (N, 3) world
    uv: np.ndarray  # (N, 2) mesh texture coordinates
    frame: np.ndarray  # (N, 3, 3): rows T, B, N (world)
    curvature: np.ndarray  # (N, 3): second fundamental form (L, M, N) in (T, B), world⁻¹
    scale: np.ndarray  # (N,) world units per texture unit


@dataclass(frozen=True)
class Projection:
    """World points mapped to their foot points on a surface (along its normal)."""

    height: np.ndarray  # (N,) signed distance above the surface along its normal, world
    uv: np.ndarray  # (N, 2) texture coordinate of the foot point
    scale: np.ndarray  # (N,) world units per texture unit there
    frame: np.ndarray  # (N, 3, 3) rows T, B, N there
    valid: np.ndarray  # (N,) bool: the foot point lies on the surface


def constant_curvature(n: int, l_tt: float, l_bb: float) -> np.ndarray:
    """(n, 3) second fundamental forms ``(L, 0, N)`` of a surface with principal axes T, B."""
    out = np.zeros((n, 3))
    out[:, 0] = l_tt
    out[:, 2] = l_bb
    return out


def _positive(value: float, name: str) -> float:
    number = float(value)
    if not np.isfinite(number) or number <= 0.0:
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return number


@dataclass(frozen=True)
class Plane:
    """A square, textured plane ``z = elevation`` centred on ``(cx, cy)``, facing +z.

    Parameters
    ----------
    size : float
        Side length in world units.
    tiling : float
        Texture repeats across the side: ``uv ∈ [0, tiling]²``, ``u`` along +x, ``v`` along +y.
    tiles : bool
        True: the relief repeats past the plane's uv range (hits that leave it are kept).
        False: the plane has borders, and hits whose found uv leaves ``[0, tiling]²`` are cut
        (a silhouette, as the engines' ``discard``).
    elevation : float
        Height of the plane along +z.
    center : (2,) float
        Centre of the square in x and y.
    """

    size: float = 4.0
    tiling: float = 4.0
    tiles: bool = True
    elevation: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "size", _positive(self.size, "plane size"))
        object.__setattr__(self, "tiling", _positive(self.tiling, "texture tiling"))
        if not np.isfinite(self.elevation):
            raise ValueError(f"plane elevation must be finite, got {self.elevation!r}")

    @property
    def world_per_uv(self) -> float:
        return self.size / self.tiling

    @property
    def uv_bounds(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """((u_min, u_max), (v_min, v_max)) a found uv must stay in, or None when it tiles."""
        return None if self.tiles else ((0.0, self.tiling), (0.0, self.tiling))

    @property
    def curved(self) -> bool:
        return False

    @property
    def max_scale(self) -> float:
        return self.world_per_uv

    scale_gradient = 0.0

    @property
    def bounding_radius(self) -> float:
        return self.size / np.sqrt(2.0)

    def intersect(self, origin: np.ndarray, directions: np.ndarray,
                  offset: float = 0.0) -> SurfaceHits:
        """Eye rays from ``origin`` (3,) along unit ``directions`` (N, 3) against the plane
        (moved up by ``offset`` texture units)."""
        dz = directions[:, 2]
        height = origin[2] - self.elevation - offset * self.world_per_uv
        with np.errstate(divide="ignore", invalid="ignore"):
            distance = np.where(dz < 0.0, -height / dz, np.inf)
        position = origin[None, :] + np.where(np.isfinite(distance), distance, 0.0)[:, None] \
            * directions
        half = self.size / 2.0
        local_x = position[:, 0] - self.center[0]
        local_y = position[:, 1] - self.center[1]
        # the front face only: the eye above the plane, the ray going down
        hit = ((height > 0.0) & (dz < 0.0) & np.isfinite(distance)
               & (np.abs(local_x) <= half) & (np.abs(local_y) <= half))
        uv = np.stack([(local_x / self.size + 0.5) * self.tiling,
                       (local_y / self.size + 0.5) * self.tiling], axis=-1)
        n = directions.shape[0]
        frame = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        return SurfaceHits(hit=hit, distance=distance, position=position, uv=uv, frame=frame,
                           curvature=np.zeros((n, 3)), scale=np.full(n, self.world_per_uv))

    def project(self, points: np.ndarray) -> Projection:
        """Foot points of world ``points`` (N, 3) on the plane."""
        local_x = points[:, 0] - self.center[0]
        local_y = points[:, 1] - self.center[1]
        half = self.size / 2.0
        uv = np.stack([(local_x / self.size + 0.5) * self.tiling,
                       (local_y / self.size + 0.5) * self.tiling], axis=-1)
        n = points.shape[0]
        return Projection(height=points[:, 2] - self.elevation, uv=uv,
                          scale=np.full(n, self.world_per_uv),
                          frame=np.broadcast_to(np.eye(3), (n, 3, 3)).copy(),
                          valid=(np.abs(local_x) <= half) & (np.abs(local_y) <= half))

    def moved(self, offset: float) -> Plane:
        """The same plane moved by ``offset`` world units along its normal."""
        return Plane(size=self.size, tiling=self.tiling, tiles=self.tiles,
                     elevation=self.elevation + offset, center=self.center)


@dataclass(frozen=True)
class Cylinder:
    """An open cylinder of ``radius`` around the world y axis, ``length`` long, centred at 0.

    The point at angle α (from +z toward +x) and height y is ``(R sin α, y, R cos α)``, with
    ``T = (cos α, 0, −sin α)``, ``B = (0, 1, 0)``, ``N = (sin α, 0, cos α)`` (so the top line
    α = 0 has the plane's frame). ``u = (α/2π + 1/2)·tiling`` runs around (it always wraps);
    ``v = (y/length + 1/2)·tiling·length/(2πR)`` along, so texels stay square.

    Parameters
    ----------
    radius, length : float
        World units.
    tiling : float
        Texture repeats around the circumference.
    tiles : bool
        False: hits whose found v leaves the cylinder's length are cut (its two rims).
    """

    radius: float = 0.5
    length: float = 2.0
    tiling: float = 2.0
    tiles: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "cylinder radius"))
        object.__setattr__(self, "length", _positive(self.length, "cylinder length"))
        object.__setattr__(self, "tiling", _positive(self.tiling, "texture tiling"))

    @property
    def world_per_uv(self) -> float:
        return 2.0 * np.pi * self.radius / self.tiling

    @property
    def v_extent(self) -> float:
        return self.length / self.world_per_uv

    @property
    def uv_bounds(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        return None if self.tiles else ((-np.inf, np.inf), (0.0, self.v_extent))

    @property
    def curved(self) -> bool:
        return True

    @property
    def max_scale(self) -> float:
        return self.world_per_uv

    scale_gradient = 0.0

    @property
    def bounding_radius(self) -> float:
        return float(np.hypot(self.radius, self.length / 2.0))

    def intersect(self, origin: np.ndarray, directions: np.ndarray,
                  offset: float = 0.0) -> SurfaceHits:
        """Eye rays against the cylinder's outer side (the nearest crossing in front), moved out
        by ``offset`` texture units."""
        radius = self.radius + offset * self.world_per_uv
        ox, oz = origin[0], origin[2]
        dx, dz = directions[:, 0], directions[:, 2]
        a = dx * dx + dz * dz
        b = 2.0 * (ox * dx + oz * dz)
        c = ox * ox + oz * oz - radius**2
        disc = b * b - 4.0 * a * c
        with np.errstate(divide="ignore", invalid="ignore"):
            distance = np.where((disc >= 0.0) & (a > 0.0),
                                (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a), np.inf)
        finite = np.isfinite(distance)
        position = origin[None, :] + np.where(finite, distance, 0.0)[:, None] * directions
        # outside the cylinder looking at its outer side; the open inside is not drawn
        hit = (c > 0.0) & finite & (distance > 0.0) \
            & (np.abs(position[:, 1]) <= self.length / 2.0)
        foot = self.project(position)
        n = directions.shape[0]
        return SurfaceHits(hit=hit, distance=distance, position=position, uv=foot.uv,
                           frame=foot.frame,
                           curvature=constant_curvature(n, -1.0 / self.radius, 0.0),
                           scale=foot.scale)

    def project(self, points: np.ndarray) -> Projection:
        """Foot points of world ``points`` (N, 3) on the cylinder (radially)."""
        alpha = np.arctan2(points[:, 0], points[:, 2])
        uv = np.stack([(alpha / (2.0 * np.pi) + 0.5) * self.tiling,
                       (points[:, 1] / self.length + 0.5) * self.v_extent], axis=-1)
        sin_a, cos_a = np.sin(alpha), np.cos(alpha)
        zeros, ones = np.zeros_like(alpha), np.ones_like(alpha)
        frame = np.stack([
            np.stack([cos_a, zeros, -sin_a], axis=-1),
            np.stack([zeros, ones, zeros], axis=-1),
            np.stack([sin_a, zeros, cos_a], axis=-1),
        ], axis=1)
        n = points.shape[0]
        return Projection(height=np.hypot(points[:, 0], points[:, 2]) - self.radius, uv=uv,
                          scale=np.full(n, self.world_per_uv), frame=frame,
                          valid=np.abs(points[:, 1]) <= self.length / 2.0)


#: the analytic surfaces of this module (every surface, with the sphere, torus and meshes, is
#: :data:`reliefkit.scene.scene.Surface`)
FlatOrCylinder = Plane | Cylinder
