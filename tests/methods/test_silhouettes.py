"""The silhouettes option: the bent ray, the shared volume-exit test, misses, closed forms."""

import math

import numpy as np
import pytest

import reliefkit as rk
from reliefkit.methods._silhouette import SILHOUETTES

SUPPORTED = ("steep", "pom", "relief", "secant", "iterative", "parallax", "offset_limiting",
             "angle_offset")
SEARCH = ("steep", "pom", "relief", "secant")


def field(seed=0, size=32):
    rng = np.random.default_rng(seed)
    return rk.HeightField(rng.random((size, size)))


def rays(count=600, theta=(30.0, 60.0, 80.0), seed=1):
    rng = np.random.default_rng(seed)
    uv = rng.random((count, 2))
    view = rk.view_vector(np.asarray(theta)[np.arange(count) % len(theta)],
                          rng.uniform(0, 360, count))
    return uv, view


def test_exactly_the_supported_methods_have_the_option():
    having = {name for name in rk.methods() if SILHOUETTES in rk.get(name).params}
    assert having == set(SUPPORTED)


@pytest.mark.parametrize("name", SUPPORTED)
@pytest.mark.parametrize("reference", ["bottom", "top"])
def test_zero_bend_gives_the_flat_result(name, reference):
    f = field()
    uv, view = rays()
    flat = rk.trace(name, f, uv, view, scale=0.1, reference=reference)
    bent = rk.trace(name, f, uv, view, scale=0.1, reference=reference, silhouettes=True,
                    bend=np.zeros(uv.shape[0]))
    assert bent.valid.all()
    if name == "parallax":  # the quadratic's root, the same number in another form
        np.testing.assert_allclose(bent.t, flat.t, atol=1e-14)
    else:  # the same samples and arithmetic, to the bit
        assert np.array_equal(bent.t, flat.t)
    assert np.array_equal(bent.fetches, flat.fetches)


def test_the_option_off_ignores_the_bend():
    f = field()
    uv, view = rays()
    for name in SUPPORTED:
        a = rk.trace(name, f, uv, view, scale=0.1)
        b = rk.trace(name, f, uv, view, scale=0.1, bend=np.full(uv.shape[0], 5.0))
        assert np.array_equal(a.t, b.t) and b.valid.all()


@pytest.mark.parametrize("name", ["relief", "secant", "parallax", "iterative"])
@pytest.mark.parametrize("bend", [-0.8, 0.6])
def test_constant_field_root_on_the_bent_ray(name, bend):
    # h ≡ c: the visible point is where z(t) = t·V_h + q·(t_max − t)² comes down to s·c
    level, s = 0.37, 0.1
    f = rk.HeightField(np.full((8, 8), level))
    uv, view = rays(count=90, theta=(20.0, 45.0, 60.0))
    params = {"relief": {"binary_steps": 30},
              "secant": {"secant_steps": 30, "tolerance": 1e-9},
              "iterative": {"max_iterations": 400, "threshold": 1e-11}}.get(name, {})
    hits = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True,
                    bend=np.full(uv.shape[0], bend), **params)
    vh = view[:, 2]
    t_max = s / vh
    depth = s * (1 - float(np.float32(level)))  # the field stores float32
    tau = 2 * depth / (vh + np.sqrt(vh * vh - 4 * bend * depth))
    assert hits.valid.all()
    tolerance = {"parallax": 1e-12, "relief": 1e-7, "secant": 1e-8,
                 "iterative": 1e-9}[name]
    np.testing.assert_allclose(hits.t, t_max - tau, atol=tolerance)


@pytest.mark.parametrize("name", SUPPORTED)
def test_a_ray_that_turns_above_the_relief_misses(name):
    # h ≡ 0.2 and a bend so strong that the ray leaves through the top above the relief
    s = 0.1
    f = rk.HeightField(np.full((8, 8), 0.2))
    uv, view = rays(count=60, theta=(60.0,))
    vh = view[:, 2]
    bend = 1.01 * vh * vh / (4 * s * 0.8)  # the ray turns above z = 0.2·s
    hits = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True, bend=bend)
    if name in ("offset_limiting", "angle_offset"):
        # one step of g from the anchor: they cannot see that the ray turns before it
        t_lo = s / vh - vh / bend
        expected_miss = hits.t <= t_lo + 1e-15
        assert np.array_equal(~hits.valid, expected_miss)
        return
    if name == "iterative":
        # the paper's iteration creeps past the turning point: in 16 steps it stops there
        # unconverged; given the steps, it leaves the volume
        assert not hits.converged.any()
        longer = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True,
                          bend=bend, max_iterations=2000)
        assert not longer.valid.any()
        return
    assert not hits.valid.any()
    assert not hits.converged.any()
    t_lo = s / vh - vh / bend
    np.testing.assert_allclose(hits.t, t_lo, atol=1e-12)  # where the ray left the volume
    assert np.all(np.isfinite(hits.uv))


