"""Per-vertex tangent frames, curvature and texture scale of a triangle mesh.

- :func:`mikktspace_tangents`: tangents in the MikkTSpace convention (the one glTF 2.0 and most
  engines and bakers use) where a file has none. Per corner, the triangle's texture-space
  tangent ``∂P/∂u`` is projected onto the plane of the vertex normal and normalised; the corners
  that share a vertex and the orientation of their triangle's uv (preserving or mirrored) are
  averaged with the corner angle (in that plane) as weight; the result is made orthogonal to
  the normal, and the handedness ``w = ±1`` is the orientation (``B = w·N × T``). A vertex whose
  corners come from triangles of both orientations is split in two, as MikkTSpace's per-corner
  output does when it is written back to an indexed mesh.
- :func:`vertex_curvature`: the local quadric of curved relief mapping, fitted per vertex by
  least squares to its one-ring, ``z = ½(L x² + 2M xy + N y²)`` in the vertex's (T, B, N) frame,
  with the ring of all vertices at the same position (uv seams do not cut it).
- :func:`vertex_scale`: world units per texture unit, ``sqrt(area / uv area)`` over the
  triangles around each vertex.

References
----------
Mikkelsen, M. S. (2008). Simulation of wrinkled surfaces revisited. MSc thesis, University of
Copenhagen (the MikkTSpace tangent space); the glTF 2.0 specification, §3.7.2.1 (TANGENT).
Oliveira, M. M., Policarpo, F. (2005). An efficient representation for surface details.
UFRGS RP-351 (a per-vertex quadric fitted to the neighbourhood).
"""

from __future__ import annotations

import numpy as np

#: weight of the pull toward zero curvature in the quadric fit (relative to the ring's size)
RIDGE = 1e-6


def _unit(vectors: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.divide(vectors, norm, out=np.zeros_like(vectors), where=norm > 0)


def any_perpendicular(normals: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit normal."""
    axis = np.where((np.abs(normals[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    return _unit(axis - normals * np.sum(axis * normals, axis=-1, keepdims=True))


def vertex_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Angle-weighted vertex normals (Thürmer & Wüthrich 1998)."""
    corners = positions[faces]  # (F, 3, 3)
    face_normal = _unit(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]))
    out = np.zeros_like(positions)
    for i in range(3):
        a = _unit(corners[:, (i + 1) % 3] - corners[:, i])
        b = _unit(corners[:, (i + 2) % 3] - corners[:, i])
        angle = np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0))
        np.add.at(out, faces[:, i], face_normal * angle[:, None])
    return _unit(out)


def mikktspace_tangents(positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray,
                        faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MikkTSpace-convention tangents; vertices of mixed orientation are split.

    Returns
    -------
    (tangents (V', 4), faces (F, 3), source (V',))
        Tangent xyz and handedness w per vertex of the new indexing, the faces re-indexed, and
        for each new vertex the index of the vertex it copies.
    """
    p, uv = positions[faces], uvs[faces]  # (F, 3, 3), (F, 3, 2)
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    st1, st2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = st1[:, 0] * st2[:, 1] - st2[:, 0] * st1[:, 1]
    preserving = area > 0.0
    # ∂P/∂u of the triangle's affine map, with the sign of the uv area folded out as MikkTSpace
    # does (its direction is the tangent's whatever the orientation)
    face_tangent = st2[:, 1, None] * d1 - st1[:, 1, None] * d2
    face_tangent = _unit(np.where((area < 0.0)[:, None], -face_tangent, face_tangent))
    groups = faces * 2 + (~preserving)[:, None].astype(np.int64)
    keys, group = np.unique(groups.reshape(-1), return_inverse=True)
    group = group.reshape(faces.shape)
    source = keys // 2
    accumulated = np.zeros((keys.shape[0], 3))
    for i in range(3):
        n = normals[faces[:, i]]
        projected = _unit(face_tangent - n * np.sum(face_tangent * n, axis=-1, keepdims=True))
        e1 = p[:, (i + 1) % 3] - p[:, i]
        e2 = p[:, (i + 2) % 3] - p[:, i]
        e1 = _unit(e1 - n * np.sum(e1 * n, axis=-1, keepdims=True))
        e2 = _unit(e2 - n * np.sum(e2 * n, axis=-1, keepdims=True))
        angle = np.arccos(np.clip(np.sum(e1 * e2, axis=-1), -1.0, 1.0))
        np.add.at(accumulated, group[:, i], projected * angle[:, None])
    n = normals[source]
    tangent = _unit(accumulated - n * np.sum(accumulated * n, axis=-1, keepdims=True))
    # triangles without a uv extent leave no direction: any perpendicular keeps the frame whole
    missing = np.linalg.norm(tangent, axis=-1) == 0.0
    tangent[missing] = any_perpendicular(n[missing])
    sign = np.where(keys % 2 == 0, 1.0, -1.0)
    return np.concatenate([tangent, sign[:, None]], axis=-1), group, source


def vertex_scale(positions: np.ndarray, uvs: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """World units per texture unit around each vertex (the mesh's median where undefined)."""
    p, uv = positions[faces], uvs[faces]
    world = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=-1)
    st1, st2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    texture = 0.5 * np.abs(st1[:, 0] * st2[:, 1] - st2[:, 0] * st1[:, 1])
    sum_world = np.zeros(positions.shape[0])
    sum_texture = np.zeros(positions.shape[0])
    for i in range(3):
        np.add.at(sum_world, faces[:, i], world)
        np.add.at(sum_texture, faces[:, i], texture)
    defined = (sum_texture > 0.0) & (sum_world > 0.0)
    scale = np.zeros(positions.shape[0])
    scale[defined] = np.sqrt(sum_world[defined] / sum_texture[defined])
    fallback = float(np.median(scale[defined])) if defined.any() else 1.0
    scale[~defined] = fallback
    return scale


def weld(positions: np.ndarray) -> np.ndarray:
    """Per vertex, the index of one representative of all vertices at the same position."""
    extent = float(np.ptp(positions, axis=0).max()) if positions.size else 1.0
    grid = np.round(positions / (max(extent, 1e-300) * 1e-9)).astype(np.int64)
    _, first, inverse = np.unique(grid, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)]


