"""The silhouettes option: the bent ray, the shared volume-exit test, misses, closed forms."""

import math

import numpy as np
import pytest

import reliefkit as rk
from reliefkit.methods._silhouette import SILHOUETTES

SUPPORTED = ("steep", "pom", "relief", "secant", "iterative", "parallax", "offset_limiting",
             "angle_offset", "cone", "qdm", "maxmip", "iterative_robust")
SEARCH = ("steep", "pom", "relief", "secant")
#: methods that bracket the crossing (a search, a march or a walk from the top of the volume)
BRACKETING = (*SEARCH, "cone", "qdm", "maxmip", "iterative_robust")
#: methods that read the height from their 16-bit RG cone map
CONE_MAPS = ("cone", "iterative_robust")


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


@pytest.mark.parametrize("name", ["relief", "secant", "parallax", "iterative", "cone", "qdm",
                                  "maxmip", "iterative_robust"])
@pytest.mark.parametrize("bend", [-0.8, 0.6])
def test_constant_field_root_on_the_bent_ray(name, bend):
    # h ≡ c: the visible point is where z(t) = t·V_h + q·(t_max − t)² comes down to s·c
    level, s = 0.37, 0.1
    f = rk.HeightField(np.full((8, 8), level))
    uv, view = rays(count=90, theta=(20.0, 45.0, 60.0))
    params = {"relief": {"binary_steps": 30},
              "secant": {"secant_steps": 30, "tolerance": 1e-9},
              "iterative": {"max_iterations": 400, "threshold": 1e-11},
              "cone": {"cone_steps": 60, "binary_steps": 40},
              "qdm": {"refinement_steps": 50},
              "iterative_robust": {"budget": 1e-9}}.get(name, {})
    hits = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True,
                    bend=np.full(uv.shape[0], bend), **params)
    vh = view[:, 2]
    t_max = s / vh
    stored = float(np.float32(level))  # the field stores float32
    if name in CONE_MAPS:  # the height channel of the 16-bit cone map, as the method reads it
        texture = rk.methods.registry.prepared_data(rk.get(name), f, rk.get(name).defaults())[0]
        stored = float(np.asarray(texture[0] if name == "iterative_robust" else texture)
                       [0, 0, 0])
    depth = s * (1 - stored)
    tau = 2 * depth / (vh + np.sqrt(vh * vh - 4 * bend * depth))
    assert hits.valid.all()
    tolerance = {"parallax": 1e-12, "relief": 1e-7, "secant": 1e-8, "iterative": 1e-9,
                 "cone": 1e-11, "qdm": 1e-13, "maxmip": 1e-13,
                 "iterative_robust": 1e-11}[name]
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
    if name in ("iterative", "cone"):
        # the paper's iteration and the relaxed cone march creep past the turning point (the
        # gap is small there): in their 16 / 15 steps they stop unconverged; given the steps,
        # they leave the volume
        assert not hits.converged.any()
        more = {"iterative": {"max_iterations": 2000}, "cone": {"cone_steps": 2000}}[name]
        longer = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True,
                          bend=bend, **more)
        assert not longer.valid.any()
        if name == "cone":
            np.testing.assert_allclose(longer.t, s / vh - vh / bend, atol=1e-12)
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
    for name in BRACKETING:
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


def bent_truth(f, uv, view, bend, s, samples=4096):
    """Dense samples of the bent ray over [t_lo, t_max] (reference plane ``top``): the largest
    sampled t under the surface, or NaN where none is (a miss)."""
    vh = view[:, 2]
    t_max = s / vh
    disc = vh * vh - 4 * bend * s
    bottom = disc >= 0
    t_lo = t_max - np.where(bottom, 2 * s / (vh + np.sqrt(np.maximum(disc, 0))), vh / bend)
    p0 = uv - t_max[:, None] * view[:, :2]
    fraction = np.linspace(1.0, 0.0, samples + 1)
    t = t_lo[:, None] + fraction[None, :] * (t_max - t_lo)[:, None]
    points = p0[:, None, :] + t[..., None] * view[:, None, :2]
    z = t * vh[:, None] + bend[:, None] * (t_max[:, None] - t) ** 2
    z[:, -1] = np.where(bottom, 0.0, z[:, -1])  # the bottom of the volume: under the surface
    under = s * f.sample(points.reshape(-1, 2)).reshape(t.shape) - z >= 0
    first = np.argmax(under, axis=1)
    found = under[np.arange(t.shape[0]), first]
    return np.where(found, t[np.arange(t.shape[0]), first], np.nan), (t_max - t_lo) / samples


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_maxmip_finds_the_visible_crossing_of_the_bent_ray(sign):
    # maxmip's skips are conservative and its cells are solved exactly: its hits and misses are
    # those of a dense march of the bent ray, concave (sign −1) and convex (+1)
    f = field(seed=12, size=16)
    uv, view = rays(count=400, seed=13)
    s = 0.1
    bend = sign * np.random.default_rng(14).uniform(0.0, 4.0, uv.shape[0])
    hits = rk.trace("maxmip", f, uv, view, scale=s, reference="top", silhouettes=True,
                    bend=bend)
    truth, spacing = bent_truth(f, uv, view, bend, s)
    assert np.array_equal(hits.valid, np.isfinite(truth))
    if sign > 0:
        assert 0.1 < (~hits.valid).mean() < 0.9
    keep = hits.valid
    # the dense march finds the first sample under the surface: within one spacing below
    assert np.all(hits.t[keep] >= truth[keep] - 1e-12)
    assert np.all(hits.t[keep] <= truth[keep] + spacing[keep] + 1e-12)


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_iterative_robust_stays_safe_on_the_bent_ray(sign):
    # every step is conservative for the bent ray (convex: the flat cone step; concave: the
    # root of the faster fall; the checks take a line under the bent ray), so it finds
    # maxmip's crossing within its budget and misses where maxmip misses
    f = rk.materials.builtin("bricks", size=32).height
    uv, view = rays(count=1500, theta=(30.0, 60.0, 75.0, 85.0), seed=15)
    s = 0.08
    bend = sign * np.random.default_rng(16).uniform(0.0, 3.0, uv.shape[0])
    truth = rk.trace("maxmip", f, uv, view, scale=s, reference="top", silhouettes=True,
                     bend=bend)
    for budget in (0.5, 1.0):
        hits = rk.trace("iterative_robust", f, uv, view, scale=s, reference="top",
                        silhouettes=True, bend=bend, budget=budget)
        assert np.mean(hits.valid == truth.valid) >= 0.995
        both = hits.valid & truth.valid
        error = f.distance_texels(hits.uv[both], truth.uv[both])
        assert np.mean(error <= 2 * budget) >= 0.99, f"budget {budget}: max {error.max():.3g}"
        assert hits.converged[hits.valid].mean() >= 0.99