def test_a_ray_that_reaches_the_bottom_always_hits():
    f = field(seed=3)
    uv, view = rays(count=500, seed=4)
    vh = view[:, 2]
    s = 0.1
    bend = 0.9 * vh * vh / (4 * s)  # D > 0: every ray reaches the bottom of the volume
    for name in SEARCH:
        hits = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True,
                        bend=bend)
        assert hits.valid.all(), name
        t_lo = s / vh - 2 * s / (vh + np.sqrt(vh * vh - 4 * bend * s))
        assert np.all(hits.t >= t_lo - 1e-12)
        assert np.all(hits.t <= s / vh + 1e-12)


@pytest.mark.parametrize("name", SEARCH)
def test_fixed_loop_and_early_exit_agree_on_the_bent_ray(name):
    f = field(seed=5)
    uv, view = rays(count=400, seed=6)
    bend = np.random.default_rng(7).uniform(-2, 6, uv.shape[0])
    a = rk.trace(name, f, uv, view, scale=0.1, reference="top", silhouettes=True, bend=bend)
    b = rk.trace(name, f, uv, view, scale=0.1, reference="top", silhouettes=True, bend=bend,
                 early_exit=False)
    assert np.array_equal(a.valid, b.valid)
    np.testing.assert_allclose(a.t, b.t, atol=1e-15)
    assert (~a.valid).any() and a.valid.any()


def test_search_finds_the_nearest_crossing_of_the_bent_ray():
    # with many layers the point is under the surface, and the ray is above it all the way up
    f = field(seed=8, size=16)
    uv, view = rays(count=300, seed=9)
    bend = np.random.default_rng(10).uniform(0, 4, uv.shape[0])
    s = 0.1
    hits = rk.trace("relief", f, uv, view, scale=s, reference="top", silhouettes=True,
                    bend=bend, layers=512, binary_steps=20)
    keep = hits.valid
    assert keep.mean() > 0.3
    vh, q, v = view[keep, 2], bend[keep], view[keep]
    t_max = s / vh
    p0 = uv[keep] - t_max[:, None] * v[:, :2]
    t_lo = t_max - np.where(vh * vh >= 4 * q * s, 2 * s / (vh + np.sqrt(np.maximum(
        vh * vh - 4 * q * s, 0))), vh / q)

    def gap(t):
        return s * f.sample(p0 + t[:, None] * v[:, :2]) - (t * vh + q * (t_max - t) ** 2)

    found = hits.t[keep]
    assert np.all(gap(found) >= -1e-12)
    above = []
    for fraction in np.linspace(0.0, 1.0, 200):
        t = found + (t_max - t_lo) / 256 + fraction * (t_max - found)
        above.append(gap(np.minimum(t, t_max)) < 0)
    assert np.mean(above) > 0.995


#: every registered method without the option (cone, qdm, maxmip, iterative_robust, exact, ...)
UNSUPPORTED = [name for name in rk.methods() if name not in SUPPORTED]


def test_the_cone_and_pyramid_methods_are_among_the_unsupported():
    assert {"cone", "qdm", "maxmip", "iterative_robust", "exact"} <= set(UNSUPPORTED)


@pytest.mark.parametrize("name", UNSUPPORTED)
def test_unsupported_methods_say_so(name):
    f = field()
    uv, view = rays(count=4)
    with pytest.raises(ValueError, match="does not support silhouettes yet"):
        rk.trace(name, f, uv, view, scale=0.1, silhouettes=True)
    rk.trace(name, f, uv, view, scale=0.1, silhouettes=False)  # off is accepted


def test_off_is_dropped_beside_a_method_s_own_parameters():
    f = field()
    uv, view = rays(count=50)
    own = {"budget": 0.5, "overrelax": 1.1, "max_steps": 64, "refine_steps": 8,
           "threshold": 1e-5}
    plain = rk.trace("iterative_robust", f, uv, view, scale=0.1, **own)
    off = rk.trace("iterative_robust", f, uv, view, scale=0.1, silhouettes=False, **own)
    np.testing.assert_array_equal(off.t, plain.t)
    with pytest.raises(ValueError, match="does not support silhouettes yet"):
        rk.trace("iterative_robust", f, uv, view, scale=0.1, silhouettes=True, **own)


def test_bad_bend_is_an_error():
    f = field()
    uv, view = rays(count=4)
    with pytest.raises(ValueError, match="finite"):
        rk.trace("pom", f, uv, view, silhouettes=True, bend=[0, np.nan, 0, 0])
    with pytest.raises(ValueError, match="does not match"):
        rk.trace("pom", f, uv, view, silhouettes=True, bend=[0, 1])


def test_volume_exit_closed_form():
    from reliefkit.methods._silhouette import volume_exit

    vh, s = 0.5, 0.1
    t_max = s / vh
    t_lo, bottom = volume_exit.py_func(vh, s, t_max, 0.0)
    assert bottom and t_lo == 0.0
    t_lo, bottom = volume_exit.py_func(vh, s, t_max, 0.5)
    assert bottom and t_lo == pytest.approx(t_max - (vh - math.sqrt(vh * vh - 0.2)) / 1.0)
    t_lo, bottom = volume_exit.py_func(vh, s, t_max, 1.0)
    assert not bottom and t_lo == pytest.approx(t_max - vh)
