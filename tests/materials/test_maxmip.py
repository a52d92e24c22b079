"""The max mip against brute-force maxima of the bilinear cells (independent code)."""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

import reliefkit as rk
from reliefkit.materials import maxmip as mm
from reliefkit.materials.maps import UNORM_MAX

SHAPES = [(1, 1), (2, 2), (8, 8), (5, 7), (16, 3), (1, 6), (33, 20), (64, 48)]
SCIPY_MODE = {"wrap": "grid-wrap", "clamp": "nearest"}


def texel(k: np.ndarray, n: int, addressing: str) -> np.ndarray:
    return np.mod(k, n) if addressing == "wrap" else np.clip(k, 0, n - 1)


def random_field(shape, addressing, seed) -> rk.HeightField:
    return rk.HeightField(np.random.default_rng(seed).random(shape), addressing)


def cell_max(heights: np.ndarray, addressing: str, i0: int, i1: int, j0: int, j1: int) -> float:
    """Max of the texels touched by cells i0..i1 × j0..j1 (inclusive), indexed as GL samples."""
    rows, cols = heights.shape
    i = texel(np.arange(i0, i1 + 2), rows, addressing)
    j = texel(np.arange(j0, j1 + 2), cols, addressing)
    return float(heights[np.ix_(i, j)].max())


