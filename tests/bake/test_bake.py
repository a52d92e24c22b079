"""``bake`` then ``load``: the files hold exactly the maps in memory, so traces from them match.

The bake and the loader go through each method's TextureMap description only, so these tests
run over every method with a shader and cover a method whose maps change with no edit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import reliefkit as rk
from reliefkit import materials
from reliefkit.bake import SIDECAR, bake, load, shader_methods
from reliefkit.materials.maps import codes, quantize
from reliefkit.materials.normals import encode_normal_map, normal_map
from reliefkit.methods.registry import prepared_data
from reliefkit.render import gl

SCALE = 0.06


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    material = materials.builtin("bricks", size=48)
    out = bake(material, tmp_path_factory.mktemp("bake") / "bricks", scale=SCALE)
    field16 = rk.HeightField(quantize(material.height.heights, "unorm16"), "wrap")
    return material, field16, load(out)


def _same_texels(a: np.ndarray, b: np.ndarray, encoding: str) -> bool:
    if encoding == "float32":
        return a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))
    return np.array_equal(codes(a, encoding), codes(b, encoding))


def _rays(n: int = 400, seed: int = 7):
    rng = np.random.default_rng(seed)
    uv = rng.random((n, 2)).astype(np.float32).astype(np.float64)
    theta = rng.uniform(0.0, np.radians(80.0), n)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    view = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)],
                    axis=-1)
    view = view.astype(np.float32).astype(np.float64)
    return uv, view / np.linalg.norm(view, axis=-1, keepdims=True)


def test_the_folder_holds_every_file_the_sidecar_names(baked):
    _, _, loaded = baked
    sidecar = loaded.sidecar
    assert sidecar["scale"] == SCALE and sidecar["size"] == [48, 48]
    assert loaded.methods() == shader_methods()
    named = {sidecar["height_map"]["file"], sidecar["normal_map"]["file"],
             sidecar["albedo"]["file"], SIDECAR}
    for method in sidecar["methods"].values():
        named |= {level["file"] for texture in method["textures"] for level in texture["levels"]}
    assert named == {path.name for path in loaded.folder.iterdir()}
    for key in ("height", "reference_plane", "v_direction", "texel_centres", "row_order", "wrap",
                "view_vector", "tangent_space", "normal_map"):
        assert sidecar["conventions"][key]


def test_heights_are_the_16_bit_field_to_the_bit(baked):
    material, field16, loaded = baked
    assert np.array_equal(loaded.field.heights, field16.heights)
    assert loaded.field.wrap == field16.wrap
    # the rounding to 16 bits is to the nearest code
    assert np.abs(loaded.field.heights - material.height.heights).max() <= 0.5 / 65535 + 1e-9


def test_the_normal_map_is_the_8_bit_encoding_of_the_baked_normals(baked):
    _, field16, loaded = baked
    from reliefkit.materials.io import read_image

    stored = read_image(loaded.folder / "normal.png")[::-1]
    assert np.array_equal(stored, encode_normal_map(normal_map(field16, SCALE), bits=8))
    assert np.abs(loaded.normals - normal_map(field16, SCALE)).max() < 2.0 / 255


def test_directx_normals_store_green_negated(tmp_path):
    field = rk.HeightField(np.random.default_rng(0).random((8, 8)))
    gl_dir = load(bake(field, tmp_path / "gl", methods=["pom"], scale=0.1))
    dx_dir = load(bake(field, tmp_path / "dx", methods=["pom"], scale=0.1,
                       normal_convention="directx"))
    from reliefkit.materials.io import read_image

    gl_codes = read_image(tmp_path / "gl" / "normal.png").astype(int)
    dx_codes = read_image(tmp_path / "dx" / "normal_dx.png").astype(int)
    assert np.array_equal(dx_codes[..., 1], 255 - gl_codes[..., 1])
    assert np.array_equal(dx_dir.normals, gl_dir.normals)  # read back into reliefkit's convention
    assert dx_dir.sidecar["normal_map"]["convention"] == "directx"


@pytest.mark.parametrize("method", shader_methods())
def test_each_methods_maps_read_back_equal_the_maps_in_memory(baked, method):
    _, field16, loaded = baked
    spec = rk.get(method)
    entries = loaded.sidecar["methods"][method]["textures"]
    if spec.prepare is None:
        assert loaded.maps(method) == () and entries == []
        return
    data, _ = prepared_data(spec, field16, spec.resolve({}))
    in_memory = spec.textures(field16, data)
    from_files = loaded.maps(method)
    assert [m.uniform for m in from_files] == [m.uniform for m in in_memory]
    for want, got, entry in zip(in_memory, from_files, entries, strict=True):
        assert (got.encoding, got.channels, got.filtering, got.mipmaps, got.wrap, got.layout,
                got.rounding) == (want.encoding, want.channels, want.filtering, want.mipmaps,
                                  want.wrap, want.layout, want.rounding)
        assert entry["decode"] == want.decode and len(got.levels) == len(want.levels)
        for a, b in zip(got.levels, want.levels, strict=True):
            assert _same_texels(a, b, want.encoding)
    assert loaded.params(method) == spec.resolve({})


@pytest.mark.parametrize("method", shader_methods())
def test_cpu_traces_from_the_files_equal_the_in_memory_traces(baked, method):
    # The CPU kernels read the method's prepared data, whose texels the maps describe: traced on
    # the loaded field, they read exactly the texels of the files (the test above)
    _, field16, loaded = baked
    uv, view = _rays()
    ours = rk.trace(method, loaded.field, uv, view, scale=SCALE)
    theirs = rk.trace(method, field16, uv, view, scale=SCALE)
    assert np.array_equal(ours.t, theirs.t) and np.array_equal(ours.fetches, theirs.fetches)


@pytest.mark.parametrize("method", shader_methods())
def test_gl_traces_with_the_files_maps_equal_the_in_memory_traces(baked, method):
    _, field16, loaded = baked
    uv, view = _rays()
    ours = gl.trace(method, loaded.field, uv, view, scale=SCALE, maps=loaded.maps(method))
    theirs = gl.trace(method, field16, uv, view, scale=SCALE)
    assert np.array_equal(ours.t, theirs.t)
    assert np.array_equal(ours.fetches, theirs.fetches)
    assert np.array_equal(ours.converged, theirs.converged)


def test_gl_reads_the_uploaded_maps_not_the_fields(baked):
    # the maps= path really is what the shader samples: a wrong cone map changes the trace
    _, _, loaded = baked
    [cone] = loaded.maps("cone")
    narrow = cone.levels[0].copy()
    narrow[..., 1] = quantize(narrow[..., 1] * 0.25, cone.encoding, "down") \
        if cone.encoding != "float32" else narrow[..., 1] * 0.25
    from dataclasses import replace

    uv, view = _rays()
    narrowed = gl.trace("cone", loaded.field, uv, view, scale=SCALE,
                        maps=[replace(cone, levels=(narrow, *cone.levels[1:]))])
    baseline = gl.trace("cone", loaded.field, uv, view, scale=SCALE, maps=[cone])
    assert not np.array_equal(narrowed.t, baseline.t)


def test_parameters_are_recorded_and_validated(tmp_path):
    field = rk.HeightField(np.random.default_rng(2).random((8, 8)))
    out = bake(field, tmp_path / "p", methods=["pom"], scale=0.1,
               params={"pom": {"n_max": 48}}, reference="top")
    sidecar = json.loads((out / SIDECAR).read_text())
    assert sidecar["methods"]["pom"]["params"]["n_max"] == 48
    assert sidecar["methods"]["pom"]["uniforms"]["u_n_max"] == 48
    assert sidecar["methods"]["pom"]["uniforms"]["u_early_exit"] == 1
    assert sidecar["ref_factor"] == 1.0 and sidecar["reference_plane"] == "top"
    assert "albedo" not in sidecar  # a bare height field has no colour to write


def test_the_uniforms_the_map_sets_are_written(tmp_path):
    # iterative_robust's volume ends at the map's floor: a uniform the sidecar carries, the
    # value the GL backend sets from the same map
    from reliefkit.methods.iterative_robust import relief_floor

    field = rk.HeightField(0.3 + 0.6 * np.random.default_rng(4).random((16, 16)))
    out = bake(field, tmp_path / "f", methods=["iterative_robust", "pom"], scale=0.1)
    sidecar = json.loads((out / SIDECAR).read_text())
    floor = sidecar["methods"]["iterative_robust"]["uniforms"]["u_relief_floor"]
    assert floor == relief_floor(field.heights) and 0.29 < floor < field.heights.min()
    assert "u_relief_floor" not in sidecar["methods"]["pom"]["uniforms"]
    assert gl.method_uniforms("iterative_robust", {}, field)["u_relief_floor"] == floor


@pytest.mark.parametrize("kwargs, message", [
    ({"methods": ["nope"]}, "unknown method"),
    ({"methods": []}, "at least one method"),
    ({"scale": -1.0}, "scale must be a positive"),
    ({"scale": float("nan")}, "scale must be a positive"),
    ({"reference": "side"}, "reference must be one of"),
    ({"normal_convention": "up"}, "normal convention"),
    ({"params": {"iterative": {"max_iterations": 4}}}, "not baked"),
    ({"params": {"pom": {"n_max": 0}}}, "n_max"),
])
def test_bad_arguments_are_one_line_value_errors_and_write_nothing(tmp_path, kwargs, message):
    field = rk.HeightField(np.random.default_rng(2).random((8, 8)))
    options = {"methods": ["pom"], "scale": 0.1, **kwargs}
    with pytest.raises(ValueError, match=message) as error:
        bake(field, tmp_path / "out", **options)
    assert "\n" not in str(error.value)
    assert list(tmp_path.iterdir()) == []


def test_an_existing_folder_is_kept_unless_forced(tmp_path):
    field = rk.HeightField(np.random.default_rng(2).random((8, 8)))
    target = tmp_path / "out"
    target.mkdir()
    (target / "mine.txt").write_text("keep")
    with pytest.raises(ValueError, match="not empty"):
        bake(field, target, methods=["pom"], scale=0.1)
    assert [p.name for p in target.iterdir()] == ["mine.txt"]
    bake(field, target, methods=["pom"], scale=0.1, force=True)
    assert (target / SIDECAR).is_file() and not (target / "mine.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary folder left


def test_a_failure_half_way_leaves_nothing(tmp_path, monkeypatch):
    from reliefkit.bake import writer

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(writer.TextureFiles, "texture", broken)
    field = rk.HeightField(np.random.default_rng(2).random((8, 8)))
    with pytest.raises(OSError, match="disk full"):
        bake(field, tmp_path / "out", methods=["pom", "cone"], scale=0.1)
    assert list(tmp_path.iterdir()) == []


def test_progress_is_called_once_per_step(tmp_path):
    from reliefkit.bake import steps

    labels = []
    field = rk.HeightField(np.random.default_rng(2).random((8, 8)))
    bake(field, tmp_path / "out", methods=["pom", "cone"], scale=0.1, progress=labels.append)
    assert len(labels) == steps(["pom", "cone"]) and labels[-2:] == ["pom", "cone"]


def test_load_refuses_what_is_not_a_bake(tmp_path):
    with pytest.raises(ValueError, match="not a baked folder"):
        load(tmp_path)
    (tmp_path / SIDECAR).write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load(tmp_path)
    (tmp_path / SIDECAR).write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="not a reliefkit-bake sidecar"):
        load(tmp_path)
