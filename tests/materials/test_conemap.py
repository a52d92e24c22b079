"""Cone maps: the hierarchical builder against brute force, what a step may pass, caching."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

import reliefkit as rk
from reliefkit.materials import conemap
from reliefkit.materials.maps import quantize
from reliefkit.methods import iterative_robust


def smooth_field(shape, sigma, seed, addressing="wrap"):
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.standard_normal(shape), sigma, mode="wrap")
    return rk.HeightField((noise - noise.min()) / (noise.max() - noise.min()), addressing)


@pytest.fixture(scope="module")
def fields():
    return {
        "smooth": smooth_field((48, 48), 3.0, 0),
        "rough": smooth_field((48, 48), 1.0, 1),
        "clamped": smooth_field((40, 48), 2.0, 2, "clamp"),
    }


@pytest.fixture(scope="module")
def maps(fields):
    return {(name, kind): (conemap.build_cone_map(field, kind), conemap.cone_map_brute(field, kind))
            for name, field in fields.items() for kind in ("conservative", "relaxed")}


@pytest.mark.parametrize("kind", ["conservative", "relaxed"])
@pytest.mark.parametrize("name", ["smooth", "rough", "clamped"])
def test_builder_is_never_wider_than_brute_force(maps, name, kind):
    fast, brute = maps[name, kind]
    assert fast.shape == brute.shape and fast.dtype == np.float32
    assert np.all(fast <= brute * (1 + 1e-6) + 1e-9)
    # and not much narrower: a ring's texels are taken at its inner radius (measured medians of
    # fast/brute: 0.78 on the smooth field's relaxed cones, 0.94 on its conservative ones,
    # 0.91-1.0 on the others)
    with np.errstate(invalid="ignore"):  # inf / inf where nothing rises above a texel
        ratio = fast / brute
    assert np.median(ratio[np.isfinite(ratio)]) > 0.5


def test_conservative_closed_form():
    # a lone peak: every other texel's cone is its distance to the peak over the peak's rise
    size = 16
    heights = np.zeros((size, size))
    heights[5, 9] = 1.0
    field = rk.HeightField(heights)
    cones = conemap.build_cone_map(field)
    i, j = np.mgrid[0:size, 0:size]
    di = (i - 5 + size // 2) % size - size // 2
    dj = (j - 9 + size // 2) % size - size // 2
    raw = np.hypot(di, dj) / size
    raw[5, 9] = np.inf  # nothing rises above the peak
    expected = raw * conemap.TEXEL_MARGIN  # each texel's own cone, narrowed by the margin
    assert np.allclose(conemap.cone_map_brute(field), expected, rtol=1e-6)
    # exact where the rule is applied pair by pair and the first ring's bound (NEAR_RADIUS + 1
    # texels) is no nearer than the peak, never wider beyond, where rings are bounded at their
    # inner radius
    near = np.maximum(np.abs(di), np.abs(dj)) <= conemap.NEAR_RADIUS - 1
    assert np.allclose(cones[near], expected[near], rtol=1e-6)
    assert np.all(cones <= expected * (1 + 1e-6))
    # a texel at Chebyshev distance 6 sees the peak in the ring (5, 6]: taken at 6 texels
    # (with doubling rings, (3, 7] at 4)
    assert conemap.ring_widths(size)[:6] == [0, 1, 3, 4, 5, 6]
    far = np.maximum(np.abs(di), np.abs(dj)) == 6
    assert np.allclose(cones[far], np.minimum(expected[far], 6 / size * conemap.TEXEL_MARGIN),
                       rtol=1e-6)


def test_ring_widths_cover_the_map_in_steps_three_copies_reach():
    widths = conemap.ring_widths(4096)
    assert widths[0] == 0 and widths[-2] < 4096 <= widths[-1]
    for r, wider in itertools.pairwise(widths):
        assert r < wider <= 2 * r + 1  # a shift of at most r + 1 leaves no gap
        if r > conemap.NEAR_RADIUS + 8:
            assert wider <= conemap.RING_GROWTH * r  # a ring is taken at its inner distance
    assert len(widths) == 37


def test_the_rings_keep_cones_close_to_the_rule():
    # a ring's texels are taken at its inner distance; with half-widths growing by 1.25 the
    # built cone stays close to the brute-force one (measured on `sine` at 64²: 0.987 of it in
    # the mean, 0.81 at least; with doubling rings, 0.70 in the mean on 128²)
    field = rk.materials.builtin("sine", size=64).height
    built = conemap.build_cone_map(field)
    brute = conemap.cone_map_brute(field)
    finite = np.isfinite(brute) & (brute > 0)
    ratio = built[finite] / brute[finite]
    assert ratio.max() <= 1.0 + 1e-6
    assert ratio.mean() >= 0.98 and ratio.min() >= 0.75


def test_relaxed_cones_are_wider_than_conservative(maps):
    conservative, _ = maps["smooth", "conservative"]
    relaxed, _ = maps["smooth", "relaxed"]
    # the rule's cones, as the relaxed map keeps them (each texel's 3×3 minimum, no margin)
    rule = ndimage.minimum_filter(conservative / conemap.TEXEL_MARGIN, size=3, mode="wrap")
    capped = np.minimum(rule, conemap.RELAXED_MAX_RATIO)
    assert np.all(relaxed >= capped * (1 - 1e-6))
    assert relaxed.mean() > 1.03 * capped.mean()  # measured: 1.05x (the far rings bound both alike)


def _corner_steps(field, cones, p, direction, ratio, z):
    """The conservative map read as ``iterative_robust`` reads it: the drop in H of the step in
    the narrowest cone of the point's cell (apex at the bilinear surface), or, where longer, in
    the own cone of the cell's corner the ray heads for (off a clamped field: none)."""
    rows, cols = field.shape
    ci = np.floor(p[:, 1] * rows - 0.5).astype(int)
    cj = np.floor(p[:, 0] * cols - 0.5).astype(int)

    def texel(i, j):
        if field.wrap:
            return i % rows, j % cols
        return np.clip(i, 0, rows - 1), np.clip(j, 0, cols - 1)

    finite = np.where(np.isinf(cones), 1e6, cones).astype(np.float64)
    narrowest = np.min([finite[texel(ci + a, cj + b)] for a in (0, 1) for b in (0, 1)], axis=0)
    h = field.sample(p)
    drop = narrowest * (z - h) / (narrowest + ratio)
    ki = (direction[:, 1] > 0).astype(int)
    kj = (direction[:, 0] > 0).astype(int)
    i, j = texel(ci + ki, cj + kj)
    on_field = (i == ci + ki) & (j == cj + kj) | field.wrap
    own = finite[i, j]
    for k in np.flatnonzero(on_field):
        corner = iterative_robust._corner_drop(
            own[k] / (1.0 + own[k]), z[k] - field.heights[i[k], j[k]],
            p[k, 0] - (cj[k] + kj[k] + 0.5) / cols, p[k, 1] - (ci[k] + ki[k] + 0.5) / rows,
            -direction[k, 0] * ratio[k], -direction[k, 1] * ratio[k], ratio[k])
        drop[k] = max(drop[k], corner)
    return drop


