"""Meshes: loading OBJ and glTF, tangents, curvature, ray intersection, and bad meshes."""

import warnings

import numpy as np
import pytest
from mesh_cases import cylinder_mesh, quad, sphere_mesh, write_gltf, write_obj

from reliefkit.scene import (
    Camera,
    Mesh,
    MeshWarning,
    Scene,
    Sphere,
    generate_rays,
    load_mesh,
    make_scene,
    mesh_arrays,
)
from reliefkit.scene import mesh as mesh_module
from reliefkit.scene.tangents import mikktspace_tangents, vertex_normals


def quiet_mesh(*args, **kwargs) -> Mesh:
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)
        return Mesh.from_arrays(*args, **kwargs)


def test_flat_quad_has_the_plane_frame_and_no_curvature():
    mesh = quiet_mesh(*quad())
    np.testing.assert_allclose(mesh.tangents, np.tile([1.0, 0, 0, 1.0], (4, 1)))
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (4, 1)))
    np.testing.assert_allclose(mesh.curvature, 0.0, atol=1e-12)
    np.testing.assert_allclose(mesh.scale, 2.0)  # 2 world units per texture unit
    assert not mesh.curved


def test_mirrored_uvs_flip_the_handedness():
    positions, faces, uvs = quad()
    mirrored = uvs.copy()
    mirrored[:, 0] = 1.0 - mirrored[:, 0]
    mesh = quiet_mesh(positions, faces, mirrored)
    np.testing.assert_allclose(mesh.tangents[:, :3], np.tile([-1.0, 0, 0], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(mesh.tangents[:, 3], -1.0)
    # B = w·N × T points along +v either way
    bitangent = mesh.tangents[:, 3:] * np.cross(mesh.normals, mesh.tangents[:, :3])
    np.testing.assert_allclose(bitangent, np.tile([0, 1.0, 0], (4, 1)), atol=1e-12)


def test_a_vertex_shared_by_both_orientations_is_split():
    # a strip of two quads whose uvs mirror at the shared edge (as at a mirrored uv seam)
    positions = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0.0]])
    faces = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    uvs = np.array([[0, 0], [1, 0], [0, 0], [0, 1], [1, 1], [0, 1.0]])
    normals = np.tile([0, 0, 1.0], (6, 1))
    tangents, new_faces, source = mikktspace_tangents(positions, normals, uvs, faces)
    assert source.shape[0] == 8  # vertices 1 and 4 are split in two
    for face, original in zip(new_faces, faces, strict=True):
        assert np.array_equal(source[face], original)
    left, right = tangents[new_faces[0]], tangents[new_faces[2]]
    np.testing.assert_allclose(left, np.tile([1.0, 0, 0, 1], (3, 1)), atol=1e-12)
    np.testing.assert_allclose(right, np.tile([-1.0, 0, 0, -1], (3, 1)), atol=1e-12)


def test_generated_tangents_approach_the_analytic_ones_on_a_cylinder():
    positions, faces, uvs, analytic = cylinder_mesh(around=128)
    mesh = quiet_mesh(positions, faces, uvs)
    # the seam's two columns are separate vertices (their uvs differ), each with the triangles
    # of one side only, as in MikkTSpace: compare the others
    seam = (uvs[:, 0] < 1e-9) | (uvs[:, 0] > 1 - 1e-9)
    np.testing.assert_allclose(mesh.tangents[~seam, :3], analytic[~seam], atol=2e-4)
    np.testing.assert_allclose(mesh.tangents[:, 3], 1.0)
    # curvature: −1/R around (along T), 0 along the axis, away from the open rims
    rim = np.abs(positions[:, 1]) > 0.49
    np.testing.assert_allclose(mesh.curvature[~rim, 0], -2.0, rtol=2e-3)
    np.testing.assert_allclose(mesh.curvature[~rim, 1:], 0.0, atol=1e-3)


def test_sphere_curvature_and_scale_match_the_analytic_sphere():
    positions, faces, uvs = sphere_mesh(lon=192, lat=96)
    mesh = quiet_mesh(positions, faces, uvs)
    latitude = np.arcsin(np.clip(mesh.positions[:, 1] / 0.5, -1, 1))
    seam = np.abs(np.abs(np.arctan2(mesh.positions[:, 0], mesh.positions[:, 2])) - np.pi) < 1e-6
    inner = (np.abs(latitude) < np.radians(70)) & ~seam  # a seam vertex sees one side only
    np.testing.assert_allclose(mesh.curvature[inner][:, [0, 2]], -2.0, rtol=5e-3)
    np.testing.assert_allclose(mesh.curvature[inner][:, 1], 0.0, atol=5e-3)
    expected = 2 * np.pi * 0.5 / 4.0 * np.cos(latitude)
    np.testing.assert_allclose(mesh.scale[inner], expected[inner], rtol=5e-3)


