"""The ground truth on curved surfaces: the eye ray against the displaced surface, in 3-D.

The relief surface is the base surface offset along its normal by the relief,
``D(u, v) = X(u, v) + (h(u, v) − k)·s·w(u, v)·N(u, v)``, with ``k`` the reference plane's factor
(0 bottom, 1 top, ½ middle; DESIGN §2), ``s`` the relief depth in texture units and ``w`` the
local world units per texture unit. :func:`trace_curved` finds where each pixel's eye ray first
meets it, in world space, without any tangent-space approximation: no tangent plane, no
quadric, no straight-line uv.

- Analytic surfaces (plane, cylinder, sphere, torus) give each world point its foot point on
  the base surface along the normal (``project``: signed height, uv, scale). The displaced
  surface is then the zero set of ``g(X) = height(X) − (h(uv(X)) − k)·s·w(X)``, and the eye ray
  is marched with :func:`reliefkit.scene._implicit.first_crossing` under a Lipschitz bound of g
  (from the height field's steepest bilinear slope), then bisected to 1e-13 world units.
- A loaded mesh is tessellated: each triangle is cut into ``m²`` triangles small enough that
  their uv edges are at most ``texel_fraction`` texels, its points are displaced as above with
  the interpolated normal and scale, and the rays meet that dense mesh (Embree; the hit solved
  again in float64), whose uv is interpolated linearly in each small triangle.

Beside the per-pixel hits, :func:`silhouette_error` and :func:`curved_errors` measure a method's
render against it: pixels whose coverage differs (as a share of the outline's length) and the
texel error where both cover.

References
----------
Hart, J. C. (1996). Sphere tracing (the bounded march); DESIGN §5 (the flat ground truth it
generalises).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from ..materials.field import HeightField
from ..methods.rays import REFERENCE_PLANES
from ..scene import Mesh, Scene
from ..scene._implicit import first_crossing, ray_sphere_span

#: the shortest march step, in texels of the height map at the surface's smallest scale
MIN_STEP_TEXELS = 1.0 / 32.0


@dataclass(frozen=True)
class CurvedHits:
    """Where each pixel's eye ray meets the displaced surface, all (H, W, ...)."""

    hit: np.ndarray  # bool
    uv: np.ndarray  # (H, W, 2), NaN where no hit
    distance: np.ndarray  # eye to the hit, world units (inf where no hit)
    position: np.ndarray  # (H, W, 3) world (NaN where no hit)
    frame: np.ndarray  # (H, W, 3, 3) rows T, B, N of the base surface at the foot point
    seconds: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.hit.shape


def slope_bound(field: HeightField) -> float:
    """A bound on ``|∇h|`` (texture units⁻¹) of the bilinear height field."""
    heights = field.heights.astype(np.float64)
    rows, cols = heights.shape
    if field.wrap:
        dx = np.abs(np.diff(heights, axis=1, append=heights[:, :1])).max()
        dy = np.abs(np.diff(heights, axis=0, append=heights[:1, :])).max()
    else:
        dx = np.abs(np.diff(heights, axis=1)).max() if cols > 1 else 0.0
        dy = np.abs(np.diff(heights, axis=0)).max() if rows > 1 else 0.0
    return float(np.hypot(dx * cols, dy * rows))


def bilinear(heights: np.ndarray, wrap: bool, uv: np.ndarray) -> np.ndarray:
    """Bilinear height at ``uv`` (N, 2), texel centres at ``(j + ½)/W``, in NumPy: the truth's own
    sampler (vectorised over many points, independent of the methods' numba one)."""
    rows, cols = heights.shape
    x = uv[:, 0] * cols - 0.5
    y = uv[:, 1] * rows - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    j0, i0 = x0.astype(np.int64), y0.astype(np.int64)
    if wrap:
        j0, i0 = j0 % cols, i0 % rows
        j1, i1 = (j0 + 1) % cols, (i0 + 1) % rows
    else:
        j1, i1 = np.clip(j0 + 1, 0, cols - 1), np.clip(i0 + 1, 0, rows - 1)
        j0, i0 = np.clip(j0, 0, cols - 1), np.clip(i0, 0, rows - 1)
    top = heights[i0, j0] + (heights[i0, j1] - heights[i0, j0]) * fx
    bottom = heights[i1, j0] + (heights[i1, j1] - heights[i1, j0]) * fx
    return top + (bottom - top) * fy


def _check(scene: Scene, field: HeightField, scale: float, reference: str) -> float:
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be a reliefkit.scene.Scene, got {type(scene).__name__}")
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    if reference not in REFERENCE_PLANES:
        raise ValueError(f"reference must be one of {tuple(REFERENCE_PLANES)}, "
                         f"got {reference!r}")
    value = float(scale)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"scale must be a positive number, got {scale!r}")
    return value


