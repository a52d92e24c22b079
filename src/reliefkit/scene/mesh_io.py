"""Reading meshes: Wavefront OBJ (trimesh's parser) and glTF 2.0 (``.gltf``/``.glb``, pygltflib).

OBJ parts (objects or material groups) are joined; a part without texture coordinates is left
out with a :class:`~reliefkit.scene.mesh.MeshWarning` (an error when no part has any). glTF:
every triangle primitive of the default scene's node tree, placed by its nodes' transforms,
with POSITION, NORMAL, TEXCOORD_0 and TANGENT where present (TANGENT is kept, so tangents baked
by the exporter are the ones used; the glTF texture origin is the image's top left, so v becomes
``1 − v``). Primitives that are not triangle lists, or use sparse or compressed accessors, are
left out with a warning. A file that cannot be read is a one-line ``ValueError``.

References
----------
The Khronos Group, glTF 2.0 specification (§3.6 accessors, §3.5 node transforms, §3.7.2.1
mesh attributes).
"""

from __future__ import annotations

import base64
import warnings
from pathlib import Path

import numpy as np

from .mesh import MAX_TRIANGLES, Mesh, MeshWarning

#: the largest mesh file read (bytes)
MAX_FILE_BYTES = 1 << 30
SUFFIXES = (".obj", ".gltf", ".glb")

_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
               5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_mesh(path, *, name: str | None = None) -> Mesh:
    """Read an OBJ or glTF 2.0 file as a :class:`Mesh` (see the module notes)."""
    target = Path(path)
    label = name or target.name
    if target.suffix.lower() not in SUFFIXES:
        raise ValueError(f"mesh {str(target)!r} must be one of {', '.join(SUFFIXES)}")
    if not target.is_file():
        raise ValueError(f"mesh file {str(target)!r} does not exist")
    if target.stat().st_size > MAX_FILE_BYTES:
        raise ValueError(f"mesh file {str(target)!r} is {target.stat().st_size} bytes, over "
                         f"the limit of {MAX_FILE_BYTES}")
    if target.suffix.lower() == ".obj":
        parts = _read_obj(target, label)
    else:
        parts = _read_gltf(target, label)
    return _join(parts, label)


def _join(parts: list[dict], label: str) -> Mesh:
    if not parts:
        raise ValueError(f"{label} has no triangles")
    with_uv = [p for p in parts if p["uvs"] is not None]
    if not with_uv:
        raise ValueError(f"{label} has no texture coordinates (UVs): relief mapping needs them")
    if len(with_uv) < len(parts):
        warnings.warn(MeshWarning(f"{label}: left out {len(parts) - len(with_uv)} of "
                                  f"{len(parts)} parts that have no texture coordinates"),
                      stacklevel=3)
    total = sum(p["faces"].shape[0] for p in with_uv)
    if total > MAX_TRIANGLES:
        raise ValueError(f"{label} has {total} triangles, over the limit of {MAX_TRIANGLES}")
    offset = 0
    faces, positions, uvs, normals, tangents = [], [], [], [], []
    all_normals = all(p["normals"] is not None for p in with_uv)
    all_tangents = all(p["tangents"] is not None for p in with_uv)
    for part in with_uv:
        faces.append(part["faces"] + offset)
        offset += part["positions"].shape[0]
        positions.append(part["positions"])
        uvs.append(part["uvs"])
        if all_normals:
            normals.append(part["normals"])
        if all_tangents:
            tangents.append(part["tangents"])
    return Mesh.from_arrays(np.concatenate(positions), np.concatenate(faces),
                            np.concatenate(uvs),
                            normals=np.concatenate(normals) if all_normals else None,
                            tangents=np.concatenate(tangents) if all_tangents else None,
                            name=label)


# ---------------------------------------------------------------- OBJ

