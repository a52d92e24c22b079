"""Small generated meshes and files for the mesh tests (written to a test's tmp_path)."""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np


def grid_faces(rows: int, cols: int) -> np.ndarray:
    """Two counter-clockwise triangles per cell of a (rows+1) × (cols+1) vertex grid."""
    index = np.arange((rows + 1) * (cols + 1)).reshape(rows + 1, cols + 1)
    a, b, c, d = index[:-1, :-1], index[:-1, 1:], index[1:, 1:], index[1:, :-1]
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                           np.stack([a, c, d], -1).reshape(-1, 3)])


def sphere_mesh(radius=0.5, tiling=4.0, lon=96, lat=48, cap=80.0):
    """A Mercator-textured sphere like reliefkit.scene.Sphere: positions, faces, uvs."""
    lam = np.linspace(-np.pi, np.pi, lon + 1)
    phi = np.linspace(-np.radians(cap), np.radians(cap), lat + 1)
    grid_l, grid_p = np.meshgrid(lam, phi)
    positions = radius * np.stack([np.cos(grid_p) * np.sin(grid_l), np.sin(grid_p),
                                   np.cos(grid_p) * np.cos(grid_l)], -1).reshape(-1, 3)
    uvs = np.stack([(grid_l / (2 * np.pi) + 0.5) * tiling,
                    np.arctanh(np.sin(grid_p)) * tiling / (2 * np.pi)], -1).reshape(-1, 2)
    return positions, grid_faces(lat, lon), uvs


def cylinder_mesh(radius=0.5, length=1.0, around=64, along=8):
    """An open cylinder around y with u around and v along: positions, faces, uvs, and its
    analytic tangents ∂X/∂u (unit)."""
    alpha = np.linspace(-np.pi, np.pi, around + 1)
    y = np.linspace(-length / 2, length / 2, along + 1)
    grid_a, grid_y = np.meshgrid(alpha, y)
    positions = np.stack([radius * np.sin(grid_a), grid_y, radius * np.cos(grid_a)],
                         -1).reshape(-1, 3)
    uvs = np.stack([grid_a / (2 * np.pi) + 0.5, grid_y / (2 * np.pi * radius)],
                   -1).reshape(-1, 2)
    tangents = np.stack([np.cos(grid_a), np.zeros_like(grid_a), -np.sin(grid_a)],
                        -1).reshape(-1, 3)
    return positions, grid_faces(along, around), uvs, tangents


def quad():
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    return positions, faces, uvs


def write_obj(path: Path, positions, faces, uvs=None, normals=None) -> Path:
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in positions]
    if uvs is not None:
        lines += [f"vt {u:.17g} {v:.17g}" for u, v in uvs]
    if normals is not None:
        lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in normals]
    for face in np.asarray(faces) + 1:
        if uvs is not None and normals is not None:
            lines.append("f " + " ".join(f"{i}/{i}/{i}" for i in face))
        elif uvs is not None:
            lines.append("f " + " ".join(f"{i}/{i}" for i in face))
        else:
            lines.append("f " + " ".join(str(i) for i in face))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_gltf(path: Path, positions, faces, uvs=None, normals=None, tangents=None,
               matrix=None) -> Path:
    """A glTF 2.0 file with one embedded buffer (uv written in glTF's top-left convention)."""
    from pygltflib import (
        ARRAY_BUFFER,
        ELEMENT_ARRAY_BUFFER,
        FLOAT,
        GLTF2,
        UNSIGNED_INT,
        Accessor,
        Attributes,
        Buffer,
        BufferView,
        Mesh,
        Node,
        Primitive,
        Scene,
    )

    blobs, views, accessors = [], [], []
    attributes = {}

    def add(array, kind, component, target, name=None):
        data = np.ascontiguousarray(array).tobytes()
        offset = sum(len(b) for b in blobs)
        blobs.append(data)
        views.append(BufferView(buffer=0, byteOffset=offset, byteLength=len(data),
                                target=target))
        accessors.append(Accessor(bufferView=len(views) - 1, componentType=component,
                                  count=len(array), type=kind))
        if name:
            attributes[name] = len(accessors) - 1
        return len(accessors) - 1

    add(np.asarray(positions, np.float32), "VEC3", FLOAT, ARRAY_BUFFER, "POSITION")
    if normals is not None:
        add(np.asarray(normals, np.float32), "VEC3", FLOAT, ARRAY_BUFFER, "NORMAL")
    if uvs is not None:
        flipped = np.asarray(uvs, np.float64).copy()
        flipped[:, 1] = 1.0 - flipped[:, 1]
        add(flipped.astype(np.float32), "VEC2", FLOAT, ARRAY_BUFFER, "TEXCOORD_0")
    if tangents is not None:
        add(np.asarray(tangents, np.float32), "VEC4", FLOAT, ARRAY_BUFFER, "TANGENT")
    indices = add(np.asarray(faces, np.uint32).reshape(-1), "SCALAR", UNSIGNED_INT,
                  ELEMENT_ARRAY_BUFFER)
    accessors[0].min = np.asarray(positions, np.float32).min(0).tolist()
    accessors[0].max = np.asarray(positions, np.float32).max(0).tolist()
    blob = b"".join(blobs)
    node = Node(mesh=0) if matrix is None else Node(mesh=0, matrix=list(
        np.asarray(matrix, float).T.reshape(-1)))
    gltf = GLTF2(
        scene=0, scenes=[Scene(nodes=[0])], nodes=[node],
        meshes=[Mesh(primitives=[Primitive(attributes=Attributes(**attributes),
                                           indices=indices)])],
        accessors=accessors, bufferViews=views,
        buffers=[Buffer(byteLength=len(blob), uri="data:application/octet-stream;base64,"
                        + base64.b64encode(blob).decode("ascii"))],
    )
    gltf.save(str(path))
    return path
