"""The built-in materials: listing, making, caching, determinism, and the Material API."""

from __future__ import annotations

import time

import numpy as np
import pytest

import reliefkit.materials as materials
from reliefkit.materials import DEFAULT, HeightField, Material, builtin, describe

REQUIRED = ["bricks", "sine", "fbm", "tiles", "hex", "cones", "text", "brick_photo",
            "gravel_photo", "grass_photo", "test_pattern"]


def test_listing_is_one_call_with_the_default_first():
    listed = materials.names()
    assert listed[0] == DEFAULT == "bricks"
    assert set(REQUIRED) <= set(listed)
    rows = describe()
    assert [row["name"] for row in rows] == listed
    for row in rows:
        assert row["description"] and row["addressing"] in ("wrap", "clamp")
        assert 0.05 <= row["default_scale"] <= 0.1


@pytest.mark.parametrize("name", REQUIRED)
def test_every_builtin_makes_a_valid_material_quickly(name):
    start = time.perf_counter()
    m = builtin(name, size=64)
    assert time.perf_counter() - start < 2.0
    assert isinstance(m, Material) and m.name == name
    h = m.height.heights
    assert h.shape == (64, 64) and h.dtype == np.float32
    assert 0.0 <= h.min() and h.max() <= 1.0 and h.max() - h.min() > 0.2  # real relief
    assert m.albedo.shape == (64, 64, 3) and m.albedo.dtype == np.float32
    assert 0.0 <= m.albedo.min() and m.albedo.max() <= 1.0
    assert 0.05 <= m.default_scale <= 0.1 and m.description
    n = m.normal_map()
    assert n.shape == (64, 64, 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1, atol=1e-5)
    # the photographs were made to tile: their seam is no worse than their own texel steps
    if m.height.wrap:
        step = np.abs(np.diff(h, axis=1)).max()
        assert np.abs(h[:, 0] - h[:, -1]).max() <= step + 1e-6


def test_builtins_are_cached_and_deterministic():
    assert builtin("fbm", size=32) is builtin("fbm", size=32)
    from reliefkit.materials.builtin import _make

    a = builtin("bricks", size=32).height.heights.copy()
    _make.cache_clear()
    np.testing.assert_array_equal(builtin("bricks", size=32).height.heights, a)
    with pytest.raises(ValueError):
        builtin("bricks", size=32).height.heights[0, 0] = 0  # shared: read-only


def test_unknown_name_lists_the_builtins():
    with pytest.raises(ValueError, match=r"bricks.*sine"):
        builtin("marble")
    with pytest.raises(ValueError, match="size"):
        builtin("sine", size=0)


def test_material_normal_map_bakes_per_scale_or_returns_the_loaded_one():
    heights = np.tile(np.linspace(0.1, 0.9, 8), (8, 1))
    m = Material("ramp", HeightField(heights, "clamp"), np.full((4, 4, 3), 0.5, np.float32),
                 default_scale=0.05)
    low, high = m.normal_map(0.05), m.normal_map(0.1)
    assert m.normal_map() is low and m.normal_map(0.1) is high  # cached per scale
    assert high[0, 0, 0] < low[0, 0, 0] < 0  # steeper relief, more tilted normals
    loaded = np.zeros((2, 2, 3), np.float32)
    loaded[..., 2] = 1
    m2 = Material("ramp", HeightField(heights), np.zeros((2, 2, 3), np.float32), normal=loaded)
    np.testing.assert_array_equal(m2.normal_map(0.3), loaded)
    assert m2.addressing == "wrap"


def test_material_rejects_bad_parts():
    field = HeightField(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="albedo"):
        Material("x", field, np.zeros((2, 2, 4), np.float32))
    with pytest.raises(ValueError, match="albedo"):
        Material("x", field, np.full((2, 2, 3), 2.0))
    with pytest.raises(ValueError, match="floating"):
        Material("x", field, np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(ValueError, match="HeightField"):
        Material("x", np.zeros((2, 2)), np.zeros((2, 2, 3)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="default_scale"):
        Material("x", field, np.zeros((2, 2, 3)), default_scale=-1)


def test_periodic_component_has_the_photo_laplacian_on_the_torus():
    # Moisan's defining property: the periodic part's Laplacian with wrap-around neighbours equals
    # the image's Laplacian over its own (non-wrapping) neighbours, and the mean is kept
    from reliefkit.materials.builtin import periodic_component

    rng = np.random.default_rng(6)
    y, x = np.mgrid[0:24, 0:32]
    image = 0.02 * x + 0.01 * y + 0.1 * rng.random((24, 32))  # ramps: big jumps at the seams
    periodic = periodic_component(image)

    def torus_laplacian(a):
        return sum(np.roll(a, k, axis) for k in (1, -1) for axis in (0, 1)) - 4 * a

    def inner_laplacian(a):
        out = np.zeros_like(a)
        out[1:] += a[:-1] - a[1:]
        out[:-1] += a[1:] - a[:-1]
        out[:, 1:] += a[:, :-1] - a[:, 1:]
        out[:, :-1] += a[:, 1:] - a[:, :-1]
        return out

    np.testing.assert_allclose(torus_laplacian(periodic), inner_laplacian(image), atol=1e-10)
    assert periodic.mean() == pytest.approx(image.mean())
    seam = np.abs(periodic[:, 0] - periodic[:, -1]).mean()
    assert seam < 0.2 * np.abs(image[:, 0] - image[:, -1]).mean()


def test_top_level_exports_and_replace():
    import dataclasses

    import reliefkit as rk

    assert rk.Material is Material
    assert rk.load_material("sine") is builtin("sine")
    deeper = dataclasses.replace(builtin("sine", size=16), default_scale=0.1)
    assert deeper.default_scale == 0.1 and deeper.height is builtin("sine", size=16).height
    assert deeper.normal_map()[..., 0].min() < builtin("sine", size=16).normal_map()[..., 0].min()


@pytest.mark.parametrize(("old", "new"), sorted(materials.ALIASES.items()))
def test_the_old_names_of_the_photos_still_work_with_a_warning(old, new):
    from reliefkit._notes import Deprecated

    assert old not in materials.names() and new in materials.names()
    assert new.endswith("_photo")
    with pytest.warns(Deprecated, match=f"'{old}' is now called '{new}'"):
        found = builtin(old, size=32)
    assert found is builtin(new, size=32)
    with pytest.warns(Deprecated):
        assert materials.builtin_scale(old) == materials.builtin_scale(new)