def _read_obj(path: Path, label: str) -> list[dict]:
    from trimesh.exchange.obj import load_obj

    try:
        with path.open("r", encoding="utf-8", errors="replace") as handle:
            loaded = load_obj(handle, maintain_order=True, group_material=True)
    except Exception as error:  # the parser raises whatever a malformed line leads to
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ValueError(f"cannot read {label} as OBJ: {message}") from None
    parts = []
    for geometry in loaded.get("geometry", {}).values():
        vertices = np.asarray(geometry.get("vertices", np.zeros((0, 3))), dtype=np.float64)
        faces = np.asarray(geometry.get("faces", np.zeros((0, 3))), dtype=np.int64)
        if vertices.shape[0] == 0 or faces.size == 0:
            continue
        visual = geometry.get("visual")
        uv = getattr(visual, "uv", None)
        normals = geometry.get("vertex_normals")
        parts.append({
            "positions": vertices, "faces": faces.reshape(-1, 3),
            "uvs": None if uv is None or len(uv) != len(vertices) else np.asarray(
                uv, dtype=np.float64)[:, :2],
            "normals": None if normals is None or len(normals) != len(vertices) else np.asarray(
                normals, dtype=np.float64),
            "tangents": None,
        })
    return parts


# ---------------------------------------------------------------- glTF

def _read_gltf(path: Path, label: str) -> list[dict]:
    from pygltflib import GLTF2

    try:
        gltf = GLTF2().load(str(path))
    except Exception as error:  # pygltflib raises JSON, struct and key errors alike
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ValueError(f"cannot read {label} as glTF: {message}") from None
    if gltf is None:
        raise ValueError(f"cannot read {label} as glTF")
    buffers = [_buffer_bytes(gltf, i, path, label) for i in range(len(gltf.buffers))]
    parts: list[dict] = []
    skipped: list[str] = []
    scene_index = gltf.scene if gltf.scene is not None else 0
    if gltf.scenes and scene_index < len(gltf.scenes):
        roots = gltf.scenes[scene_index].nodes or []
    else:  # no scene: every node no other node names as a child
        children = {c for node in gltf.nodes for c in (node.children or [])}
        roots = [i for i in range(len(gltf.nodes)) if i not in children]
    stack = [(i, np.eye(4)) for i in roots]
    seen: set[int] = set()
    while stack:
        index, parent = stack.pop()
        if index in seen or index >= len(gltf.nodes):
            continue
        seen.add(index)
        node = gltf.nodes[index]
        world = parent @ _node_matrix(node)
        if node.mesh is not None and node.mesh < len(gltf.meshes):
            for primitive in gltf.meshes[node.mesh].primitives:
                part = _primitive(gltf, buffers, primitive, world, skipped)
                if part is not None:
                    parts.append(part)
        stack.extend((child, world) for child in (node.children or []))
    if skipped:
        warnings.warn(MeshWarning(f"{label}: left out {len(skipped)} primitives ({skipped[0]})"),
                      stacklevel=3)
    return parts


def _buffer_bytes(gltf, index: int, path: Path, label: str) -> bytes:
    buffer = gltf.buffers[index]
    uri = buffer.uri
    if uri is None:  # the GLB's binary chunk
        blob = gltf.binary_blob()
        if blob is None:
            raise ValueError(f"{label}: buffer {index} has no data")
        return bytes(blob)
    if uri.startswith("data:"):
        try:
            return base64.b64decode(uri.split(",", 1)[1])
        except (IndexError, ValueError):
            raise ValueError(f"{label}: buffer {index} has a malformed data URI") from None
    file = (path.parent / uri).resolve()
    if not file.is_file():
        raise ValueError(f"{label}: buffer file {uri!r} does not exist beside it")
    return file.read_bytes()


def _node_matrix(node) -> np.ndarray:
    if node.matrix is not None and len(node.matrix) == 16:
        return np.asarray(node.matrix, dtype=np.float64).reshape(4, 4).T  # column-major
    out = np.eye(4)
    scale = np.asarray(node.scale if node.scale is not None else [1, 1, 1], dtype=np.float64)
    x, y, z, w = (node.rotation if node.rotation is not None else [0, 0, 0, 1])
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    out[:3, :3] = rotation * scale[None, :]
    out[:3, 3] = node.translation if node.translation is not None else [0, 0, 0]
    return out


