"""TextureMap descriptions: conservative quantisation and the GL upload of every encoding."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reliefkit.materials.maps import TextureMap, codes, quantize


@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=50),
       st.sampled_from(["unorm8", "unorm16"]))
def test_rounding_keeps_the_bound(values, encoding):
    x = np.array(values)
    up = quantize(x, encoding, "up")
    down = quantize(x, encoding, "down")
    top = 255 if encoding == "unorm8" else 65535
    assert np.all(up.astype(np.float64) >= x)
    assert np.all(down.astype(np.float64) <= x)
    # each within a code of the value, and a code more only where float32 could not hold the
    # nearer code's value on the right side of it (within float32's rounding of the value)
    slack = 4.0 * np.finfo(np.float32).eps
    assert np.all(up.astype(np.float64) - x <= 1.0 / top + slack)
    assert np.all(x - down.astype(np.float64) <= 1.0 / top + slack)
    # every stored value is one texel code: the upload is exact
    for q in (up, down, quantize(x, encoding)):
        assert np.allclose(codes(q, encoding) / top, q, atol=1e-7, rtol=0)


def test_a_code_float32_cannot_hold_on_the_right_side_goes_one_further():
    # 32033/65535 in float32 falls below this value, 3e-4 of a code under that code
    x = 0.4887922440155291
    up = quantize(x, "unorm16", "up")
    assert float(up) >= x and round(float(up) * 65535) == 32034
    assert round(float(quantize(x, "unorm16", "down")) * 65535) == 32032
    assert round(float(quantize([x], "unorm16", "up")[0]) * 65535) == 32034


def test_bad_encoding_and_shape():
    with pytest.raises(ValueError, match="encoding"):
        quantize([0.5], "unorm12")
    with pytest.raises(ValueError, match="channels"):
        TextureMap("rk_x", (np.zeros((4, 4, 2), np.float32),), "unorm8", ("a",), "a = R")


def test_gl_upload_reads_back_the_quantised_levels():
    from reliefkit.render import gl_context

    rng = np.random.default_rng(3)
    level0 = quantize(rng.random((8, 8, 2)), "unorm16", "down")
    level1 = quantize(rng.random((4, 4, 2)), "unorm16", "down")
    spec = TextureMap("rk_x", (level0, level1), "unorm16", ("a", "b"), "a = R, b = G",
                      mipmaps="levels", filtering="nearest")
    texture = gl_context.map_texture(spec)
    try:
        for k, level in enumerate((level0, level1)):
            raw = np.frombuffer(texture.read(level=k), dtype=np.uint16).reshape(level.shape)
            assert np.array_equal(raw, codes(level, "unorm16"))
    finally:
        texture.release()
    assert spec.nbytes == 2 * (level0.size + level1.size)
    assert "16-bit unorm" in spec.describe()


def test_a_packed_upload_is_two_16_bit_channels_of_one_level_read_unfiltered():
    level = np.zeros((4, 4, 2), dtype=np.float32)
    packed = TextureMap("m", (level,), "unorm16", ("a", "b"), "d", filtering="nearest",
                        upload="packed")
    assert "R32UI" in packed.describe() and packed.nbytes == 4 * 4 * 4
    for bad in ({"filtering": "linear"}, {"encoding": "unorm8"}, {"mipmaps": "auto"}):
        kwargs = {"filtering": "nearest", "upload": "packed", **bad}
        encoding = kwargs.pop("encoding", "unorm16")
        with pytest.raises(ValueError, match="packed upload"):
            TextureMap("m", (level,), encoding, ("a", "b"), "d", **kwargs)
