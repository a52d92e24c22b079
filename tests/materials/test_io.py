"""Loading and saving height maps, normal maps, colour images and material folders."""

from __future__ import annotations

import struct
import warnings
import zlib
from pathlib import Path

import imagecodecs
import numpy as np
import pytest
import tifffile
from PIL import Image

from reliefkit.materials import HeightField, Material, normal_map
from reliefkit.materials import io as rio


def _ramp(rows=6, cols=5):
    """Heights rising with v (row index) and a little with u: any flip or transpose shows."""
    i, j = np.mgrid[0:rows, 0:cols]
    return (0.1 + 0.8 * i / (rows - 1) + 0.02 * j).astype(np.float32) / 1.1


@pytest.mark.parametrize(("suffix", "bits", "tolerance"), [
    (".png", 8, 0.5 / 255), (".png", 16, 0.5 / 65535), (".tif", 8, 0.5 / 255),
    (".tiff", 16, 0.5 / 65535), (".tif", 32, 0.0), (".npy", 16, 0.0),
])
def test_height_round_trip(tmp_path, suffix, bits, tolerance):
    heights = _ramp()
    path = tmp_path / f"h{suffix}"
    rio.save_height(path, HeightField(heights), bits=bits)
    loaded = rio.load_height(path)
    assert loaded.shape == heights.shape and loaded.name == "h"
    np.testing.assert_allclose(loaded.heights, heights, atol=tolerance + 1e-7, rtol=0)
    assert not list(tmp_path.glob(".*"))  # the atomic writer left no temporary file


def test_saved_image_has_the_highest_v_on_its_top_row(tmp_path):
    heights = _ramp()
    rio.save_height(tmp_path / "h.png", heights, bits=8)
    stored = np.asarray(Image.open(tmp_path / "h.png"))
    np.testing.assert_array_equal(stored[0], np.rint(heights[-1] * 255))
    # but a .npy keeps array order
    rio.save_height(tmp_path / "h.npy", heights)
    np.testing.assert_array_equal(np.load(tmp_path / "h.npy"), heights)


def test_top_row_of_a_file_is_the_highest_v(tmp_path):
    image = np.zeros((4, 3), np.uint8)
    image[0] = 255  # the file's top row
    Image.fromarray(image).save(tmp_path / "top.png")
    field = rio.load_height(tmp_path / "top.png", addressing="clamp")
    assert np.all(field.heights[-1] == 1.0) and np.all(field.heights[:-1] == 0.0)
    assert field.sample([0.5, 0.99]) == pytest.approx(1.0)
    assert field.sample([0.5, 0.01]) == pytest.approx(0.0)


def test_depth_flag_converts_depth_maps(tmp_path):
    depth = _ramp()
    np.save(tmp_path / "d.npy", depth)
    np.testing.assert_allclose(rio.load_height(tmp_path / "d.npy", depth=True).heights, 1 - depth,
                               atol=1e-7)


