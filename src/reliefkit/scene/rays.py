"""Per-pixel ray generation: everything a method and the shading need, in tangent space.

:func:`generate_rays` is a pure function of the scene, shared by the CPU and GL backends so that
both trace exactly the same rays. For every pixel whose eye ray meets the surface it gives the
mesh texture coordinate (where the ray meets the polygon), the unit tangent-space view vector V
(toward the eye, ``V_h > 0``), the light vectors L and radiance per light, the world position and
distance of the mesh point, and what converts a found ``t`` to depth. On a curved surface it also
gives the surface's curvature and local texture scale there, from which :meth:`PixelRays.bend`
makes the per-ray bend of the ``silhouettes`` option (``reliefkit.methods._silhouette``).
``generate_rays(scene, offset=c)`` meets the surface moved out along its normal by ``c`` texture
units (the top of a relief volume that rises above the mesh).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .scene import Scene


@dataclass(frozen=True)
class PixelRays:
    """The N covered pixels of an (H, W) image, flat, in row-major pixel order.

    Attributes
    ----------
    shape : (H, W)
    mask : (H, W) bool
        Pixels whose eye ray meets the surface.
    pixel : (N,) int64
        Flat (row-major) index of each covered pixel.
    uv : (N, 2) float64
        Mesh texture coordinate (``uv_mesh`` of DESIGN §2).
    view : (N, 3) float64
        Unit tangent-space vector toward the eye.
    light : (N, L, 3) float64
        Unit tangent-space vector toward each light.
    radiance : (N, L, 3) float64
        Each light's linear RGB radiance at the mesh point (``I_l``).
    position : (N, 3) float64
        World position of the mesh point.
    distance : (N,) float64
        Eye to mesh point, world units.
    axial : (N,) float64
        Cosine between the eye ray and the camera's forward axis (view-space z = distance·axial).
    world_per_uv : float
        World units per texture unit on the surface (its nominal value; ``scale`` is per pixel).
    uv_bounds : ((u0, u1), (v0, v1)) or None
        Where a found uv must stay on a bordered surface; None when the relief tiles.
    frame : (N, 3, 3) float64
        Rows T, B, N (world) at the mesh point.
    curvature : (N, 3) float64
        The surface's second fundamental form ``(L, M, N)`` in the (T, B) frame, world units⁻¹.
    scale : (N,) float64
        World units per texture unit at the mesh point.
    offset : float
        Texture units the intersected surface was moved out along the normal (0: the mesh).
    """

    shape: tuple[int, int]
    mask: np.ndarray
    pixel: np.ndarray
    uv: np.ndarray
    view: np.ndarray
    light: np.ndarray
    radiance: np.ndarray
    position: np.ndarray
    distance: np.ndarray
    axial: np.ndarray
    world_per_uv: float
    uv_bounds: tuple[tuple[float, float], tuple[float, float]] | None
    frame: np.ndarray
    curvature: np.ndarray
    scale: np.ndarray
    offset: float = 0.0

    @property
    def count(self) -> int:
        return int(self.pixel.shape[0])

    def inside(self, uv: np.ndarray) -> np.ndarray:
        """(N,) bool: found texture coordinates that stay on the surface (all on a tiling one)."""
        if self.uv_bounds is None:
            return np.ones(uv.shape[0], dtype=bool)
        (u0, u1), (v0, v1) = self.uv_bounds
        return (uv[:, 0] >= u0) & (uv[:, 0] <= u1) & (uv[:, 1] >= v0) & (uv[:, 1] <= v1)

    def depth(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        """View-space depth (world units along the camera axis) of the found points.

        The found point is ``(t − t_ref)·V`` (texture units) from the mesh point (the ray's point
        at ``t_ref``), toward the eye.
        """
        return (self.distance - (t - t_ref) * self.scale) * self.axial

    def bend(self) -> np.ndarray:
        """(N,) per-ray bend ``q`` of the curved reference surface (texture units⁻¹), for methods
        run with ``silhouettes`` (``reliefkit.methods._silhouette``)."""
        from ..methods._silhouette import bend_values

        return bend_values(self.curvature, self.view, self.scale)

    def scatter(self, values: np.ndarray, fill: float | bool | int) -> np.ndarray:
        """Per-covered-pixel ``values`` (N, ...) placed in an (H, W, ...) image of ``fill``."""
        height, width = self.shape
        out = np.full((height * width, *values.shape[1:]), fill, dtype=values.dtype)
        out[self.pixel] = values
        return out.reshape((height, width, *values.shape[1:]))


def _to_tangent(frame: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """World vectors (N, 3) written in the frames (N, 3, 3), renormalised against rounding."""
    local = np.matmul(frame, vectors[:, :, None])[:, :, 0]
    return local / np.sqrt(np.sum(local * local, axis=-1, keepdims=True))


def generate_rays(scene: Scene, *, offset: float = 0.0) -> PixelRays:
    """The tangent-space rays of every pixel of ``scene`` (a pure function of the scene).

    Parameters
    ----------
    scene : Scene
        Camera, surface and lights.
    offset : float
        Meet the surface moved out along its normal by this many texture units (its local scale
        times this in the world); the frame, curvature and uv are those of the foot point.

    Returns
    -------
    PixelRays
        One entry per covered pixel; its arrays are read-only (the last few scenes' rays are
        kept and shared).

    Examples
    --------
    >>> from reliefkit.scene import Scene, Camera
    >>> rays = generate_rays(Scene(Camera.orbit(60, 30, width=16, height=12)))
    >>> rays.view.shape[1], bool(rays.view[:, 2].min() > 0)
    (3, True)
    """
    offset = float(offset)
    if not np.isfinite(offset) or offset < 0.0:
        raise ValueError(f"ray offset must be a non-negative number, got {offset!r}")
    return _generate(scene, offset)


@functools.lru_cache(maxsize=8)
def _generate(scene: Scene, offset: float) -> PixelRays:
    # a scene is frozen and hashable: renders of one scene by several methods share its rays,
    # which are therefore returned read-only
    camera = scene.camera
    origin = np.asarray(camera.position, dtype=np.float64)
    directions = camera.directions()
    hits = scene.surface.intersect(origin, directions, offset)
    covered = hits.hit
    frame = hits.frame[covered]
    view = _to_tangent(frame, -directions[covered])
    # grazing rounding can leave V_h at or below 0 on a silhouette pixel: drop those pixels
    keep = view[:, 2] > 1e-9
    pixel = np.flatnonzero(covered)[keep]
    frame, view = frame[keep], view[keep]
    position = hits.position[covered][keep]
    forward, _, _ = camera.basis()
    n = pixel.shape[0]
    light = np.empty((n, len(scene.lights), 3))
    radiance = np.empty((n, len(scene.lights), 3))
    for index, source in enumerate(scene.lights):
        to_light, light_radiance = source.at(position)
        light[:, index] = _to_tangent(frame, to_light) if n else to_light
        radiance[:, index] = light_radiance
    mask = np.zeros(camera.width * camera.height, dtype=bool)
    mask[pixel] = True
    rays = PixelRays(
        shape=camera.shape,
        mask=mask.reshape(camera.shape),
        pixel=pixel.astype(np.int64),
        uv=np.ascontiguousarray(hits.uv[covered][keep]),
        view=np.ascontiguousarray(view),
        light=light,
        radiance=radiance,
        position=position,
        distance=hits.distance[covered][keep],
        axial=directions[pixel] @ forward,
        world_per_uv=float(scene.surface.world_per_uv),
        uv_bounds=scene.surface.uv_bounds,
        frame=frame,
        curvature=np.ascontiguousarray(hits.curvature[covered][keep]),
        scale=np.ascontiguousarray(hits.scale[covered][keep]),
        offset=offset,
    )
    for value in vars(rays).values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return rays