def test_level_sizes_are_gl_mip_sizes():
    for rows, cols in [*SHAPES, (512, 512), (1000, 3), (1, 1024)]:
        shapes = mm.level_shapes((rows, cols))
        assert len(shapes) == int(np.floor(np.log2(max(rows, cols)))) + 1
        for k, shape in enumerate(shapes):
            assert shape == (max(1, rows // 2**k), max(1, cols // 2**k))
        assert shapes[-1] == (1, 1)
    with pytest.raises(ValueError, match="positive"):
        mm.level_shapes((0, 4))


@pytest.mark.parametrize("shape", SHAPES)
def test_footprints_tile_every_level_and_nest(shape):
    rows = shape[0]
    shapes = mm.level_shapes(shape)
    for level, (size_i, size_j) in enumerate(shapes):
        owner = np.full(shape, -1)
        for i in range(size_i):
            for j in range(size_j):
                i0, i1, j0, j1 = mm.footprint(shape, level, i, j)
                assert np.all(owner[i0:i1 + 1, j0:j1 + 1] == -1), "footprints overlap"
                owner[i0:i1 + 1, j0:j1 + 1] = i * size_j + j
                if level == 0:
                    assert (i0, i1, j0, j1) == (i, i, j, j)
                    continue
                # the union of its children: 2×2 texels of the level below, plus the odd last
                # row and column of that level when this texel is the last one
                below_i, below_j = shapes[level - 1]
                ci = [2 * i, 2 * i + 1] + ([2 * i + 2] if i == size_i - 1 else [])
                cj = [2 * j, 2 * j + 1] + ([2 * j + 2] if j == size_j - 1 else [])
                ci = [c for c in ci if c < below_i] or [0]
                cj = [c for c in cj if c < below_j] or [0]
                kids = [mm.footprint(shape, level - 1, a, b) for a in ci for b in cj]
                assert i0 == min(k[0] for k in kids) and i1 == max(k[1] for k in kids)
                assert j0 == min(k[2] for k in kids) and j1 == max(k[3] for k in kids)
        assert np.all(owner >= 0), "a cell no texel covers"
    with pytest.raises(ValueError, match="outside"):
        mm.footprint(shape, 0, rows, 0)
    with pytest.raises(ValueError, match="level"):
        mm.footprint(shape, len(shapes), 0, 0)


@pytest.mark.parametrize("addressing", ["wrap", "clamp"])
@pytest.mark.parametrize("shape", SHAPES)
def test_every_node_is_its_footprints_max_rounded_up(shape, addressing):
    field = random_field(shape, addressing, zlib.crc32(repr((shape, addressing)).encode()))
    mip = mm.MaxMip.build(field)
    top = UNORM_MAX["unorm16"]
    assert [level.shape for level in mip.levels] == list(mm.level_shapes(shape))
    for level, values in enumerate(mip.levels):
        assert values.dtype == np.float32
        # every value is a 16-bit code as float32 holds it: uploads as R16 without change
        codes = np.rint(values.astype(np.float64) * top)
        np.testing.assert_array_equal((codes / top).astype(np.float32), values)
        for i in range(values.shape[0]):
            for j in range(values.shape[1]):
                exact = cell_max(field.heights, addressing, *mip.footprint(level, i, j))
                stored = float(values[i, j])
                # rounded up: never below, less than one code above
                assert exact <= stored < exact + 1.0 / top + 1e-7, (level, i, j)


@st.composite
def fields(draw):
    rows = draw(st.integers(1, 40))
    cols = draw(st.integers(1, 40))
    addressing = draw(st.sampled_from(("wrap", "clamp")))
    seed = draw(st.integers(0, 2**20))
    kind = draw(st.sampled_from(("noise", "levels", "smooth")))
    rng = np.random.default_rng(seed)
    heights = rng.random((rows, cols))
    if kind == "levels":  # plateaus at a few heights, some of them exact 16-bit codes
        heights = rng.integers(0, 5, (rows, cols)) / 4.0
    elif kind == "smooth":
        heights = ndimage.gaussian_filter(heights, 1.5, mode="wrap")
        heights = (heights - heights.min()) / max(heights.max() - heights.min(), 1e-9)
    return rk.HeightField(np.clip(heights, 0.0, 1.0), addressing)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(field=fields(), seed=st.integers(0, 2**16))
def test_no_bilinear_sample_in_a_footprint_exceeds_its_node(field, seed):
    """The documented guarantee, with an independent sampler (scipy), corners included."""
    mip = mm.MaxMip.build(field)
    rng = np.random.default_rng(seed)
    heights = field.heights.astype(np.float64)
    for level, values in enumerate(mip.levels):
        for i in range(values.shape[0]):
            for j in range(values.shape[1]):
                i0, i1, j0, j1 = mip.footprint(level, i, j)
                # points of the closed footprint, x and y in shifted texel coordinates
                x = np.concatenate([[j0, j1 + 1], rng.uniform(j0, j1 + 1, 30)])
                y = np.concatenate([[i0, i1 + 1], rng.uniform(i0, i1 + 1, 30)])
                sample = ndimage.map_coordinates(heights, np.stack([y, x]), order=1,
                                                 mode=SCIPY_MODE[field.addressing])
                # (1e-12: scipy's own float64 rounding of a patch whose corners are all 1)
                assert np.all(sample <= float(values[i, j]) + 1e-12), (level, i, j)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(field=fields(), seed=st.integers(0, 2**16))
def test_the_node_over_any_point_bounds_the_field_there(field, seed):
    # points anywhere on the plane, far off the tile (wrap) and beyond the edges (clamp)
    mip, _ = mm.max_mip(field)
    rows, cols = field.shape
    rng = np.random.default_rng(seed)
    x = rng.uniform(-2.5 * cols - 3, 3.5 * cols + 3, 400)
    y = rng.uniform(-2.5 * rows - 3, 3.5 * rows + 3, 400)
    sample = ndimage.map_coordinates(field.heights.astype(np.float64), np.stack([y, x]),
                                     order=1, mode=SCIPY_MODE[field.addressing])
    ci, cj = np.floor(y).astype(np.int64), np.floor(x).astype(np.int64)
    for level in range(mip.level_count):
        assert np.all(sample <= mip.node(level, ci, cj) + 1e-12), level
        device = np.array([mm.node_max(mip.data, mip.offsets, mip.rows, mip.cols, level, a, b,
                                       field.wrap) for a, b in zip(ci[:40], cj[:40], strict=True)])
        np.testing.assert_array_equal(device, mip.node(level, ci[:40], cj[:40]))


@pytest.mark.parametrize("addressing", ["wrap", "clamp"])
@pytest.mark.parametrize("shape", [(5, 7), (16, 3), (33, 20)])
def test_packing_and_node_cells(shape, addressing):
    field = random_field(shape, addressing, 11)
    mip = mm.MaxMip.build(field)
    rows, cols = shape
    for level, values in enumerate(mip.levels):
        size_i, size_j = values.shape
        assert (mip.rows[level], mip.cols[level]) == (size_i, size_j)
        packed = mip.data[mip.offsets[level]:mip.offsets[level] + values.size]
        np.testing.assert_array_equal(packed.reshape(values.shape), values)
        for n, size in ((rows, size_i), (cols, size_j)):
            for cell in range(-2 * n - 1, 3 * n + 2):
                if addressing == "clamp" and not -1 <= cell <= n - 1:
                    continue  # the walk's clamped cells are −1 … n − 1
                first, last = mm.node_cells(cell, level, n, size, field.wrap)
                assert first <= cell <= last
                node = mm.node_of(int(texel(np.array(cell), n, addressing)), level, size)
                inside = [mm.node_of(int(texel(np.array(c), n, addressing)), level, size)
                          for c in range(first, last + 1)]
                assert set(inside) == {node}
                if field.wrap:
                    # the cells beyond both ends lie under other nodes (or, on a level of one
                    # texel, under the same node of the next tile)
                    for c in (first - 1, last + 1):
                        other = mm.node_of(int(texel(np.array(c), n, addressing)), level, size)
                        assert other != node or size == 1
                else:
                    assert (first == -1) == (node == 0) and (last == n - 1) == (node == size - 1)


def test_cache_precompute_and_texture():
    field = random_field((24, 40), "wrap", 5)
    mip, cached = mm.max_mip(field)
    again, cached_again = mm.max_mip(rk.HeightField(field.heights))  # same content
    assert not cached and cached_again and again is mip
    clamped, cached_clamped = mm.max_mip(rk.HeightField(field.heights, "clamp"))
    assert not cached_clamped and clamped is not mip and not clamped.wrap
    record = mip.precompute(cached_again)
    assert record.name == "max mip" and record.cached
    assert record.nbytes == 2 * sum(level.size for level in mip.levels) == mip.nbytes
    assert 0.0 <= record.seconds < 5.0
    texture = mip.texture()
    assert texture.uniform == "rk_max_mip" and texture.encoding == "unorm16"
    assert texture.mipmaps == "levels" and texture.filtering == "nearest" and texture.wrap
    assert texture.levels == mip.levels and texture.nbytes == mip.nbytes
    assert "16-bit unorm" in texture.describe() and "6 explicit levels" in texture.describe()
    with pytest.raises(ValueError, match="HeightField"):
        mm.max_mip(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="level"):
        mip.node(mip.level_count, 0, 0)


def test_top_level_is_the_global_max_and_a_constant_field_is_one_code():
    field = random_field((37, 12), "clamp", 2)
    mip = mm.MaxMip.build(field)
    assert mip.levels[-1].shape == (1, 1)
    top = float(mip.levels[-1][0, 0])
    highest = float(field.heights.max())
    assert highest <= top < highest + 1.0 / UNORM_MAX["unorm16"] + 1e-7
    flat = mm.MaxMip.build(rk.HeightField(np.ones((8, 8))))
    assert all(np.all(level == 1.0) for level in flat.levels)
    zero = mm.MaxMip.build(rk.HeightField(np.zeros((8, 8))))
    assert all(np.all(level == 0.0) for level in zero.levels)