@pytest.mark.parametrize("name", ["cone", "qdm"])
def test_the_peers_find_the_crossing_of_the_bent_ray(name):
    # relaxed cones and the max-mip descent, given the steps, agree with maxmip's exact walk
    f = field(seed=17, size=16)
    uv, view = rays(count=400, theta=(30.0, 60.0), seed=18)
    s = 0.1
    bend = np.random.default_rng(19).uniform(-2.0, 4.0, uv.shape[0])
    params = {"cone": {"cone_steps": 400, "binary_steps": 20}, "qdm": {}}[name]
    truth = rk.trace("maxmip", f, uv, view, scale=s, reference="top", silhouettes=True,
                     bend=bend)
    hits = rk.trace(name, f, uv, view, scale=s, reference="top", silhouettes=True, bend=bend,
                    **params)
    assert np.mean(hits.valid == truth.valid) >= 0.98
    both = hits.valid & truth.valid
    assert np.mean(f.distance_texels(hits.uv[both], truth.uv[both]) <= 0.1) >= 0.95


#: every registered method without the option: the flat ground truth and the two with no ray
UNSUPPORTED = [name for name in rk.methods() if name not in SUPPORTED]


def test_only_the_truth_and_the_rayless_methods_lack_the_option():
    assert set(UNSUPPORTED) == {"exact", "flat", "normal"}


@pytest.mark.parametrize("name", UNSUPPORTED)
def test_unsupported_methods_say_so(name):
    f = field()
    uv, view = rays(count=4)
    message = "does not support silhouettes: it is the ground truth of a flat surface" \
        if name == "exact" else "does not support silhouettes yet"
    with pytest.raises(ValueError, match=message):
        rk.trace(name, f, uv, view, scale=0.1, silhouettes=True)
    rk.trace(name, f, uv, view, scale=0.1, silhouettes=False)  # off is accepted
    # on a curved surface too: the option is never on by default for them
    assert "silhouettes" not in rk.get(name).resolve({}, curved=True)


def test_off_is_dropped_beside_a_method_s_own_parameters():
    f = field()
    uv, view = rays(count=50)
    own = {"pyramid": False}
    plain = rk.trace("exact", f, uv, view, scale=0.1, **own)
    off = rk.trace("exact", f, uv, view, scale=0.1, silhouettes=False, **own)
    np.testing.assert_array_equal(off.t, plain.t)
    with pytest.raises(ValueError, match="does not support silhouettes"):
        rk.trace("exact", f, uv, view, scale=0.1, silhouettes=True, **own)


def test_iterative_robust_has_silhouettes_on_by_default_on_curved_surfaces_only():
    spec = rk.get("iterative_robust")
    assert spec.resolve({})["silhouettes"] is False  # the plane, and rk.trace
    assert spec.resolve({}, curved=True)["silhouettes"] is True
    assert spec.resolve({"silhouettes": "false"}, curved=True)["silhouettes"] is False
    assert spec.defaults(curved=True)["silhouettes"] is True
    # every peer stays as published on a curved surface too
    for name in SUPPORTED:
        if name != "iterative_robust":
            assert rk.get(name).resolve({}, curved=True)["silhouettes"] is False, name


def test_the_option_does_not_rebuild_precomputed_data():
    f = field(seed=11)
    uv, view = rays(count=20)
    rk.trace("cone", f, uv, view, scale=0.1)
    assert rk.methods.is_prepared("cone", f, silhouettes=True)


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