def trace_curved(scene: Scene, field: HeightField, *, scale: float, reference: str = "bottom",
                 texel_fraction: float = 0.5, max_triangles: int = 8_000_000) -> CurvedHits:
    """The eye ray of every pixel against the displaced surface of ``scene``.

    Parameters
    ----------
    scene : Scene
        Camera and surface (any of reliefkit's).
    field : HeightField
        The relief ``h``.
    scale : float
        Relief depth ``s`` in texture units.
    reference : {"bottom", "top", "middle"}
        Where the base surface sits in the relief volume.
    texel_fraction, max_triangles : float, int
        A mesh's tessellation: uv edges of at most this many texels, and at most this many
        triangles (a ``ValueError`` beyond).

    Returns
    -------
    CurvedHits

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> from reliefkit.scene import make_scene
    >>> field = rk.HeightField(np.full((4, 4), 0.5))
    >>> truth = trace_curved(make_scene(0, 0, width=8, height=8, surface="sphere"), field,
    ...                      scale=0.05)
    >>> bool(truth.hit[4, 4])
    True
    """
    s = _check(scene, field, scale, reference)
    k = REFERENCE_PLANES[reference]
    start = time.perf_counter()
    camera = scene.camera
    origin = np.asarray(camera.position, dtype=np.float64)
    directions = camera.directions()
    surface = scene.surface
    n = directions.shape[0]
    if isinstance(surface, Mesh):
        hit, distance, uv, frame = _trace_mesh(surface, field, origin, directions, s, k,
                                               texel_fraction, max_triangles)
    else:
        hit, distance = _trace_analytic(surface, field, origin, directions, s, k)
        uv = np.full((n, 2), np.nan)
        frame = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    position = np.full((n, 3), np.nan)
    position[hit] = origin[None, :] + distance[hit, None] * directions[hit]
    if hit.any() and not isinstance(surface, Mesh):
        foot = surface.project(position[hit])
        uv[hit], frame[hit] = foot.uv, foot.frame
    shape = camera.shape
    return CurvedHits(hit=hit.reshape(shape), uv=uv.reshape(*shape, 2),
                      distance=np.where(hit, distance, np.inf).reshape(shape),
                      position=position.reshape(*shape, 3), frame=frame.reshape(*shape, 3, 3),
                      seconds=time.perf_counter() - start)


def _trace_analytic(surface, field: HeightField, origin, directions, s: float, k: float):
    stretch_depth = k * s * surface.max_scale
    curvature_radius = {"Plane": np.inf, "Cylinder": getattr(surface, "radius", np.inf),
                        "Sphere": getattr(surface, "radius", np.inf),
                        "Torus": getattr(surface, "tube", np.inf)}[type(surface).__name__]
    # uv per world unit below the surface grows as radius/(radius − depth)
    stretch = 1.0 if not np.isfinite(curvature_radius) else \
        curvature_radius / max(curvature_radius - stretch_depth, 1e-9 * curvature_radius)
    gradient = getattr(surface, "scale_gradient", 0.0)
    lipschitz = 1.0 + s * gradient + s * slope_bound(field) * stretch
    texel = min(1.0 / field.shape[0], 1.0 / field.shape[1])
    smallest_scale = _smallest_scale(surface)
    min_step = MIN_STEP_TEXELS * texel * smallest_scale
    heights = field.heights.astype(np.float64)
    margin = 1e-3 * smallest_scale

    def g(points: np.ndarray, index: np.ndarray) -> np.ndarray:
        foot = surface.project(points)
        relief = (bilinear(heights, field.wrap, foot.uv) - k) * s * foot.scale
        value = foot.height - relief
        return np.where(foot.valid, value, np.maximum(np.abs(value), margin))

    if type(surface).__name__ == "Plane":
        # the slab between the two planes that bound the relief
        top = surface.elevation + (1.0 - k) * s * surface.world_per_uv
        bottom = surface.elevation - k * s * surface.world_per_uv
        dz = directions[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            enter = np.where(dz < 0.0, (origin[2] - top) / -dz, np.inf)
            leave = np.where(dz < 0.0, (origin[2] - bottom) / -dz, -np.inf)
        enter = np.maximum(enter, 0.0)
    else:
        bound = surface.bounding_radius + (1.0 - k) * s * surface.max_scale
        enter, leave = ray_sphere_span(origin, directions, np.zeros(3), bound * 1.0001)
    return first_crossing(origin, directions, g, lipschitz, enter, leave, min_step=min_step,
                          tol=1e-13)


def _smallest_scale(surface) -> float:
    name = type(surface).__name__
    if name == "Sphere":
        return surface.world_per_uv * float(np.cos(np.radians(surface.cap)))
    if name == "Torus":
        return 2.0 * np.pi * (surface.ring - surface.tube) / surface.tiling
    return float(surface.world_per_uv)


# ---------------------------------------------------------------- meshes

def _subdivision(surface: Mesh, field: HeightField, texel_fraction: float) -> int:
    uv = surface.uvs[surface.faces]
    edges = np.stack([uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 1], uv[:, 0] - uv[:, 2]], axis=1)
    texels = np.abs(edges) * np.array([field.shape[1], field.shape[0]])
    longest = float(texels.max(axis=-1).max())
    return max(1, int(np.ceil(longest / texel_fraction)))