def _accessor(gltf, buffers: list[bytes], index: int) -> np.ndarray:
    accessor = gltf.accessors[index]
    if accessor.sparse is not None:
        raise _Unsupported("sparse accessors")
    if accessor.componentType not in _COMPONENTS or accessor.type not in _WIDTH:
        raise _Unsupported(f"accessor type {accessor.type}/{accessor.componentType}")
    dtype = np.dtype(_COMPONENTS[accessor.componentType]).newbyteorder("<")
    width = _WIDTH[accessor.type]
    count = accessor.count
    if accessor.bufferView is None:
        return np.zeros((count, width))
    view = gltf.bufferViews[accessor.bufferView]
    data = buffers[view.buffer]
    start = (view.byteOffset or 0) + (accessor.byteOffset or 0)
    element = dtype.itemsize * width
    stride = view.byteStride or element
    end = start + stride * (count - 1) + element if count else start
    if end > len(data) or end > (view.byteOffset or 0) + view.byteLength:
        raise ValueError("an accessor reads past the end of its buffer")
    raw = np.frombuffer(data, dtype=np.uint8, count=end - start, offset=start)
    if stride == element:
        values = raw.view(dtype).reshape(count, width)
    else:
        rows = np.lib.stride_tricks.as_strided(raw, shape=(count, element), strides=(stride, 1))
        values = np.ascontiguousarray(rows).view(dtype).reshape(count, width)
    values = values.astype(np.float64)
    if accessor.normalized and dtype.kind in "iu":
        limit = float(np.iinfo(dtype).max)
        values = np.maximum(values / limit, -1.0)
    return values


class _Unsupported(Exception):
    pass


def _primitive(gltf, buffers, primitive, world: np.ndarray, skipped: list[str]) -> dict | None:
    mode = 4 if primitive.mode is None else primitive.mode
    if mode != 4:
        skipped.append(f"mode {mode} is not a triangle list")
        return None
    if primitive.extensions and "KHR_draco_mesh_compression" in primitive.extensions:
        skipped.append("Draco-compressed")
        return None
    attributes = primitive.attributes
    if attributes.POSITION is None:
        skipped.append("no POSITION")
        return None
    try:
        positions = _accessor(gltf, buffers, attributes.POSITION)
        normals = None if attributes.NORMAL is None else _accessor(gltf, buffers,
                                                                   attributes.NORMAL)
        uvs = None if attributes.TEXCOORD_0 is None else _accessor(gltf, buffers,
                                                                  attributes.TEXCOORD_0)
        tangents = None if attributes.TANGENT is None else _accessor(gltf, buffers,
                                                                    attributes.TANGENT)
        if primitive.indices is None:
            faces = np.arange(positions.shape[0] - positions.shape[0] % 3)
        else:
            faces = _accessor(gltf, buffers, primitive.indices)[:, 0]
        faces = faces.astype(np.int64)
    except _Unsupported as reason:
        skipped.append(str(reason))
        return None
    if faces.shape[0] % 3:
        raise ValueError("a triangle list's index count is not a multiple of 3")
    faces = faces.reshape(-1, 3)
    linear = world[:3, :3]
    positions = positions[:, :3] @ linear.T + world[:3, 3]
    mirrored = np.linalg.det(linear) < 0.0
    if mirrored:  # a mirroring transform turns the faces inside out
        faces = faces[:, ::-1]
    if normals is not None:
        normals = normals[:, :3] @ np.linalg.inv(linear)
    if tangents is not None:
        xyz = tangents[:, :3] @ linear.T
        sign = -tangents[:, 3:4] if mirrored else tangents[:, 3:4]  # N × T flips with it
        tangents = np.concatenate([xyz, sign], axis=-1)
    if uvs is not None:
        uvs = np.stack([uvs[:, 0], 1.0 - uvs[:, 1]], axis=-1)  # glTF's origin is the top left
    return {"positions": positions, "faces": faces, "uvs": uvs, "normals": normals,
            "tangents": tangents}
