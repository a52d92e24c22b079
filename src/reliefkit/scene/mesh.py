"""Triangle meshes as surfaces: a user's model with its UVs, tangents and per-vertex curvature.

A :class:`Mesh` is built from arrays (:meth:`Mesh.from_arrays`) or read from a file
(:func:`reliefkit.scene.load_mesh`: OBJ and glTF 2.0). It is checked and repaired on the way in:
a mesh without texture coordinates, without triangles or over :data:`MAX_TRIANGLES` is an error
(one line); triangles with non-finite or repeated vertices or no area are dropped, and a mesh
that is not manifold or has triangles without a uv extent is kept, each with one
:class:`MeshWarning`. Normals are computed where the file has none (angle-weighted), tangents
where it has none (MikkTSpace convention, :mod:`reliefkit.scene.tangents`), and the per-vertex
curvature and texture scale always.

Rays meet the mesh (or its shell moved out along the vertex normals by ``offset`` texture units,
the top of a relief volume above it) through Embree (``embreex``, via trimesh), and the hit is
then solved again in float64 on its triangle, whose attributes are interpolated with the
barycentric weights as a rasteriser does: uv, normal, tangent (made orthogonal to the
interpolated normal), handedness, curvature and scale. Only front faces are drawn.

:func:`mesh_arrays` gives the arrays a GPU program needs (positions, normals, uvs, tangents with
handedness, indices, per-vertex curvature and scale).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .surfaces import SurfaceHits
from .tangents import (
    _unit,
    any_perpendicular,
    mikktspace_tangents,
    vertex_curvature,
    vertex_normals,
    vertex_scale,
)

#: the most triangles a mesh may have (a guard against a scanned model of hundreds of millions)
MAX_TRIANGLES = 4_000_000


class MeshWarning(UserWarning):
    """A mesh had a defect that was repaired or is drawn as it is."""


@dataclass(frozen=True)
class MeshArrays:
    """The arrays of a mesh for a GPU program (float32 attributes, uint32 indices)."""

    positions: np.ndarray  # (V, 3)
    normals: np.ndarray  # (V, 3) unit
    uvs: np.ndarray  # (V, 2), OpenGL convention (v up)
    tangents: np.ndarray  # (V, 4): unit xyz ⟂ normal, w = ±1 (B = w·N × T)
    indices: np.ndarray  # (F·3,) counter-clockwise front faces
    curvature: np.ndarray  # (V, 3): (L, M, N) in (T, B), world units⁻¹
    scale: np.ndarray  # (V,) world units per texture unit


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh with texture coordinates, as a surface the relief is mapped onto.

    Build it with :meth:`from_arrays` or :func:`reliefkit.scene.load_mesh`; the fields are the
    checked, repaired arrays (float64; ``faces`` int64).
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    tangents: np.ndarray
    faces: np.ndarray
    curvature: np.ndarray
    scale: np.ndarray
    name: str = "mesh"
    _intersectors: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_arrays(
        cls,
        positions: npt.ArrayLike,
        faces: npt.ArrayLike,
        uvs: npt.ArrayLike | None,
        *,
        normals: npt.ArrayLike | None = None,
        tangents: npt.ArrayLike | None = None,
        name: str = "mesh",
    ) -> Mesh:
        """Check, repair and complete a mesh given as arrays.

        Parameters
        ----------
        positions : (V, 3)
        faces : (F, 3) vertex indices, counter-clockwise seen from the front
        uvs : (V, 2) texture coordinates, OpenGL convention (v up), or None (an error)
        normals : (V, 3), optional
        tangents : (V, 4), optional
            xyz and handedness w (glTF's TANGENT); generated in the MikkTSpace convention when
            missing.
        name : str
            For messages.
        """
        points = np.asarray(positions, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"{name}: vertex positions must have shape (V, 3), got "
                             f"{points.shape}")
        if uvs is None:
            raise ValueError(f"{name} has no texture coordinates (UVs): relief mapping needs "
                             "them")
        coords = np.asarray(uvs, dtype=np.float64)
        if coords.shape != (points.shape[0], 2):
            raise ValueError(f"{name}: texture coordinates must have shape ({points.shape[0]}, "
                             f"2), got {coords.shape}")
        index = np.asarray(faces)
        if index.ndim != 2 or index.shape[1] != 3 or not np.issubdtype(index.dtype, np.integer):
            raise ValueError(f"{name}: faces must be integer vertex indices of shape (F, 3), "
                             f"got {index.shape} {index.dtype}")
        index = index.astype(np.int64)
        if index.shape[0] == 0:
            raise ValueError(f"{name} has no triangles")
        if index.shape[0] > MAX_TRIANGLES:
            raise ValueError(f"{name} has {index.shape[0]} triangles, over the limit of "
                             f"{MAX_TRIANGLES}")
        if index.min() < 0 or index.max() >= points.shape[0]:
            raise ValueError(f"{name}: a face refers to a vertex that does not exist (indices "
                             f"must lie in [0, {points.shape[0] - 1}])")
        given_normals = None if normals is None else np.asarray(normals, dtype=np.float64)
        given_tangents = None if tangents is None else np.asarray(tangents, dtype=np.float64)
        for label, array, width in (("normals", given_normals, 3),
                                    ("tangents", given_tangents, 4)):
            if array is not None and array.shape != (points.shape[0], width):
                raise ValueError(f"{name}: {label} must have shape ({points.shape[0]}, "
                                 f"{width}), got {array.shape}")
        index = _drop_bad_triangles(points, coords, index, name)
        used = np.unique(index)  # vertices no triangle uses are dropped
        remap = np.full(points.shape[0], -1, dtype=np.int64)
        remap[used] = np.arange(used.shape[0])
        index = remap[index]
        points, coords = points[used], coords[used]
        given_normals = None if given_normals is None else given_normals[used]
        given_tangents = None if given_tangents is None else given_tangents[used]
        _warn_defects(coords, index, name, points)
        normal = _vertex_normals(points, index, given_normals, name)
        if given_tangents is not None and np.all(np.isfinite(given_tangents)) \
                and np.all(np.linalg.norm(given_tangents[:, :3], axis=-1) > 0):
            tangent = _orthogonal_tangents(given_tangents, normal)
        else:
            if given_tangents is not None:
                warnings.warn(MeshWarning(f"{name}: its tangents are not finite or zero; "
                                          "generated instead"), stacklevel=2)
            tangent, index, source = mikktspace_tangents(points, normal, coords, index)
            points, coords, normal = points[source], coords[source], normal[source]
        curvature = vertex_curvature(points, normal, tangent, index)
        scale = vertex_scale(points, coords, index)
        return cls(positions=points, normals=normal, uvs=coords, tangents=tangent, faces=index,
                   curvature=curvature, scale=scale, name=name)

    # ---------------------------------------------------------------- as a surface

    @property
    def curved(self) -> bool:
        return bool(np.any(np.abs(self.curvature) * self.bounding_radius > 1e-6))

    @property
    def world_per_uv(self) -> float:
        return float(np.median(self.scale))

    @property
    def max_scale(self) -> float:
        return float(self.scale.max())

    @property
    def uv_bounds(self) -> None:
        return None

    @property
    def center(self) -> np.ndarray:
        return 0.5 * (self.positions.min(axis=0) + self.positions.max(axis=0))

    @property
    def bounding_radius(self) -> float:
        return float(np.linalg.norm(self.positions - self.center, axis=-1).max())

    def shell(self, offset: float) -> np.ndarray:
        """Vertex positions moved out along the normals by ``offset`` texture units."""
        return self.positions + (offset * self.scale)[:, None] * self.normals

    def _intersector(self, offset: float):
        if offset not in self._intersectors:
            import trimesh

            if len(self._intersectors) > 4:
                self._intersectors.clear()
            geometry = trimesh.Trimesh(vertices=self.shell(offset), faces=self.faces,
                                       process=False, validate=False)
            self._intersectors[offset] = geometry.ray
        return self._intersectors[offset]

    def intersect(self, origin: np.ndarray, directions: np.ndarray,
                  offset: float = 0.0) -> SurfaceHits:
        """Eye rays from ``origin`` against the front faces of the mesh (or its shell)."""
        n = directions.shape[0]
        origins = np.broadcast_to(origin, (n, 3))
        triangle = np.full(n, -1, dtype=np.int64)
        found, ray = self._intersector(offset).intersects_id(
            origins, directions, multiple_hits=False, return_locations=False)[:2]
        triangle[ray] = found
        shell = self.shell(offset)
        hit = triangle >= 0
        rows = np.flatnonzero(hit)
        corners = shell[self.faces[triangle[rows]]]
        distance, b1, b2 = _moller_trumbore(origin, directions[rows], corners)
        geometric = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        front = np.sum(geometric * directions[rows], axis=-1) < 0.0
        hit[rows[~front]] = False
        weights = np.stack([1.0 - b1 - b2, b1, b2], axis=-1)
        full_distance = np.full(n, np.inf)
        full_distance[rows] = distance
        position = np.zeros((n, 3))
        position[rows] = origin[None, :] + distance[:, None] * directions[rows]
        attributes = self.interpolate(triangle[rows], weights)
        uv = np.zeros((n, 2))
        frame = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        curvature = np.zeros((n, 3))
        scale = np.full(n, self.world_per_uv)
        uv[rows], frame[rows], curvature[rows], scale[rows] = attributes
        return SurfaceHits(hit=hit, distance=full_distance, position=position, uv=uv,
                           frame=frame, curvature=curvature, scale=scale)

    def interpolate(self, triangles: np.ndarray, weights: np.ndarray):
        """(uv, frame, curvature, scale) at barycentric ``weights`` (K, 3) in ``triangles``."""
        corners = self.faces[triangles]

        def blend(values: np.ndarray) -> np.ndarray:
            return np.einsum("kc,kc...->k...", weights, values[corners])

        normal = _unit(blend(self.normals))
        tangent = blend(self.tangents[:, :3])
        tangent = _unit(tangent - normal * np.sum(tangent * normal, axis=-1, keepdims=True))
        degenerate = np.linalg.norm(tangent, axis=-1) == 0.0
        tangent[degenerate] = any_perpendicular(normal[degenerate])
        sign = np.where(blend(self.tangents[:, 3]) < 0.0, -1.0, 1.0)
        bitangent = sign[:, None] * np.cross(normal, tangent)
        frame = np.stack([tangent, bitangent, normal], axis=1)
        return blend(self.uvs), frame, blend(self.curvature), blend(self.scale)


def _moller_trumbore(origin: np.ndarray, directions: np.ndarray, corners: np.ndarray):
    """Ray parameter and barycentrics (b1, b2) of rays against their triangles, in float64."""
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 0]
    p = np.cross(directions, e2)
    det = np.sum(e1 * p, axis=-1)
    det = np.where(det == 0.0, 1e-300, det)
    s = origin[None, :] - corners[:, 0]
    b1 = np.sum(s * p, axis=-1) / det
    q = np.cross(s, e1)
    b2 = np.sum(directions * q, axis=-1) / det
    t = np.sum(e2 * q, axis=-1) / det
    # Embree found the triangle; rounding at its edges is clamped back onto it
    b1 = np.clip(b1, 0.0, 1.0)
    b2 = np.clip(b2, 0.0, 1.0 - b1)
    return t, b1, b2


def _drop_bad_triangles(points: np.ndarray, uvs: np.ndarray, faces: np.ndarray,
                        name: str) -> np.ndarray:
    finite = np.all(np.isfinite(points), axis=-1) & np.all(np.isfinite(uvs), axis=-1)
    corners = points[faces]
    area = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]),
                          axis=-1)
    extent = float(np.ptp(points[finite], axis=0).max()) if finite.any() else 0.0
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) \
        | (faces[:, 0] == faces[:, 2])
    good = np.all(finite[faces], axis=-1) & ~repeated & (area > 1e-12 * extent * extent) \
        & np.isfinite(area)
    dropped = int((~good).sum())
    if dropped == faces.shape[0]:
        raise ValueError(f"{name} has no usable triangle (all {dropped} are degenerate or have "
                         "non-finite vertices)")
    if dropped:
        warnings.warn(MeshWarning(f"{name}: dropped {dropped} of {faces.shape[0]} triangles "
                                  "(degenerate, or with non-finite vertices)"), stacklevel=3)
    return faces[good]


def _warn_defects(uvs: np.ndarray, faces: np.ndarray, name: str, points: np.ndarray) -> None:
    from .tangents import weld

    uv = uvs[faces]
    st1, st2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    flat = np.abs(st1[:, 0] * st2[:, 1] - st2[:, 0] * st1[:, 1]) <= 1e-14
    if flat.any():
        warnings.warn(MeshWarning(f"{name}: {int(flat.sum())} triangles have no texture extent "
                                  "(their uv corners are collinear); their tangents come from "
                                  "their neighbours"), stacklevel=3)
    welded = weld(points)[faces]
    edges = np.sort(np.concatenate([welded[:, [0, 1]], welded[:, [1, 2]], welded[:, [2, 0]]]),
                    axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    shared = int((counts > 2).sum())
    if shared:
        warnings.warn(MeshWarning(f"{name} is not manifold: {shared} edges are shared by more "
                                  "than two triangles (drawn as it is)"), stacklevel=3)


def _vertex_normals(points: np.ndarray, faces: np.ndarray, given: np.ndarray | None,
                    name: str) -> np.ndarray:
    computed = vertex_normals(points, faces)
    if given is None:
        return computed
    length = np.linalg.norm(given, axis=-1)
    bad = ~np.isfinite(length) | (length < 1e-12)
    used = np.zeros(points.shape[0], dtype=bool)
    used[faces.reshape(-1)] = True
    if np.any(bad & used):
        warnings.warn(MeshWarning(f"{name}: {int((bad & used).sum())} vertex normals are zero or "
                                  "not finite; computed from the triangles instead"),
                      stacklevel=3)
    out = np.where(bad[:, None], computed, given / np.where(bad, 1.0, length)[:, None])
    return out


def _orthogonal_tangents(tangents: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """A file's tangents made unit and orthogonal to the normals, w = ±1."""
    xyz = tangents[:, :3] - normals * np.sum(tangents[:, :3] * normals, axis=-1, keepdims=True)
    xyz = _unit(xyz)
    parallel = np.linalg.norm(xyz, axis=-1) == 0.0
    xyz[parallel] = any_perpendicular(normals[parallel])
    sign = np.where(tangents[:, 3] < 0.0, -1.0, 1.0)
    return np.concatenate([xyz, sign[:, None]], axis=-1)


def mesh_arrays(mesh: Mesh) -> MeshArrays:
    """The arrays of ``mesh`` for a GPU program: positions, normals, uvs, tangents with
    handedness, indices, per-vertex curvature and scale.

    Examples
    --------
    >>> import numpy as np
    >>> quad = Mesh.from_arrays([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
    ...                         [[0, 1, 2], [0, 2, 3]], [[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> arrays = mesh_arrays(quad)
    >>> arrays.tangents[0].tolist(), arrays.indices.tolist()
    ([1.0, 0.0, 0.0, 1.0], [0, 1, 2, 0, 2, 3])
    """
    if not isinstance(mesh, Mesh):
        raise ValueError(f"mesh_arrays takes a reliefkit Mesh, got {type(mesh).__name__}")
    return MeshArrays(
        positions=mesh.positions.astype(np.float32),
        normals=mesh.normals.astype(np.float32),
        uvs=mesh.uvs.astype(np.float32),
        tangents=mesh.tangents.astype(np.float32),
        indices=mesh.faces.reshape(-1).astype(np.uint32),
        curvature=mesh.curvature.astype(np.float32),
        scale=mesh.scale.astype(np.float32),
    )


def load_mesh(path, *, name: str | None = None) -> Mesh:
    """Read a mesh file (``.obj``, ``.gltf`` or ``.glb``): see :mod:`reliefkit.scene.mesh_io`."""
    from .mesh_io import read_mesh

    return read_mesh(path, name=name)