def _march(field, cones, kind, rays, seed, scale_factor=1.0):
    """Random cone steps on the bilinear field: (steps that touch the solid, that leave it)."""
    rng = np.random.default_rng(seed)
    p = rng.random((rays, 2))
    phi = rng.uniform(0, 2 * np.pi, rays)
    direction = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    s = rng.choice([0.02, 0.05, 0.1, 0.2], rays)
    ratio = s * np.tan(np.arccos(rng.uniform(0.03, 1.0, rays)))
    cones = np.minimum(cones * scale_factor, 1e6)
    h = field.sample(p)
    z = h + rng.random(rays) * (1.0 - h)
    if kind == "conservative":
        drop = _corner_steps(field, cones, p, direction, ratio, z)
    else:
        # the relaxed map read bilinearly, as the `cone` peer reads it (here from the float map)
        c = ndimage.map_coordinates(cones.astype(np.float64),
                                    [p[:, 1] * field.shape[0] - 0.5,
                                     p[:, 0] * field.shape[1] - 0.5],
                                    order=1, mode="grid-wrap" if field.wrap else "nearest")
        drop = c * (z - h) / (c + ratio)
    w = np.linspace(0.0, 1.0, 1500)[None, :] * drop[:, None]
    points = p[:, None, :] + direction[:, None, :] * (ratio[:, None, None] * w[..., None])
    gap = (z[:, None] - w) - field.sample(points)  # > 0 in the air
    depth = 1e-4
    touched = np.any(gap[:, 1:] < -depth, axis=1)
    inside = np.cumsum(gap < -depth, axis=1) > 0
    left = np.any(inside & (gap > depth), axis=1)
    return int(np.count_nonzero(touched)), int(np.count_nonzero(left))


