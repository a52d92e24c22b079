"""The bake's image files hold their texels exactly: 8/16-bit PNG and float32 OpenEXR."""

from __future__ import annotations

import imagecodecs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reliefkit.bake import files
from reliefkit.bake.loader import read_texture
from reliefkit.bake.writer import TextureFiles
from reliefkit.materials.maps import TextureMap, codes, quantize

ENCODINGS = ("unorm8", "unorm16", "float32")


def _level(rng, shape, channels, encoding):
    values = rng.random((*shape, channels) if channels > 1 else shape)
    return quantize(values, encoding)


@settings(max_examples=30, deadline=None)
@given(encoding=st.sampled_from(ENCODINGS), channels=st.integers(1, 4),
       rows=st.integers(1, 9), cols=st.integers(1, 9), seed=st.integers(0, 2**16))
def test_every_encoding_and_channel_count_round_trips_bit_exactly(tmp_path_factory, encoding,
                                                                  channels, rows, cols, seed):
    level = _level(np.random.default_rng(seed), (rows, cols), channels, encoding)
    path = tmp_path_factory.mktemp("f") / f"level{files.SUFFIX[encoding]}"
    path.write_bytes(files.encode(level, encoding))
    back = files.decode(path, encoding, channels)
    assert back.dtype == np.float32 and back.shape == level.shape
    assert np.array_equal(back.view(np.uint32), level.view(np.uint32))  # to the bit
    if encoding != "float32":
        assert np.array_equal(codes(back, encoding), codes(level, encoding))


def test_png_codes_and_row_order_are_the_files():
    # row 0 of the array is v = 0: it must be the file's bottom row; 16-bit codes stored as is
    level = np.zeros((3, 2, 3), np.float32)
    level[0, 0] = quantize([1.0, 0.5, 0.0], "unorm16")
    stored = np.asarray(imagecodecs.png_decode(files.encode(level, "unorm16")))
    assert stored.dtype == np.uint16 and stored.shape == (3, 2, 3)
    assert stored[2, 0].tolist() == [65535, 32768, 0]
    assert stored[:2].max() == 0


def test_a_two_channel_map_is_rgb_with_a_zero_blue():
    level = quantize(np.random.default_rng(0).random((4, 5, 2)), "unorm8")
    stored = np.asarray(imagecodecs.png_decode(files.encode(level, "unorm8")))
    assert stored.shape == (4, 5, 3) and stored[..., 2].max() == 0
    assert np.array_equal(stored[::-1, :, :2], codes(level, "unorm8"))


def test_exr_holds_float32_to_the_bit(tmp_path):
    level = np.array([[np.float32(1) / 3, np.nextafter(np.float32(0.5), np.float32(1))],
                      [np.float32(1e-30), np.float32(7.25)]], np.float32)
    path = tmp_path / "x.exr"
    path.write_bytes(files.encode(level, "float32"))
    assert np.array_equal(files.decode(path, "float32", 1), level)


def test_a_damaged_file_is_a_value_error(tmp_path):
    path = tmp_path / "bad.png"
    path.write_bytes(files.encode(np.zeros((4, 4), np.float32), "unorm8")[:40])
    with pytest.raises(ValueError, match="corrupt PNG"):
        files.decode(path, "unorm8", 1)
    path.write_bytes(files.encode(np.zeros((4, 4), np.float32), "unorm8"))
    with pytest.raises(ValueError, match="unorm16 expected"):
        files.decode(path, "unorm16", 1)
    exr = tmp_path / "bad.exr"
    exr.write_bytes(b"v/1\x01" + bytes(40))
    with pytest.raises(ValueError, match="EXR"):
        files.decode(exr, "float32", 1)


@pytest.mark.parametrize("layout, mipmaps, encoding, channels", [
    ("2d", "levels", "unorm16", 1),   # a max-mip chain: explicit levels of halving size
    ("2d", "auto", "unorm8", 2),      # a cone map packed with the heights
    ("array", "none", "float32", 1),  # a pyramid as a texture array
    ("2d", "none", "unorm8", 4),
])
def test_any_texture_map_is_written_and_read_back_as_described(tmp_path, layout, mipmaps,
                                                               encoding, channels):
    rng = np.random.default_rng(3)
    shapes = [(16 >> k, 12 >> k) for k in range(4)] if layout == "2d" else [(8, 6)] * 3
    levels = tuple(_level(rng, shape, channels, encoding) for shape in shapes)
    names = ("height", "cone", "x", "y")[:channels]
    spec = TextureMap("rk_test_map", levels, encoding, names, "v = R", filtering="nearest",
                      mipmaps=mipmaps, wrap=False, rounding="up", layout=layout)
    entry = TextureFiles(tmp_path).texture(spec)
    assert [level["size"] for level in entry["levels"]] == [[w, h] for h, w in shapes]
    back = read_texture(tmp_path, entry)
    assert (back.uniform, back.encoding, back.channels, back.filtering, back.mipmaps,
            back.wrap, back.rounding, back.layout) == (spec.uniform, encoding, names, "nearest",
                                                       mipmaps, False, "up", layout)
    assert len(back.levels) == len(levels)
    for got, want in zip(back.levels, levels, strict=True):
        assert np.array_equal(got, want)


def test_levels_of_equal_content_share_one_file(tmp_path):
    level = quantize(np.random.default_rng(1).random((4, 4)), "unorm8")
    written = TextureFiles(tmp_path)
    one = written.texture(TextureMap("rk_a", (level,), "unorm8", ("h",), "h = R"))
    two = written.texture(TextureMap("rk_a", (level,), "unorm8", ("h",), "h = R"))
    other = written.texture(TextureMap("rk_a", (1 - level,), "unorm8", ("h",), "h = R"))
    assert one["levels"][0]["file"] == two["levels"][0]["file"] == "a.png"
    assert other["levels"][0]["file"] == "a-2.png"