def test_rgb_uses_rec709_luma_and_channels_can_be_picked(tmp_path):
    rgb = np.zeros((2, 3, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 200, 100, 50
    Image.fromarray(rgb).save(tmp_path / "c.png")
    field = rio.load_height(tmp_path / "c.png")
    expected = (0.2126 * 200 + 0.7152 * 100 + 0.0722 * 50) / 255
    np.testing.assert_allclose(field.heights, expected, atol=1e-6)
    np.testing.assert_allclose(rio.load_height(tmp_path / "c.png", channel="g").heights, 100 / 255,
                               atol=1e-7)
    with pytest.raises(ValueError, match="alpha"):
        rio.load_height(tmp_path / "c.png", channel="a")


def test_rgba_ignores_alpha_unless_asked(tmp_path):
    rgba = np.zeros((3, 2, 4), np.uint8)
    rgba[..., :3] = 51
    rgba[..., 3] = np.array([[0, 255], [128, 64], [255, 0]])
    Image.fromarray(rgba, "RGBA").save(tmp_path / "a.png")
    np.testing.assert_allclose(rio.load_height(tmp_path / "a.png").heights, 0.2, atol=1e-6)
    alpha = rio.load_height(tmp_path / "a.png", channel="a").heights
    np.testing.assert_allclose(alpha, np.flipud(rgba[..., 3]) / 255, atol=1e-7)


def test_palette_sixteen_bit_one_bit_and_grey_alpha_images(tmp_path):
    palette = Image.fromarray(np.array([[0, 1], [2, 1]], np.uint8), "P")
    palette.putpalette([0, 0, 0, 255, 255, 255, 255, 0, 0] + [0] * (3 * 253))
    palette.save(tmp_path / "p.png")
    np.testing.assert_allclose(rio.load_height(tmp_path / "p.png").heights,
                               [[0.2126, 1.0], [0.0, 1.0]], atol=1e-6)
    grey16 = np.array([[0, 65535], [1000, 40000]], np.uint16)
    Image.fromarray(grey16).save(tmp_path / "g16.png")  # Pillow's I;16 grey PNG
    np.testing.assert_allclose(rio.load_height(tmp_path / "g16.png").heights,
                               np.flipud(grey16) / 65535, atol=1e-7)
    rgb16 = np.zeros((2, 2, 3), np.uint16)
    rgb16[...] = 30000
    (tmp_path / "c16.png").write_bytes(imagecodecs.png_encode(rgb16))
    np.testing.assert_allclose(rio.load_height(tmp_path / "c16.png").heights, 30000 / 65535,
                               atol=1e-6)
    Image.fromarray(np.array([[True, False]])).save(tmp_path / "b.png")
    assert rio.load_height(tmp_path / "b.png").heights.tolist() == [[1.0, 0.0]]
    Image.fromarray(np.full((2, 2, 2), 102, np.uint8), "LA").save(tmp_path / "la.png")
    np.testing.assert_allclose(rio.load_height(tmp_path / "la.png").heights, 0.4, atol=1e-7)
    Image.fromarray(np.full((2, 2), 51, np.uint8)).save(tmp_path / "g.jpg", quality=100)
    np.testing.assert_allclose(rio.load_height(tmp_path / "g.jpg").heights, 0.2, atol=2 / 255)


def test_float_tiff_and_normalisation(tmp_path):
    values = np.array([[-2.0, 0.0], [2.0, 6.0]], np.float32)
    tifffile.imwrite(tmp_path / "f.tif", values)
    with pytest.raises(ValueError, match=r"outside \[0, 1\]"):
        rio.load_height(tmp_path / "f.tif", normalize="none")
    from reliefkit._notes import Note

    with pytest.warns(Note, match=r"heights lie in \[-2, 6\], outside \[0, 1\]: min–max"):
        assert np.array_equal(rio.load_height(tmp_path / "f.tif").heights,
                              rio.load_height(tmp_path / "f.tif", normalize="minmax").heights)
    minmax = rio.load_height(tmp_path / "f.tif", normalize="minmax").heights
    np.testing.assert_allclose(minmax, np.flipud([[0.0, 0.25], [0.5, 1.0]]))
    pct = rio.load_height(tmp_path / "f.tif", normalize="percentile").heights
    assert pct.min() == 0.0 and pct.max() == 1.0 and 0 < pct[1, 1] < 0.25
    np.save(tmp_path / "c.npy", np.full((2, 2), 7.0))
    assert rio.load_height(tmp_path / "c.npy", normalize="minmax").heights.max() == 0.0
    with pytest.raises(ValueError, match="normalize"):
        rio.load_height(tmp_path / "f.tif", normalize="zscore")


def test_one_texel_image_loads(tmp_path):
    Image.fromarray(np.array([[77]], np.uint8)).save(tmp_path / "one.png")
    field = rio.load_height(tmp_path / "one.png")
    assert field.shape == (1, 1) and field.heights[0, 0] == pytest.approx(77 / 255)


def _png_with_size(cols, rows):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + \
            struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    header = struct.pack(">IIBBBBB", cols, rows, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b""))
            + chunk(b"IEND", b""))