@pytest.mark.parametrize("seed", [0, 1])
def test_no_cone_is_wider_than_the_patch_at_its_apex(seed):
    # a grid of walls (1.0) every 8 texels on a floor at 0.4: the floor texel in a corner of the
    # grid has walls on two sides, and the patch of its corner cell rises along the diagonal at
    # 0.6·√2 per texel, faster than toward either wall; its cone is no wider than that rise
    # allows, where the rule on texels with the 5 % margin gave 0.95/0.6 texel per unit of
    # height, and random steps read as iterative_robust reads the map then never graze the
    # walls (measured: 11-18 of 3000 graze with the margin alone at those texels)
    n = 64
    y, x = np.mgrid[0:n, 0:n]
    field = rk.HeightField(np.where((x % 8 == 0) | (y % 8 == 0), 1.0, 0.4))
    cones = conemap.build_cone_map(field, "conservative")
    inner = (x % 8 == 1) | (x % 8 == 7)
    corners = inner & ((y % 8 == 1) | (y % 8 == 7))  # the floor's texels in the grid's corners
    assert np.allclose(cones[corners], 1 / (0.6 * n * np.sqrt(2)), rtol=1e-6)
    assert np.array_equal(conemap.cone_map_brute(field, "conservative")[corners], cones[corners])
    margin_alone = cones.copy()
    margin_alone[corners] = conemap.TEXEL_MARGIN / (0.6 * n)
    assert _march(field, cones, "conservative", 3000, seed) == (0, 0)
    assert _march(field, margin_alone, "conservative", 3000, seed)[0] > 5


@pytest.mark.parametrize("name", ["smooth", "rough", "clamped"])
def test_a_conservative_step_never_passes_through_the_solid(fields, maps, name):
    cones, _ = maps[name, "conservative"]
    touched, passed = _march(fields[name], cones, "conservative", 3000, 0)
    # the rule holds on texels; between them the bilinear surface may reach a sliver into a
    # cone, so a step rarely grazes the solid (measured: 0-1 of 3000 steps, read as
    # iterative_robust reads the map) and never leaves it
    assert passed == 0 and touched <= 3
    # the margin is what keeps it rare: without it (the apex bound kept) 6-8 steps graze
    field = fields[name]
    wider = np.minimum(cones / conemap.TEXEL_MARGIN, conemap.apex_bound(field.heights, field.wrap))
    assert _march(field, wider, "conservative", 3000, 0)[0] > 4
    # the check can fail: cones three times as wide enter the solid on many steps
    assert _march(fields[name], cones, "conservative", 3000, 0, scale_factor=3.0)[0] > 30


