"""``qdm`` and ``maxmip``: the max-mip peers, against closed forms, ``exact`` and themselves."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

import reliefkit as rk
from reliefkit.evaluate.claims import fixed_layer_params
from reliefkit.materials.maxmip import level_shapes

PEERS = ("qdm", "maxmip")
REFINEMENT = rk.get("qdm").defaults()["refinement_steps"]


def grid(n, offset=0.0):
    centres = (np.arange(n) + 0.5) / n + offset
    return np.stack(np.meshgrid(centres, centres), axis=-1).reshape(-1, 2)


def gap(field, hits, view, s):
    """``f(t) = s·h(P(t)) − t·V_h`` at the found points (≥ 0: on or under the surface)."""
    return s * field.sample(hits.uv) - hits.t * view[2]


def cell_span(view, shape, t_max):
    """Bound on the t-extent of one cell along the ray (all of [0, t_max] when vertical)."""
    rows, cols = shape
    texels_per_t = math.hypot(view[0] * cols, view[1] * rows)
    return math.sqrt(2.0) / texels_per_t if texels_per_t > 0 else t_max


def smooth_field(shape=(48, 40), sigma=2.5, seed=0, addressing="wrap"):
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.standard_normal(shape), sigma, mode="wrap")
    return rk.HeightField((noise - noise.min()) / (noise.max() - noise.min()), addressing)


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize("theta", [0.0, 35.0, 70.0, 86.0])
@pytest.mark.parametrize("c", [0.0, 0.37, 1.0])
def test_constant_field(c, theta):
    field = rk.HeightField(np.full((16, 12), c))
    c = float(field.heights[0, 0])
    s = 0.08
    view = rk.view_vector(theta, 25.0)
    t_max, root = s / view[2], s * c / view[2]
    uv = np.random.default_rng(1).uniform(-1, 2, (200, 2))
    levels = len(level_shapes(field.shape))
    exact = rk.trace("maxmip", field, uv, view, scale=s)
    np.testing.assert_allclose(exact.t, root, rtol=0, atol=1e-12 * t_max)
    assert exact.converged.all()
    qdm = rk.trace("qdm", field, uv, view, scale=s)
    assert qdm.converged.all() and np.all(qdm.t <= root + 1e-15)
    assert np.all(root - qdm.t <= cell_span(view, field.shape, t_max) * 2.0**-REFINEMENT)
    if c in (0.0, 1.0) or theta == 0.0:
        # stored exactly (0, 1: 16-bit codes) or a vertical ray: the descent reads one node per
        # level from the top, down to the root's cell; maxmip then reads the patch in place of
        # the level-0 node, qdm reads level 0, tests the cell's exit and bisects
        assert np.all(exact.fetches == levels)
        assert np.all(qdm.fetches == levels + 1 + REFINEMENT)
        assert np.all(qdm.iterations == levels + REFINEMENT)
    np.testing.assert_array_equal(exact.fetches, exact.iterations)


def step_root(p0u, vu, vh, s, cols, edge, low, high):
    """The visible root on a field that steps from ``low`` (columns < edge) to ``high``: in
    shifted texel coordinates the bilinear height ramps over x ∈ [edge − 1, edge] (clamped)."""
    t_max = s / vh

    def f(t):
        x = (p0u + t * vu) * cols - 0.5
        return s * np.interp(x, [edge - 1, edge], [low, high]) - t * vh

    # f is linear between the breakpoints where x crosses edge − 1 and edge
    breaks = [t_max, 0.0]
    if vu != 0.0:
        for b in (edge - 1, edge):
            t = ((b + 0.5) / cols - p0u) / vu
            if 0.0 < t < t_max:
                breaks.append(t)
    breaks = sorted(set(breaks), reverse=True)
    for hi, lo in itertools.pairwise(breaks):
        f_hi, f_lo = f(hi), f(lo)
        if f_hi >= 0.0:
            return hi
        if f_lo >= 0.0:
            return hi + (lo - hi) * f_hi / (f_hi - f_lo)
    return 0.0


@pytest.mark.parametrize(("theta", "phi"), [(40.0, 0.0), (70.0, 180.0), (80.0, 200.0),
                                            (60.0, 15.0), (85.0, 180.0)])
def test_single_step(theta, phi):
    cols, edge, low, high = 32, 20, 0.2, 0.9
    heights = np.where(np.arange(cols) < edge, low, high)[None, :].repeat(8, axis=0)
    field = rk.HeightField(heights, "clamp")
    low, high = float(field.heights[0, 0]), float(field.heights[0, -1])
    s = 0.1
    view = rk.view_vector(theta, phi)
    rng = np.random.default_rng(2)
    uv = np.stack([rng.uniform(-0.2, 1.2, 300), rng.uniform(0, 1, 300)], axis=-1)
    t_max = s / view[2]
    roots = np.array([step_root(u, view[0], view[2], s, cols, edge, low, high) for u in uv[:, 0]])
    assert np.mean(np.abs(roots - s * low / view[2]) > 1e-9) > 0.2  # walls and tops are hit
    exact = rk.trace("maxmip", field, uv, view, scale=s)
    np.testing.assert_allclose(exact.t, roots, rtol=0, atol=1e-9 * t_max)
    qdm = rk.trace("qdm", field, uv, view, scale=s)
    # f is linear inside every cell here: the bracket holds the root, bisected; it is one cell,
    # or all of [0, t] where the ray ends beyond the clamped edges (the edge cells reach to
    # infinity there)
    assert qdm.converged.all()
    x = qdm.uv[:, 0] * cols - 0.5
    span = np.where((x < 0) | (x > cols - 1), t_max, cell_span(view, field.shape, t_max))
    assert np.all((qdm.t <= roots + 1e-12) & (roots - qdm.t <= span * 2.0**-REFINEMENT + 1e-12))


@pytest.mark.parametrize(("theta", "phi"), [(50.0, 30.0), (75.0, 210.0), (84.0, 120.0)])
def test_ramp(theta, phi):
    # h = A + B·x + C·y at the texel centres, clamped: bilinear filtering keeps it affine
    rows, cols, a, b, c = 32, 64, 0.25, 0.5, 0.25
    j, i = np.meshgrid(np.arange(cols), np.arange(rows))
    field = rk.HeightField(a + b * (j + 0.5) / cols + c * (i + 0.5) / rows, "clamp")
    s = 0.03
    view = rk.view_vector(theta, phi)
    reach = s * math.tan(math.radians(theta)) + 1.0 / rows
    uv = np.random.default_rng(3).uniform(reach, 1 - reach, (200, 2))
    slope = b * view[0] + c * view[1]
    roots = s * (a + b * uv[:, 0] + c * uv[:, 1]) / (view[2] - s * slope)
    t_max = s / view[2]
    exact = rk.trace("maxmip", field, uv, view, scale=s)
    np.testing.assert_allclose(exact.t, roots, rtol=0, atol=1e-9 * t_max)
    qdm = rk.trace("qdm", field, uv, view, scale=s)
    assert qdm.converged.all()
    bound = cell_span(view, field.shape, t_max) * 2.0**-REFINEMENT
    assert np.all(np.abs(qdm.t - roots) <= bound + 1e-12)


# ---------------------------------------------------------------- properties


@st.composite
def cases(draw):
    rows = draw(st.integers(1, 24))
    cols = draw(st.integers(1, 24))
    addressing = draw(st.sampled_from(("wrap", "clamp")))
    seed = draw(st.integers(0, 2**20))
    rng = np.random.default_rng(seed)
    heights = draw(st.sampled_from(("noise", "levels", "smooth")))
    if heights == "noise":
        h = rng.random((rows, cols))
    elif heights == "levels":
        h = rng.integers(0, 5, (rows, cols)) / 4.0
    else:
        h = ndimage.gaussian_filter(rng.random((rows, cols)), 1.5, mode="wrap")
        h = (h - h.min()) / max(h.max() - h.min(), 1e-9)
    field = rk.HeightField(np.clip(h, 0, 1), addressing)
    vh = draw(st.floats(0.02, 1.0))
    phi = draw(st.floats(0.0, 2 * np.pi))
    sin_theta = math.sqrt(max(0.0, 1.0 - vh * vh))
    view = np.array([sin_theta * math.cos(phi), sin_theta * math.sin(phi), vh])
    view /= np.linalg.norm(view)
    scale = draw(st.floats(0.01, 0.3))
    uv = rng.uniform(-1.5, 2.5, (24, 2))
    return field, uv, view, scale


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(case=cases(), cap=st.sampled_from((1, 3, 10, 40, 4096)))
def test_maxmip_finds_what_exact_finds(case, cap):
    field, uv, view, s = case
    t_max = s / view[2]
    hits = rk.trace("maxmip", field, uv, view, scale=s, max_iterations=cap)
    truth = rk.trace("exact", field, uv, view, scale=s)
    assert np.all(hits.fetches == hits.iterations) and np.all(hits.fetches <= cap)
    done = hits.converged
    # every skip is conservative: the first root it solves is the visible one
    np.testing.assert_allclose(hits.t[done], truth.t[done], rtol=0, atol=1e-9 * t_max)
    # stopped by the cap: still above the surface, and not past the visible crossing
    assert np.all(gap(field, hits, view, s)[~done] <= 1e-12)
    assert np.all(hits.t[~done] >= truth.t[~done] - 1e-12 * t_max)
    assert np.all(hits.fetches[~done] == cap)
    if cap == 4096:
        assert done.all()


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(case=cases(), cap=st.sampled_from((1, 4, 16, 64)))
def test_qdm_never_claims_a_point_in_front_of_the_surface(case, cap):
    field, uv, view, s = case
    t_max = s / view[2]
    hits = rk.trace("qdm", field, uv, view, scale=s, max_iterations=cap)
    truth = rk.trace("exact", field, uv, view, scale=s)
    done = hits.converged
    f = gap(field, hits, view, s)
    assert np.all(f[done] >= -1e-12)  # the bracket's point under the surface
    assert np.all(hits.t[done] <= truth.t[done] + 1e-12 * t_max)
    assert np.all(f[~done] <= 1e-12)  # the descent stopped above the surface
    assert np.all(hits.t[~done] >= truth.t[~done] - 1e-12 * t_max)
    assert np.all(hits.iterations <= cap + REFINEMENT)
    assert np.all(hits.fetches <= 2 * cap + REFINEMENT)
    assert np.all(hits.fetches[~done] >= cap) and np.all(hits.iterations[~done] == cap)


def test_a_larger_cap_only_finishes_more_rays():
    field = smooth_field(seed=4)
    uv = grid(24)
    view = rk.view_vector(78.0, 40.0)
    for name in PEERS:
        full = rk.trace(name, field, uv, view, scale=0.1, max_iterations=4096)
        assert full.converged.all()
        shares = []
        for cap in (4, 8, 16, 32, 64):
            hits = rk.trace(name, field, uv, view, scale=0.1, max_iterations=cap)
            # the walk with a cap is a prefix of the walk without: where it ended, it agrees
            np.testing.assert_array_equal(hits.t[hits.converged], full.t[hits.converged])
            np.testing.assert_array_equal(hits.fetches[hits.converged],
                                          full.fetches[hits.converged])
            shares.append(hits.converged.mean())
        assert shares == sorted(shares) and shares[0] < 0.5 < shares[-1]


def test_qdm_brackets_the_visible_root_on_smooth_relief():
    # crossings are missed only where a ray dips under a patch and leaves its cell above it
    field = smooth_field(seed=5)
    uv = grid(32)
    s = 0.1
    for theta in (30.0, 60.0, 80.0):
        view = rk.view_vector(theta, 70.0)
        t_max = s / view[2]
        hits = rk.trace("qdm", field, uv, view, scale=s)
        truth = rk.trace("exact", field, uv, view, scale=s)
        within = np.abs(hits.t - truth.t) <= cell_span(view, field.shape, t_max) * 2.0**-10
        assert hits.converged.all() and within.mean() >= 0.99


@pytest.mark.parametrize("name", PEERS)
def test_reference_plane_is_ignored(name):
    field = smooth_field(seed=6, addressing="clamp")
    s = 0.1
    view = rk.view_vector(65.0, 110.0)
    p0 = grid(10, offset=-0.1)
    t_max = s / view[2]
    results = [rk.trace(name, field, p0 + k * t_max * view[:2], view, scale=s, reference=ref)
               for ref, k in rk.methods.REFERENCE_PLANES.items()]
    for hits in results[1:]:
        np.testing.assert_allclose(hits.t, results[0].t, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(hits.fetches, results[0].fetches)


# ---------------------------------------------------------------- against exact, built-ins


@pytest.mark.parametrize("material", ["bricks", "fbm"])
def test_accuracy_on_built_in_materials(material):
    field = rk.materials.builtin(material, size=128).height
    uv = grid(64, offset=0.013)
    s = 0.1
    for theta in (45.0, 75.0, 85.0):
        view = rk.view_vector(theta, 30.0)
        truth = rk.trace("exact", field, uv, view, scale=s)
        maxmip = rk.trace("maxmip", field, uv, view, scale=s)
        assert maxmip.converged.all()
        assert field.distance_texels(maxmip.uv, truth.uv).max() < 1e-6
        # a traversal of the hierarchy costs less than exact's walk of cells
        assert maxmip.fetches.mean() < 4.0 * math.log2(field.shape[0]) + 8.0
        # at the published cap (64) the descent ends early on some grazing rays (measured: 5 % of
        # fbm's at 85°); where it finished, and everywhere at 256, it is within a texel
        qdm = rk.trace("qdm", field, uv, view, scale=s)
        off = field.distance_texels(qdm.uv, truth.uv) > 1.0
        assert np.mean(off & qdm.converged) <= 0.01 and qdm.converged.mean() >= 0.9
        qdm = rk.trace("qdm", field, uv, view, scale=s, max_iterations=256)
        off = field.distance_texels(qdm.uv, truth.uv) > 1.0
        assert np.mean(off) <= 0.01, f"{material} {theta}°: {np.mean(off)}"


def test_precompute_and_benchmark_parameters():
    field = smooth_field(seed=7)
    for name in PEERS:
        hits = rk.trace(name, field, grid(4), rk.view_vector(60.0), scale=0.1)
        assert hits.precompute is not None and hits.precompute.name == "max mip"
        sizes = level_shapes(field.shape)
        assert hits.precompute.nbytes == 2 * sum(r * c for r, c in sizes)
        assert fixed_layer_params(name, 17) == {"max_iterations": 17}
        param = next(p for p in rk.get(name).params if p.name == "max_iterations")
        assert (param.minimum, param.maximum) == (1, 4096)
    assert rk.get("qdm").defaults() == {"max_iterations": 64, "refinement_steps": 10,
                                        "silhouettes": False}
