"""The search peers: steep, pom, relief, secant (linear search + refinements) and cone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

import reliefkit as rk
from reliefkit.materials.conemap import RELAXED_MAX_RATIO
from reliefkit.materials.maps import quantize
from reliefkit.methods import get

LINEAR = ("steep", "pom", "relief", "secant")
SEARCH = (*LINEAR, "cone")


@pytest.fixture(autouse=True)
def _cone_cache(tmp_path, monkeypatch):
    # cone maps are cached on disk: keep them out of the user's cache
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


def smooth_field(shape=(32, 32), sigma=2.0, seed=0, addressing="wrap"):
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.standard_normal(shape), sigma, mode="wrap")
    return rk.HeightField((noise - noise.min()) / (noise.max() - noise.min()), addressing)


def grid(n=16, offset=0.0):
    centres = (np.arange(n) + 0.5) / n + offset
    return np.stack(np.meshgrid(centres, centres), axis=-1)


def adaptive_layers(vh, n_min, n_max):
    return math.floor(n_max + (n_min - n_max) * vh + 0.5)


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 80.0])
@pytest.mark.parametrize("name", SEARCH)
def test_constant_field_root(name, theta):
    level, s = float(np.float32(0.37)), 0.1  # as stored (float32)
    field = rk.HeightField(np.full((8, 8), level))
    view = rk.view_vector(theta, 30.0)
    hits = rk.trace(name, field, grid(4), view, scale=s)
    t_max = s / view[2]
    if name == "cone":  # its map holds the heights in 16 bits
        level = float(quantize(level, "unorm16"))
    root = s * level / view[2]
    error = np.abs(hits.t - root)
    if name == "steep":
        n = adaptive_layers(view[2], 8, 32)
        layers = t_max * (n - np.arange(n + 1)) / n
        # the first layer under the surface: on a layer, at most one layer below the root
        assert np.all(np.min(np.abs(hits.t[..., None] - layers), axis=-1) < 1e-12)
        assert np.all(hits.t <= root + 1e-12) and np.all(root - hits.t < t_max / n)
    elif name == "relief":
        assert np.all(error <= t_max / 10 / 2**5 + 1e-12)
        assert np.all(hits.t <= root + 1e-12)
    elif name == "cone" and theta > 0:
        # flat ground has no ridge (widest cones): the gap shrinks by r/(c + r) per step and
        # the ray never pierces the surface, so bisecting the last step keeps its lower end
        ratio = s * math.tan(math.radians(theta))
        q = ratio / (RELAXED_MAX_RATIO + ratio)
        expected = s * (level + (1 - level) * q**15) / view[2]
        assert np.allclose(hits.t, expected, rtol=1e-9, atol=0)
        assert np.all(hits.t >= root)
        # it "pierces" only where the float64 gap rounds to nothing next to h: replay the march
        z, pierced, reads = 1.0, False, 0
        for _ in range(15):
            reads += 1
            if z <= level:
                pierced = True
                break
            z = z - RELAXED_MAX_RATIO * (z - level) / (RELAXED_MAX_RATIO + ratio)
        assert np.all(hits.converged == pierced)
        assert np.all(hits.fetches == reads + 6)
        if theta <= 60:
            assert np.all(error <= 1e-7 * t_max)
    else:  # a linear gap: interpolation, secant and cone stepping land on the root
        assert np.all(error <= 1e-9 * t_max)


@pytest.mark.parametrize("name", SEARCH)
def test_normal_incidence(name):
    field = smooth_field()
    uv = grid(8)
    s = 0.08
    hits = rk.trace(name, field, uv, [0.0, 0.0, 1.0], scale=s)
    expected = s * field.sample(uv)
    if name == "cone":  # its map holds the heights in 16 bits
        expected = s * rk.HeightField(quantize(field.heights, "unorm16")).sample(uv)
    if name == "steep":
        assert np.all(hits.t <= expected + 1e-12) and np.all(expected - hits.t < s / 8)
    elif name == "relief":
        assert np.allclose(hits.t, expected, atol=s / 10 / 2**5)
    else:
        assert np.allclose(hits.t, expected, atol=1e-12)
    assert np.allclose(hits.uv, uv)


@pytest.mark.parametrize("name", SEARCH)
def test_reference_plane_is_ignored(name):
    field = smooth_field(seed=1)
    s = 0.1
    view = rk.view_vector(65.0, 110.0)
    p0 = grid(8)
    t_max = s / view[2]
    results = []
    for reference, factor in rk.methods.REFERENCE_PLANES.items():
        uv_mesh = p0 + factor * t_max * view[:2]
        hits = rk.trace(name, field, uv_mesh, view, scale=s, reference=reference)
        results.append(hits)
    for hits in results[1:]:
        assert np.allclose(hits.t, results[0].t, rtol=0, atol=1e-9)
        assert np.allclose(hits.uv, results[0].uv, rtol=0, atol=1e-9)
        assert np.array_equal(hits.fetches, results[0].fetches)


def test_steep_fetches_follow_the_layer_formula():
    level, s = float(np.float32(0.37)), 0.1  # as stored (float32)
    field = rk.HeightField(np.full((4, 4), level))
    view = rk.view_vector(50.0)
    for n in range(1, 41):
        hits = rk.trace("steep", field, [0.3, 0.6], view, scale=s, layers=n)
        # first k with t_max·(1 − k/n) ≤ s·level/V_h, i.e. k ≥ n·(1 − level)
        k = math.ceil(n * (1 - level))
        assert int(hits.fetches) == k + 1 == int(hits.iterations)
        assert float(hits.t) == pytest.approx(s / view[2] * (n - k) / n, abs=1e-15)
    for theta in (0.0, 20.0, 45.0, 60.0, 75.0, 89.0):
        view = rk.view_vector(theta)
        n = adaptive_layers(view[2], 8, 32)
        hits = rk.trace("steep", field, [0.3, 0.6], view, scale=s)
        assert int(hits.fetches) == math.ceil(n * (1 - level)) + 1
        fixed = rk.trace("steep", field, [0.3, 0.6], view, scale=s, layers=n)
        assert float(fixed.t) == float(hits.t)


def test_adaptive_count_rounds_to_nearest():
    field = rk.HeightField(np.zeros((4, 4)))  # every ray marches to the bottom: n + 1 fetches
    for vh, n in ((1.0, 8), (0.5, 20), (0.0625, 31), (0.52, 20), (0.48, 20), (0.47, 21)):
        view = [math.sqrt(1 - vh * vh), 0.0, vh]
        hits = rk.trace("pom", field, [0.5, 0.5], view, scale=0.1)
        assert int(hits.fetches) == n + 1 == adaptive_layers(vh, 8, 32) + 1


@pytest.mark.parametrize("name", LINEAR)
def test_no_early_exit_samples_every_layer(name):
    field = smooth_field(seed=2)
    view = rk.view_vector(70.0, 10.0)
    uv = grid(12)
    a = rk.trace(name, field, uv, view, scale=0.1, layers=24)
    b = rk.trace(name, field, uv, view, scale=0.1, layers=24, early_exit=False)
    assert np.array_equal(a.t, b.t)
    steep = rk.trace("steep", field, uv, view, scale=0.1, layers=24)
    # the refinement's fetches are the same; the march's are all 25 layers instead of k + 1
    assert np.array_equal(b.fetches - a.fetches, 25 - steep.fetches)
    assert np.all(a.fetches < b.fetches) or np.any(steep.fetches == 25)


def test_pom_lies_within_the_steep_bracket():
    field = smooth_field(seed=3)
    s, n = 0.1, 16
    view = rk.view_vector(60.0, 45.0)
    uv = grid(16)
    steep = rk.trace("steep", field, uv, view, scale=s, layers=n)
    pom = rk.trace("pom", field, uv, view, scale=s, layers=n)
    layer = s / view[2] / n
    assert np.all(pom.t >= steep.t - 1e-15)
    assert np.all(pom.t < steep.t + layer)
    assert np.array_equal(pom.fetches, steep.fetches)
    exact = rk.trace("exact", field, uv, view, scale=s)
    err_pom = field.distance_texels(pom.uv, exact.uv)
    err_steep = field.distance_texels(steep.uv, exact.uv)
    assert err_pom.mean() < 0.5 * err_steep.mean()


@pytest.mark.parametrize(("name", "params"), [
    ("steep", {"n_min": 32, "n_max": 8}),
    ("pom", {"layers": -1}),
    ("pom", {"n_min": 0}),
    ("steep", {"early_exit": "sometimes"}),
    ("relief", {"binary_steps": -1}),
    ("relief", {"binary_steps": 2.5}),
    ("secant", {"tolerance": -0.01}),
    ("secant", {"secant_steps": -1}),
    ("cone", {"cone_steps": 0}),
    ("cone", {"binary_steps": 100}),
    ("cone", {"layers": 4}),
])
def test_bad_parameters(name, params):
    field = rk.HeightField(np.full((4, 4), 0.5))
    with pytest.raises(ValueError):
        rk.trace(name, field, [0.5, 0.5], [0.0, 0.0, 1.0], **params)


@pytest.mark.parametrize("name", SEARCH)
def test_range_and_ray_identity(name):
    rng = np.random.default_rng(4)
    field = smooth_field((24, 40), sigma=1.5, seed=4, addressing="clamp")
    n = 400
    theta = np.degrees(np.arccos(rng.uniform(1e-3, 1.0, n)))
    view = rk.view_vector(theta, rng.uniform(0, 360, n))
    uv = rng.uniform(-1, 2, (n, 2))
    s = 0.12
    hits = rk.trace(name, field, uv, view, scale=s)
    t_max = s / view[:, 2]
    assert np.all(np.isfinite(hits.t)) and np.all(hits.t >= 0) and np.all(hits.t <= t_max)
    assert np.allclose(hits.uv, uv + hits.t[:, None] * view[:, :2], rtol=0, atol=1e-12)
    assert np.all(hits.fetches >= 1) and np.all(hits.iterations >= 1)


@pytest.mark.parametrize("name", SEARCH)
def test_top_of_the_volume_on_the_surface(name):
    # h = 1 everywhere: the visible point is the top, t = t_max to the bit, at any angle
    rng = np.random.default_rng(7)
    vh = rng.uniform(1e-4, 1.0, 300)
    phi = rng.uniform(0, 2 * np.pi, 300)
    view = np.stack([np.sqrt(1 - vh**2) * np.cos(phi), np.sqrt(1 - vh**2) * np.sin(phi), vh],
                    axis=-1)
    hits = rk.trace(name, rk.HeightField(np.ones((3, 5))), rng.random((300, 2)), view,
                    scale=0.07)
    t_max = rk.methods.make_rays(np.zeros((300, 2)), view, 0.07, "bottom").t_max
    assert np.all(hits.t <= t_max)
    assert np.allclose(hits.t, t_max, rtol=1e-12, atol=0)


def two_crossing_field():
    # low ground with one tall ridge across u = 0.5: a ray from u = 0.2 toward +u meets the
    # ground near P0 and then passes through the ridge nearer the eye
    cols = 64
    u = (np.arange(cols) + 0.5) / cols
    profile = 0.1 + 0.85 * np.exp(-(((u - 0.5) / 0.03) ** 2))
    return rk.HeightField(np.tile(profile, (8, 1)))


def largest_root(field, p0, view, s, samples=200_001):
    t = np.linspace(0.0, s / view[2], samples)
    gap = s * field.sample(p0 + t[:, None] * view[:2]) - t * view[2]
    under = np.nonzero(gap >= 0)[0]
    i = under.max()  # the last sample under; refine the crossing after it by bisection
    lo, hi = t[i], t[min(i + 1, samples - 1)]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if s * field.sample(p0 + mid * view[:2]) - mid * view[2] >= 0:
            lo = mid
        else:
            hi = mid
    return lo, gap


@pytest.mark.parametrize(("name", "params", "tolerance"), [
    ("steep", {"layers": 512}, 1.0 / 512),
    ("pom", {"layers": 128}, 1e-4),
    ("relief", {"layers": 128, "binary_steps": 10}, 1e-5),
    ("secant", {"layers": 128, "secant_steps": 8, "tolerance": 1e-9}, 1e-5),
    ("cone", {"cone_steps": 64, "binary_steps": 20}, 1e-5),
])
def test_two_crossing_ray_returns_the_visible_crossing(name, params, tolerance):
    field = two_crossing_field()
    s = 0.2
    view = rk.view_vector(75.0, 0.0)
    p0 = np.array([0.2, 0.5])
    t_visible, gap = largest_root(field, p0, view, s)
    # the ray really crosses more than once, and the hidden crossing is far from the visible one
    crossings = np.count_nonzero(np.diff(np.sign(gap)) != 0)
    assert crossings >= 3
    t_hidden = np.nonzero(gap < 0)[0][0]
    assert t_hidden < 0.5 * gap.size
    hits = rk.trace(name, field, p0, view, scale=s, **params)
    t_max = s / view[2]
    assert abs(float(hits.t) - t_visible) <= tolerance * t_max


def test_secant_stops_at_its_tolerance():
    field = smooth_field(seed=5)
    view = rk.view_vector(60.0, 200.0)
    uv = grid(16)
    s = 0.1
    loose = rk.trace("secant", field, uv, view, scale=s, tolerance=0.05)
    tight = rk.trace("secant", field, uv, view, scale=s, tolerance=0.0, secant_steps=3)
    assert np.all(loose.fetches <= tight.fetches)
    # converged means |Δh| ≤ tolerance at the returned point
    gap = np.abs(field.sample(loose.uv) - loose.t * view[2] / s)
    assert np.all(gap[loose.converged] <= 0.05 + 1e-12)
    assert loose.converged.mean() > 0.9
    steep = rk.trace("steep", field, uv, view, scale=s, n_min=5, n_max=15)
    assert np.all(tight.fetches == steep.fetches + 3)


def test_relief_refines_inside_the_bracket():
    field = smooth_field(seed=6)
    view = rk.view_vector(55.0, 300.0)
    uv = grid(16)
    s = 0.1
    steep = rk.trace("steep", field, uv, view, scale=s, layers=10)
    for steps in (0, 1, 5):
        relief = rk.trace("relief", field, uv, view, scale=s, binary_steps=steps)
        top = steep.fetches == 1  # the top sample on the surface is not refined
        assert np.array_equal(relief.fetches, steep.fetches + np.where(top, 0, steps))
        assert np.all(relief.t >= steep.t - 1e-15)
        assert np.all(relief.t < steep.t + s / view[2] / 10)
        # the returned point is under the surface (or on it)
        assert np.all(s * field.sample(relief.uv) - relief.t * view[2] >= -1e-12)
    assert get("relief").defaults()["layers"] == 10