@pytest.mark.parametrize("name", ["smooth", "rough", "clamped"])
def test_a_relaxed_step_never_passes_two_crossings(fields, maps, name):
    cones, _ = maps[name, "relaxed"]
    assert _march(fields[name], cones, "relaxed", 3000, 1)[1] == 0
    assert _march(fields[name], np.minimum(3 * cones, 3.0), "relaxed", 3000, 1)[1] > 0


@settings(max_examples=15, deadline=None)
@given(st.integers(6, 20), st.integers(6, 20), st.integers(0, 2**31 - 1), st.booleans())
def test_random_fields_any_shape(rows, cols, seed, wrap):
    rng = np.random.default_rng(seed)
    field = rk.HeightField(rng.random((rows, cols)), "wrap" if wrap else "clamp")
    for kind in ("conservative", "relaxed"):
        fast = conemap.build_cone_map(field, kind)
        brute = conemap.cone_map_brute(field, kind)
        assert np.all(fast <= brute * (1 + 1e-6) + 1e-9)
        assert np.all(fast > 0)


def test_encoding_never_widens_a_cone(maps):
    cones, _ = maps["rough", "conservative"]
    stored = quantize(conemap.encode_ratio(cones), "unorm16", "down")
    decoded = conemap.decode_ratio(stored)
    assert np.all(decoded <= cones)
    finite = np.isfinite(cones)
    assert np.allclose(decoded[finite], cones[finite], rtol=1e-3, atol=1e-4)
    assert np.isinf(conemap.decode_ratio(conemap.encode_ratio(np.inf)))


def test_cone_map_depends_only_on_the_heights(fields):
    field = fields["rough"]
    again = rk.HeightField(field.heights.copy(), field.addressing)
    assert np.array_equal(conemap.build_cone_map(field), conemap.build_cone_map(again))


def test_cache_round_trip(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    field = smooth_field((32, 32), 2.0, 4)
    cones, info = conemap.cone_map(field, "relaxed")
    assert not info.cached and info.nbytes == 32 * 32 * 4 and info.name == "relaxed cone map"
    folder = tmp_path / "reliefkit" / "conemaps"
    assert conemap.cache_dir() == folder
    files = sorted(p.name for p in folder.iterdir())
    assert files == [f"{field.content_hash}-relaxed-v{conemap.VERSION}.npy"]  # no temporary
    again, info = conemap.cone_map(field, "relaxed")
    assert info.cached and np.array_equal(again, cones)
    # a damaged entry is rebuilt, not trusted
    (folder / files[0]).write_bytes(b"not a cone map")
    rebuilt, info = conemap.cone_map(field, "relaxed")
    assert not info.cached and np.array_equal(rebuilt, cones)
    uncached, info = conemap.cone_map(field, "relaxed", cache=False)
    assert not info.cached and np.array_equal(uncached, cones)


def test_bad_input():
    field = rk.HeightField(np.full((4, 4), 0.5))
    with pytest.raises(ValueError, match="kind"):
        conemap.cone_map(field, "wide")
    with pytest.raises(ValueError, match="HeightField"):
        conemap.build_cone_map(np.zeros((4, 4)))


def test_packed_map_equals_the_quantised_channels(maps):
    cones, _ = maps["rough", "conservative"]
    heights = np.random.default_rng(5).random(cones.shape)
    packed = conemap.pack_rg16(heights, cones)
    assert packed.dtype == np.float32 and packed.shape == (*cones.shape, 2)
    assert np.array_equal(packed[..., 0], quantize(heights, "unorm16"))
    assert np.array_equal(packed[..., 1],
                          quantize(conemap.encode_ratio(cones), "unorm16", "down"))
    relaxed, _ = maps["rough", "relaxed"]
    plain = conemap.pack_rg16(heights, relaxed, encode=False)
    assert np.array_equal(plain[..., 1], quantize(relaxed / conemap.RELAXED_MAX_RATIO,
                                                  "unorm16", "down"))
    with pytest.raises(ValueError, match="shape"):
        conemap.pack_rg16(heights, cones[:-1])