def _barycentric_grid(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric points (P, 3) of an m-fold subdivided triangle and its triangles (m², 3)."""
    points, index = [], {}
    for i in range(m + 1):
        for j in range(m + 1 - i):
            index[i, j] = len(points)
            points.append((m - i - j, i, j))
    triangles = []
    for i in range(m):
        for j in range(m - i):
            triangles.append((index[i, j], index[i + 1, j], index[i, j + 1]))
            if j < m - i - 1:
                triangles.append((index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]))
    return np.asarray(points, dtype=np.float64) / m, np.asarray(triangles, dtype=np.int64)


def _dense_mesh(surface: Mesh, field: HeightField, s: float, k: float, texel_fraction: float,
                max_triangles: int):
    """The displaced surface as a dense mesh: vertices, faces, and per vertex its uv, its base
    triangle and its barycentric weights there."""
    m = _subdivision(surface, field, texel_fraction)
    faces = surface.faces.shape[0]
    if faces * m * m > max_triangles:
        raise ValueError(f"the curved ground truth of this mesh needs {faces * m * m} triangles "
                         f"(each cut {m}×{m}), over the limit of {max_triangles}: use a smaller "
                         "height map or a mesh with smaller uv triangles")
    weights, small = _barycentric_grid(m)
    corners = surface.faces  # (F, 3)

    def blend(values: np.ndarray) -> np.ndarray:
        return np.einsum("pc,fc...->fp...", weights, values[corners])

    base = blend(surface.positions)
    normal = blend(surface.normals)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    uv = blend(surface.uvs)
    scale = blend(surface.scale)
    heights = bilinear(field.heights.astype(np.float64), field.wrap,
                       uv.reshape(-1, 2)).reshape(uv.shape[:2])
    displaced = base + ((heights - k) * s * scale)[..., None] * normal
    count = weights.shape[0]
    dense_faces = (small[None, :, :] + count * np.arange(faces)[:, None, None]).reshape(-1, 3)
    base_face = np.repeat(np.arange(faces), count)
    base_weights = np.broadcast_to(weights, (faces, count, 3)).reshape(-1, 3)
    return displaced.reshape(-1, 3), dense_faces, uv.reshape(-1, 2), base_face, base_weights


def _trace_mesh(surface: Mesh, field, origin, directions, s, k, texel_fraction, max_triangles):
    """(hit, distance, uv, frame) of the rays against the tessellated displaced mesh."""
    import trimesh

    from ..scene.mesh import _moller_trumbore

    vertices, faces, uv, base_face, base_weights = _dense_mesh(surface, field, s, k,
                                                               texel_fraction, max_triangles)
    dense = trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False)
    n = directions.shape[0]
    found, ray = dense.ray.intersects_id(np.broadcast_to(origin, (n, 3)), directions,
                                         multiple_hits=False, return_locations=False)[:2]
    corners = vertices[faces[found]]
    t, b1, b2 = _moller_trumbore(origin, directions[ray], corners)
    geometric = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    front = np.sum(geometric * directions[ray], axis=-1) < 0.0
    rows, small = ray[front], faces[found[front]]
    weights = np.stack([1.0 - b1, b1, b2], axis=-1)[front]
    weights[:, 0] -= b2[front]
    hit = np.zeros(n, dtype=bool)
    hit[rows] = True
    distance = np.full(n, np.inf)
    distance[rows] = t[front]
    hit_uv = np.full((n, 2), np.nan)
    hit_uv[rows] = np.einsum("kc,kcd->kd", weights, uv[small])
    # the base triangle under the small one, and the hit's barycentrics in it
    base_bary = np.einsum("kc,kcd->kd", weights, base_weights[small])
    frame = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    if rows.size:
        frame[rows] = surface.interpolate(base_face[small[:, 0]], base_bary)[1]
    return hit, distance, hit_uv, frame


# ---------------------------------------------------------------- measuring renders against it

def outline(mask: np.ndarray) -> np.ndarray:
    """Pixels of ``mask`` with a 4-neighbour outside it (the image's border is not an outline:
    beyond it the object goes on)."""
    inner = ndimage.binary_erosion(mask, structure=ndimage.generate_binary_structure(2, 1),
                                   border_value=1)
    return mask & ~inner


def silhouette_error(shown: np.ndarray, truth: np.ndarray) -> float:
    """Pixels wrongly covered or uncovered, as a share of the true outline's length (pixels)."""
    length = int(outline(truth).sum())
    if length == 0:
        return 0.0 if not np.any(shown != truth) else float("inf")
    return float(np.count_nonzero(shown != truth)) / length


def curved_errors(result, truth: CurvedHits, field: HeightField) -> dict[str, Any]:
    """A render's error against the curved ground truth: texel error where both cover, and
    the silhouette error."""
    both = result.mask & truth.hit
    error = np.full(truth.shape, np.nan)
    error[both] = field.distance_texels(result.uv[both], truth.uv[both])
    values = error[both]
    return {
        "error": error,
        "pixels": int(both.sum()),
        "mean_error": float(values.mean()) if values.size else float("nan"),
        "p95_error": float(np.percentile(values, 95)) if values.size else float("nan"),
        "share_over_1": float((values > 1.0).mean()) if values.size else float("nan"),
        "silhouette_error": silhouette_error(result.mask, truth.hit),
        "wrongly_covered": int(np.count_nonzero(result.mask & ~truth.hit)),
        "wrongly_uncovered": int(np.count_nonzero(~result.mask & truth.hit)),
        "outline": int(outline(truth.hit).sum()),
    }


def render_curved_truth(scene: Scene, material, *, scale: float | None = None,
                        reference: str = "bottom", shadows: str | None = None):
    """The curved ground truth shaded as reliefkit shades every method: a RenderResult
    (method ``"curved_truth"``) whose uv is the truth's; ``error`` is zero where it covers."""
    from ..render.cpu import as_material
    from ..render.result import RenderResult
    from ..scene.rays import _to_tangent
    from ..shading import shade, shadow_visibility

    material = as_material(material)
    s = material.default_scale if scale is None else float(scale)
    field = material.height
    truth = trace_curved(scene, field, scale=s, reference=reference)
    start = time.perf_counter()
    hit = truth.hit.reshape(-1)
    frame = truth.frame.reshape(-1, 3, 3)[hit]
    directions = scene.camera.directions()[hit]
    view = _to_tangent(frame, -directions)
    # the foot frame can face away from a hit on a steep wall seen at grazing: keep V_h > 0
    view[:, 2] = np.maximum(view[:, 2], 1e-6)
    view /= np.linalg.norm(view, axis=-1, keepdims=True)
    position = truth.position.reshape(-1, 3)[hit]
    count = int(hit.sum())
    light = np.empty((count, len(scene.lights), 3))
    radiance = np.empty_like(light)
    for index, source in enumerate(scene.lights):
        to_light, light_radiance = source.at(position)
        light[:, index] = _to_tangent(frame, to_light) if count else to_light
        radiance[:, index] = light_radiance
    uv = truth.uv.reshape(-1, 2)[hit]
    visibility, shadow_fetches = shadow_visibility(field, uv, light, scale=s,
                                                   mode="none" if shadows is None else shadows)
    colour = shade(uv, view, light, radiance, albedo=material.albedo,
                   normals=material.normal_map(s), wrap=field.wrap, visibility=visibility,
                   model=scene.shading)
    height, width = truth.shape
    image = np.broadcast_to(np.asarray(scene.background, np.float32), (height, width, 3)).copy()
    image.reshape(-1, 3)[hit] = colour.astype(np.float32)
    forward, _, _ = scene.camera.basis()
    axial = scene.camera.directions() @ forward
    depth = np.where(truth.hit.reshape(-1), truth.distance.reshape(-1) * axial, np.inf)
    zeros = np.zeros(truth.shape, dtype=np.int32)
    shadow = np.zeros(height * width, dtype=np.int32)
    shadow[hit] = shadow_fetches
    return RenderResult(
        image=image, mask=truth.hit.copy(), covered=truth.hit.copy(), uv=truth.uv.copy(),
        t=np.where(truth.hit, 0.0, np.nan), depth=depth.reshape(truth.shape), fetches=zeros,
        iterations=zeros.copy(), converged=truth.hit.copy(), valid=truth.hit.copy(),
        shadow_fetches=shadow.reshape(truth.shape), error=np.where(truth.hit, 0.0, np.nan),
        method="curved_truth", material=material.name, backend="cpu", reference=reference,
        scale=s, params={}, seconds={"trace": truth.seconds,
                                     "shade": time.perf_counter() - start},
    )


def replace_error(result, error: np.ndarray):
    """``result`` with its ``error`` AOV replaced."""
    return dataclasses.replace(result, error=error)