def test_clear_errors_for_bad_files(tmp_path):
    (tmp_path / "notes.png").write_text("these are not pixels\n" * 4)
    with pytest.raises(ValueError, match="not an image"):
        rio.load_height(tmp_path / "notes.png")
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(ValueError, match="empty"):
        rio.load_height(tmp_path / "empty.png")
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (64, 64), np.uint8)).save(
        tmp_path / "full.png")
    data = (tmp_path / "full.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated"):
        rio.load_height(tmp_path / "cut.png")
    (tmp_path / "zero.png").write_bytes(_png_with_size(0, 0))
    with pytest.raises(ValueError, match=r"empty \(0x0\)"):
        rio.load_height(tmp_path / "zero.png")
    np.save(tmp_path / "zero.npy", np.zeros((0, 0)))
    with pytest.raises(ValueError, match="empty"):
        rio.load_height(tmp_path / "zero.npy")
    np.save(tmp_path / "nan.npy", np.array([[0.5, np.nan]]))
    with pytest.raises(ValueError, match="NaN"):
        rio.load_height(tmp_path / "nan.npy")
    (tmp_path / "huge.png").write_bytes(_png_with_size(rio.MAX_SIDE + 1, 1))
    with pytest.raises(ValueError, match="larger than the limit"):
        rio.load_height(tmp_path / "huge.png")
    with pytest.raises(FileNotFoundError):
        rio.load_height(tmp_path / "missing.png")
    np.save(tmp_path / "i.npy", np.array([[-3, 4]]))
    with pytest.raises(ValueError, match=r"outside \[0, 1\]"):
        rio.load_height(tmp_path / "i.npy", normalize="none")
    np.save(tmp_path / "c.npy", np.array([[1 + 2j]]))
    with pytest.raises(ValueError, match="complex"):
        rio.load_height(tmp_path / "c.npy")
    with pytest.raises(ValueError, match="cannot write"):
        rio.save_height(tmp_path / "h.jpg", _ramp())
    with pytest.raises(ValueError, match="bits"):
        rio.save_height(tmp_path / "h.png", _ramp(), bits=32)
    assert not (tmp_path / "h.png").exists()


@pytest.mark.parametrize("bits", [8, 16])
@pytest.mark.parametrize("convention", ["opengl", "directx"])
def test_normal_map_files_round_trip(tmp_path, bits, convention):
    normals = normal_map(HeightField(np.random.default_rng(4).random((8, 6))), 0.1)
    path = tmp_path / "n.png"
    rio.save_normal_map(path, normals, bits=bits, convention=convention)
    stored = imagecodecs.png_decode(path.read_bytes())
    assert stored.dtype == (np.uint8 if bits == 8 else np.uint16) and stored.shape == (8, 6, 3)
    top = 2**bits - 1
    green = np.flipud(stored[..., 1]) / top * 2 - 1
    sign = 1 if convention == "opengl" else -1
    np.testing.assert_allclose(green, sign * normals[..., 1], atol=1.5 / top * 2)
    back = rio.load_normal_map(path, convention=convention)
    np.testing.assert_allclose(back, normals, atol=3.0 / top)


def test_srgb_colour_images_round_trip_and_decode(tmp_path):
    Image.fromarray(np.full((1, 2, 3), 128, np.uint8)).save(tmp_path / "grey.png")
    np.testing.assert_allclose(rio.load_image_rgb(tmp_path / "grey.png"), 0.2158605, atol=1e-6)
    linear = np.random.default_rng(5).random((5, 4, 3)).astype(np.float32)
    for bits, tolerance in ((8, 0.006), (16, 3e-5)):
        rio.save_image(tmp_path / f"c{bits}.png", linear, bits=bits)
        np.testing.assert_allclose(rio.load_image_rgb(tmp_path / f"c{bits}.png"), linear,
                                   atol=tolerance)
    rio.save_image(tmp_path / "screen.png", linear, flip_rows=False)
    np.testing.assert_allclose(rio.load_image_rgb(tmp_path / "screen.png", flip_rows=False),
                               linear, atol=0.006)
    np.testing.assert_allclose(rio.linear_to_srgb(rio.srgb_to_linear([0.0, 0.02, 0.5, 1.0])),
                               [0.0, 0.02, 0.5, 1.0], atol=1e-12)