def vertex_curvature(positions: np.ndarray, normals: np.ndarray, tangents: np.ndarray,
                     faces: np.ndarray) -> np.ndarray:
    """Per-vertex second fundamental form ``(L, M, N)`` in the (T, B) frame, world units⁻¹.

    ``L = X_TT·N``: a sphere of radius R with outward normals gives ``L = N = −1/R``, ``M = 0``.
    """
    welded = weld(positions)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = welded[edges]
    edges = np.unique(np.concatenate([edges, edges[:, ::-1]]), axis=0)
    edges = edges[edges[:, 0] != edges[:, 1]]
    centre, other = edges[:, 0], edges[:, 1]
    # the welded vertex's normal: the mean of its copies' (they may differ at a crease)
    mean_normal = np.zeros_like(positions)
    np.add.at(mean_normal, welded, normals)
    n = _unit(mean_normal[centre])
    e1 = any_perpendicular(n)
    e2 = np.cross(n, e1)
    d = positions[other] - positions[centre]
    x, y, z = np.sum(d * e1, axis=-1), np.sum(d * e2, axis=-1), np.sum(d * n, axis=-1)
    rows = np.stack([0.5 * x * x, x * y, 0.5 * y * y], axis=-1)  # z = ½Lx² + Mxy + ½Ny²
    count = positions.shape[0]
    normal_matrix = np.zeros((count, 3, 3))
    rhs = np.zeros((count, 3))
    np.add.at(normal_matrix, centre, rows[:, :, None] * rows[:, None, :])
    np.add.at(rhs, centre, rows * z[:, None])
    size = np.zeros(count)
    np.add.at(size, centre, np.sum(rows * rows, axis=-1))
    # a small ridge keeps rings too small to fix three coefficients (boundary corners) finite
    normal_matrix += (RIDGE * np.maximum(size, 1e-300) + 1e-300)[:, None, None] * np.eye(3)
    coefficients = np.linalg.solve(normal_matrix, rhs[:, :, None])[:, :, 0]
    # the form as a 3-D tensor S = L e1e1ᵀ + M(e1e2ᵀ + e2e1ᵀ) + N e2e2ᵀ, per welded vertex
    basis1 = np.zeros((count, 3))
    basis2 = np.zeros((count, 3))
    basis1[centre], basis2[centre] = e1, e2
    coeff = np.zeros((count, 3))
    coeff[np.unique(centre)] = coefficients[np.unique(centre)]
    tensor = (coeff[:, 0, None, None] * basis1[:, :, None] * basis1[:, None, :]
              + coeff[:, 1, None, None] * (basis1[:, :, None] * basis2[:, None, :]
                                           + basis2[:, :, None] * basis1[:, None, :])
              + coeff[:, 2, None, None] * basis2[:, :, None] * basis2[:, None, :])
    tensor = tensor[welded]
    t = tangents[:, :3]
    b = tangents[:, 3:4] * np.cross(normals, t)
    return np.stack([np.einsum("ni,nij,nj->n", t, tensor, t),
                     np.einsum("ni,nij,nj->n", t, tensor, b),
                     np.einsum("ni,nij,nj->n", b, tensor, b)], axis=-1)