def test_mesh_rays_match_the_analytic_sphere():
    positions, faces, uvs = sphere_mesh(lon=256, lat=128)
    mesh = quiet_mesh(positions, faces, uvs)
    camera = make_scene(30, 20, width=40, height=40, surface="sphere").camera
    analytic = generate_rays(Scene(camera, surface=Sphere(radius=0.5, tiling=4.0, cap=80.0)))
    meshed = generate_rays(Scene(camera, surface=mesh))
    common, ia, im = np.intersect1d(analytic.pixel, meshed.pixel, return_indices=True)
    assert common.size >= 0.98 * analytic.count
    # a chord's distance from the sphere, not a difference of conventions
    np.testing.assert_allclose(meshed.uv[im], analytic.uv[ia], atol=3e-3)
    np.testing.assert_allclose(meshed.frame[im], analytic.frame[ia], atol=2e-2)
    np.testing.assert_allclose(meshed.bend()[im], analytic.bend()[ia], atol=2e-2)


def test_obj_file_round_trip(tmp_path):
    positions, faces, uvs, _ = cylinder_mesh(around=32, along=4)
    normals = positions * [2.0, 0.0, 2.0]
    path = write_obj(tmp_path / "tube.obj", positions, faces, uvs, normals)
    mesh = load_mesh(path)
    np.testing.assert_allclose(mesh.positions, positions, atol=1e-12)
    np.testing.assert_allclose(mesh.uvs, uvs, atol=1e-12)
    np.testing.assert_allclose(mesh.normals, normals, atol=1e-12)  # the file's normals kept


def test_gltf_tangents_come_from_the_file(tmp_path):
    positions, faces, uvs = quad()
    # a tangent frame rotated in the plane: not what would be generated, so it must be read
    angle = 0.3
    tangents = np.tile([np.cos(angle), np.sin(angle), 0.0, -1.0], (4, 1))
    path = write_gltf(tmp_path / "quad.gltf", positions, faces, uvs,
                      normals=np.tile([0, 0, 1.0], (4, 1)), tangents=tangents)
    mesh = load_mesh(path)
    np.testing.assert_allclose(mesh.uvs, uvs, atol=1e-7)  # glTF's v flipped back
    np.testing.assert_allclose(mesh.tangents, tangents, atol=1e-7)
    # without TANGENT they are generated: +u is +x, and B = N × T is +v
    generated = load_mesh(write_gltf(tmp_path / "plain.glb".replace(".glb", ".gltf"),
                                     positions, faces, uvs))
    np.testing.assert_allclose(generated.tangents, np.tile([1.0, 0, 0, 1], (4, 1)), atol=1e-7)


def test_gltf_node_transform_is_applied(tmp_path):
    positions, faces, uvs = quad()
    mirror = np.diag([-2.0, 1.0, 1.0, 1.0])
    mirror[:3, 3] = [0.5, 0.0, 1.0]
    path = write_gltf(tmp_path / "moved.gltf", positions, faces, uvs,
                      normals=np.tile([0, 0, 1.0], (4, 1)),
                      tangents=np.tile([1.0, 0, 0, 1.0], (4, 1)), matrix=mirror)
    mesh = load_mesh(path)
    np.testing.assert_allclose(mesh.positions, positions * [-2, 1, 1] + [0.5, 0, 1], atol=1e-6)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (4, 1)), atol=1e-7)
    # the mirror flips x and the handedness; the frame still has B along +v
    np.testing.assert_allclose(mesh.tangents, np.tile([-1.0, 0, 0, -1], (4, 1)), atol=1e-7)
    corners = mesh.positions[mesh.faces]
    face_normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert np.all(face_normal[:, 2] > 0)  # the winding was turned back to face +z


def test_mesh_arrays_for_a_gpu_program():
    positions, faces, uvs = sphere_mesh(lon=16, lat=8)
    mesh = quiet_mesh(positions, faces, uvs)
    arrays = mesh_arrays(mesh)
    assert arrays.positions.dtype == np.float32 and arrays.indices.dtype == np.uint32
    assert arrays.indices.shape == (mesh.faces.size,)
    assert arrays.tangents.shape == (mesh.positions.shape[0], 4)
    assert arrays.curvature.shape == (mesh.positions.shape[0], 3)
    np.testing.assert_allclose(np.linalg.norm(arrays.normals, axis=-1), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.sum(arrays.normals * arrays.tangents[:, :3], axis=-1), 0.0,
                               atol=1e-6)
    with pytest.raises(ValueError):
        mesh_arrays("not a mesh")