def test_load_material_by_name_file_and_folder(tmp_path):
    assert rio.load_material("sine").name == "sine"
    assert rio.load_material("sine", scale=0.09).default_scale == 0.09
    with pytest.raises(ValueError, match=r"bricks.*gravel"):
        rio.load_material("marble")

    rio.save_height(tmp_path / "rock.png", _ramp(), bits=16)
    single = rio.load_material(tmp_path / "rock.png", scale=0.07)
    assert isinstance(single, Material) and single.normal is None
    assert single.default_scale == 0.07 and single.albedo.shape == (6, 5, 3)

    folder = tmp_path / "Stone"
    folder.mkdir()
    rio.save_height(folder / "Stone_Depth.PNG", 1 - _ramp(), bits=16)
    colour = np.zeros((4, 4, 3), np.float32)
    colour[..., 0] = 0.5
    rio.save_image(folder / "stone_BaseColor.png", colour)
    normals = normal_map(HeightField(_ramp()), 0.2)
    rio.save_normal_map(folder / "stone_normal_dx.png", normals, bits=16, convention="directx")
    (folder / "readme.txt").write_text("not a map")
    m = rio.load_material(folder)
    assert m.name == "Stone"
    np.testing.assert_allclose(m.height.heights, _ramp(), atol=1e-4)  # depth converted by name
    np.testing.assert_allclose(m.albedo[..., 0], 0.5, atol=0.004)
    np.testing.assert_allclose(m.normal_map(0.01), normals, atol=1e-3)  # loaded, not baked

    empty = tmp_path / "nothing"
    empty.mkdir()
    (empty / "x_albedo.png").write_bytes((tmp_path / "rock.png").read_bytes())
    with pytest.raises(ValueError, match="no height map"):
        rio.load_material(empty)


def test_material_folder_patterns():
    roles = {name: rio._classify(Path(name)) for name in (
        "a_height.png", "A_DISP_4K.tif", "a_displacement.exr", "a_depth.png", "a_albedo.jpg",
        "a_basecolor.png", "a_color.png", "a_diffuse.png", "a_normal.png", "a_normal_gl.png",
        "a_Normal_DX.png", "height.png", "a_roughness.png", "rock_disp16.png",
        "Rock-NormalDX_2K.png", "rock_normal_opengl.tif", "rock_Color_2K.jpg", "a_displacement.png",
        "notes.txt")}
    assert roles == {
        "a_height.png": "height", "A_DISP_4K.tif": "height", "a_displacement.exr": None,
        "a_depth.png": "depth", "a_albedo.jpg": "albedo", "a_basecolor.png": "albedo",
        "a_color.png": "albedo", "a_diffuse.png": "albedo", "a_normal.png": "normal_gl",
        "a_normal_gl.png": "normal_gl", "a_Normal_DX.png": "normal_dx", "height.png": "height",
        "a_roughness.png": None, "rock_disp16.png": "height", "Rock-NormalDX_2K.png": "normal_dx",
        "rock_normal_opengl.tif": "normal_gl", "rock_Color_2K.jpg": "albedo",
        "a_displacement.png": "height", "notes.txt": None,
    }