# ---------------------------------------------------------------- bad meshes


def test_no_uvs_is_one_clear_error(tmp_path):
    positions, faces, _ = quad()
    with pytest.raises(ValueError, match="no texture coordinates"):
        load_mesh(write_obj(tmp_path / "bare.obj", positions, faces))
    with pytest.raises(ValueError, match="no texture coordinates"):
        load_mesh(write_gltf(tmp_path / "bare.gltf", positions, faces))


def test_degenerate_and_non_finite_triangles_are_dropped_with_a_warning():
    positions, faces, uvs = sphere_mesh(lon=24, lat=12)
    positions = np.concatenate([positions, [[np.nan, 0, 0]]])
    uvs = np.concatenate([uvs, [[0.0, 0.0]]])
    bad = np.array([[0, 0, 1], [0, 1, positions.shape[0] - 1], [0, 1, 2]])  # repeated, NaN, line
    positions[2] = positions[0] + 0.5 * (positions[1] - positions[0])
    with pytest.warns(MeshWarning, match="dropped 3 of"):
        mesh = Mesh.from_arrays(positions, np.concatenate([faces, bad]), uvs)
    assert mesh.faces.shape[0] <= faces.shape[0]
    assert np.all(np.isfinite(mesh.positions))
    # the rest renders as before
    scene = make_scene(30, 20, width=24, height=24, surface=mesh)
    assert generate_rays(scene).count > 100


def test_non_manifold_mesh_warns_and_is_drawn():
    positions, faces, uvs = quad()
    positions = np.concatenate([positions, [[0.0, 0.0, 1.0]]])
    uvs = np.concatenate([uvs, [[0.2, 0.7]]])
    fin = np.array([[0, 2, 4]])  # a third triangle on the diagonal edge 0–2
    with pytest.warns(MeshWarning, match="not manifold"):
        mesh = Mesh.from_arrays(positions, np.concatenate([faces, fin]), uvs)
    scene = Scene(Camera(position=(0.1, 0.2, 3.0), width=16, height=16), surface=mesh)
    assert generate_rays(scene).count > 50


def test_collinear_uvs_warn_and_keep_a_whole_frame():
    positions, faces, uvs = quad()
    uvs = uvs.copy()
    uvs[3] = [0.5, 0.5]  # the second triangle's uvs are collinear
    with pytest.warns(MeshWarning, match="no texture extent"):
        mesh = Mesh.from_arrays(positions, faces, uvs)
    np.testing.assert_allclose(np.linalg.norm(mesh.tangents[:, :3], axis=-1), 1.0)


def test_too_many_triangles_is_an_error(monkeypatch):
    monkeypatch.setattr(mesh_module, "MAX_TRIANGLES", 10)
    positions, faces, uvs = sphere_mesh(lon=8, lat=4)
    with pytest.raises(ValueError, match="over the limit"):
        Mesh.from_arrays(positions, faces, uvs)


@pytest.mark.parametrize("text", ["v 0 0 0\nv 1 0 0\nf 1 2 9\n", "garbage\n"])
def test_broken_obj_files_are_errors(tmp_path, text):
    path = tmp_path / "broken.obj"
    path.write_text(text)
    with pytest.raises(ValueError):
        load_mesh(path)


def test_broken_gltf_and_missing_files_are_errors(tmp_path):
    path = tmp_path / "broken.gltf"
    path.write_text("{not json")
    with pytest.raises(ValueError, match="cannot read"):
        load_mesh(path)
    with pytest.raises(ValueError, match="does not exist"):
        load_mesh(tmp_path / "missing.glb")
    with pytest.raises(ValueError, match="must be one of"):
        load_mesh(tmp_path / "model.fbx")


def test_bad_arrays_are_errors():
    positions, faces, uvs = quad()
    with pytest.raises(ValueError, match="does not exist"):
        Mesh.from_arrays(positions, faces + 10, uvs)
    with pytest.raises(ValueError, match="shape"):
        Mesh.from_arrays(positions[:, :2], faces, uvs)
    with pytest.raises(ValueError, match="no triangles"):
        Mesh.from_arrays(positions, np.zeros((0, 3), int), uvs)
    with pytest.raises(ValueError, match="no usable triangle"):
        Mesh.from_arrays(positions, [[0, 0, 1]], uvs)


def test_angle_weighted_normals_of_a_cube_corner_are_the_diagonal():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2]])  # three faces meeting at the origin
    normal = vertex_normals(positions, faces)[0]
    np.testing.assert_allclose(normal, -np.ones(3) / np.sqrt(3), atol=1e-12)