def test_tiff_errors_and_colour_tiffs(tmp_path):
    tifffile.imwrite(tmp_path / "rgb16.tif", np.full((3, 4, 3), 65535, np.uint16))
    assert rio.load_height(tmp_path / "rgb16.tif").heights.min() == pytest.approx(1.0)
    tifffile.imwrite(tmp_path / "planar.tif", np.zeros((3, 5, 6), np.uint8), photometric="rgb",
                     planarconfig="separate")
    assert rio.load_height(tmp_path / "planar.tif").shape == (5, 6)
    data = (tmp_path / "rgb16.tif").read_bytes()
    (tmp_path / "cut.tif").write_bytes(data[:12])
    with pytest.raises(ValueError, match="TIFF"):
        rio.load_height(tmp_path / "cut.tif")
    tifffile.imwrite(tmp_path / "nan.tif", np.array([[np.nan, 0.5]], np.float32))
    with pytest.raises(ValueError, match="NaN"):
        rio.load_height(tmp_path / "nan.tif")


RANGE_CASES = {
    # name: (array written, the heights it must give, whether a note says it was rescaled)
    "float.npy": (np.array([[-3.0, 2.0], [7.0, 0.0]]), [[0.0, 0.5], [1.0, 0.3]], True),
    "float.tif": (np.array([[-3.0, 2.0], [7.0, 0.0]], np.float32), [[1.0, 0.3], [0.0, 0.5]],
                  True),
    "unit.npy": (np.array([[0.25, 1.0], [0.0, 0.5]]), [[0.25, 1.0], [0.0, 0.5]], False),
    "signed.npy": (np.array([[-10, 0], [30, 10]], np.int16), [[0.0, 0.25], [1.0, 0.5]], True),
    "grey8.png": (np.array([[0, 255], [51, 102]], np.uint8), [[0.2, 0.4], [0.0, 1.0]], False),
    "grey16.tif": (np.array([[0, 65535], [13107, 0]], np.uint16), [[0.2, 0.0], [0.0, 1.0]],
                   False),
    "small8.png": (np.array([[100, 110], [105, 100]], np.uint8),
                   [[105 / 255, 100 / 255], [100 / 255, 110 / 255]], False),
}


@pytest.mark.parametrize("name", sorted(RANGE_CASES))
def test_one_rule_for_values_outside_the_unit_range(tmp_path, name):
    """Unsigned integers use their full range (never stretched); floats and signed integers
    are used as they are inside [0, 1] and min–max normalised, with a note, outside it."""
    from reliefkit._notes import Note

    array, expected, rescaled = RANGE_CASES[name]
    path = tmp_path / name
    if name.endswith(".npy"):
        np.save(path, array)
    elif name.endswith(".tif"):
        tifffile.imwrite(path, array)
    else:
        Image.fromarray(array).save(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        material = rio.load_material(path)
    notes = [w for w in caught if issubclass(w.category, Note)]
    assert len(notes) == int(rescaled)
    if rescaled:
        low, high = float(array.min()), float(array.max())
        assert f"lie in [{low:g}, {high:g}], outside [0, 1]: min–max normalised" in str(
            notes[0].message)
    np.testing.assert_allclose(material.height.heights, expected, atol=1e-6)


def test_colour_and_normal_maps_follow_the_rule(tmp_path):
    from reliefkit._notes import Note

    hdr = np.zeros((2, 2, 3), np.float32)
    hdr[0, 0] = 4.0
    np.save(tmp_path / "hdr.npy", hdr)
    with pytest.warns(Note, match="linear colours lie in"):
        albedo = rio.load_image_rgb(tmp_path / "hdr.npy")
    assert albedo.max() == 1.0 and albedo[1, 1].tolist() == [0.0, 0.0, 0.0]
    vectors = np.zeros((2, 2, 3), np.float32)
    vectors[..., 0], vectors[..., 2] = -0.6, 0.8  # unit vectors tilted toward −u
    np.save(tmp_path / "n.npy", vectors)
    with pytest.warns(Note, match="the normal vectors themselves"):
        normals = rio.load_normal_map(tmp_path / "n.npy")
    np.testing.assert_allclose(normals, vectors, atol=1e-6)
    encoded = (vectors + 1.0) / 2.0
    np.save(tmp_path / "e.npy", encoded)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the usual encoding needs no note
        np.testing.assert_allclose(rio.load_normal_map(tmp_path / "e.npy"), vectors, atol=1e-6)
