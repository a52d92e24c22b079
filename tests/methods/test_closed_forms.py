"""Every registered method on relief whose visible point is known in closed form.

Three cases (DESIGN §2 conventions): a constant height, a tilted plane (clamped affine heights,
which bilinear filtering reproduces exactly) and normal incidence. Where the height along the ray
is linear in t, ``f(t) = s·h(P(t)) − t·V_h`` is linear and its one root is the visible point; the
paper's iteration ``t ← t + f(t)`` then shrinks the error by exactly ``1 + f'`` per step, which
on a constant height is the paper's ``1 − V_h`` (its analysis of flat ground).
"""

from __future__ import annotations

import numpy as np
import pytest

import reliefkit as rk
from reliefkit.methods import make_rays

REFERENCES = ("bottom", "top", "middle")
NO_OFFSET = {"flat", "normal"}


def coarsest_layers(defaults: dict) -> int:
    """The fewest layers a linear search takes at these defaults (fixed, or n_min at V_h = 1)."""
    return defaults["layers"] if defaults.get("layers", 0) > 0 else defaults["n_min"]


def linear_resolution(name: str, view: np.ndarray, s: float, shape: tuple[int, int]) -> float:
    """Bound on ``|t − t*|`` for ``name`` at its defaults when f(t) is linear in t.

    Single-step methods other than Kaneko's are not exact off normal incidence and are tested
    by their formulas in test_reference.py; these bounds are for the methods that search.
    """
    defaults = rk.get(name).defaults()
    t_max = s / view[2]
    rows, cols = shape
    texels_per_t = np.hypot(view[0] * cols, view[1] * rows)  # uv travel per unit t, in texels
    # a bound of so many texels along the ray, in t (none at normal incidence: uv does not move)
    texels = (lambda n: n / texels_per_t) if texels_per_t > 0 else (lambda n: 0.0)
    if name == "steep":
        # the first of n layers under the surface: at most one layer below the root
        return t_max / coarsest_layers(defaults)
    if name in {"pom", "secant"}:
        # interpolating between the bracketing samples is exact on a line (secant takes at
        # least one step whenever the top sample is above the surface)
        return 1e-9 * t_max
    if name == "relief":
        return t_max / (coarsest_layers(defaults) * 2 ** defaults["binary_steps"])
    if name == "cone":
        return t_max * 2.0 ** -defaults["binary_steps"]  # bisections of a cone step (≤ t_max)
    if name == "iterative_robust":
        # the landing's cell is solved exactly; a longer step that lands under the surface
        # brackets the crossing within 2·budget texels; a ray that short takes one step; all of
        # it on heights rounded to 16 bits (half a code: t_max·0.5/65535)
        return max(1e-9 * t_max, texels(2 * defaults["budget"])) + t_max * 0.5 / 65535
    if name in {"exact", "maxmip"}:
        # DESIGN §5: to 1e-3 texel (maxmip solves the same per-cell quadratic)
        return max(1e-9 * t_max, texels(1e-3))
    if name == "qdm":
        # bisections of the one cell that brackets the root (all of [0, t_max] when vertical);
        # a cell spans at most √2 texels along the ray
        span = texels(np.sqrt(2.0)) if texels_per_t > 0 else t_max
        return span * 2.0 ** -defaults["refinement_steps"]
    if name == "iterative":
        return 1e-9 * t_max  # used only at normal incidence, where two steps are exact
    # a later method: at least as fine as the coarsest linear search here (8 layers)
    return t_max / 8.0


def search_methods() -> list[str]:
    return [name for name in rk.methods() if not rk.get(name).local]


def make_rays_p0(uv_mesh, view, scale, reference):
    return make_rays(uv_mesh, view, scale, reference).p0


# ---------------------------------------------------------------- constant height
CONSTANTS = (0.0, 0.3, 0.75, 1.0)


@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 85.0])
@pytest.mark.parametrize("c", CONSTANTS)
def test_constant_height_parallax_is_exact(c, theta, reference):
    field = rk.HeightField(np.full((8, 8), c))
    c = float(field.heights[0, 0])  # as stored: float32
    s = 0.1
    view = rk.view_vector(theta, 30.0)
    uv = np.random.default_rng(0).uniform(-1, 2, (64, 2))
    hits = rk.trace("parallax", field, uv, view, scale=s, reference=reference)
    np.testing.assert_allclose(hits.t, s * c / view[2], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("theta", [20.0, 45.0, 60.0, 80.0])
@pytest.mark.parametrize("c", [0.2, 0.9])
def test_constant_height_iterative_error_shrinks_by_one_minus_vh(c, theta, reference):
    field = rk.HeightField(np.full((4, 4), c))
    c = float(field.heights[0, 0])
    s = 0.08
    view = rk.view_vector(theta, 120.0)
    vh = view[2]
    t_star, t_max = s * c / vh, s / vh
    t_ref = rk.methods.REFERENCE_PLANES[reference] * t_max
    uv = np.random.default_rng(1).uniform(0, 1, (16, 2))
    for k in range(1, 9):
        # threshold 0: the stopping test never fires, so exactly k steps are taken
        hits = rk.trace("iterative", field, uv, view, scale=s, reference=reference,
                        max_iterations=k, threshold=0.0)
        expected = t_star - (t_star - t_ref) * (1.0 - vh) ** k
        np.testing.assert_allclose(hits.t, expected, rtol=0, atol=1e-12 * t_max)
        assert np.all(hits.fetches == k) and np.all(hits.iterations == k)
        assert not hits.converged.any()


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 80.0])
@pytest.mark.parametrize("c", CONSTANTS)
def test_constant_height_search_methods(c, theta):
    field = rk.HeightField(np.full((8, 8), c))
    c = float(field.heights[0, 0])
    s = 0.05
    view = rk.view_vector(theta, 30.0)
    t_star = s * c / view[2]
    uv = np.random.default_rng(2).uniform(0, 1, (64, 2))
    for name in search_methods():
        hits = rk.trace(name, field, uv, view, scale=s)
        tol = linear_resolution(name, view, s, field.shape) + 1e-12
        err = np.abs(hits.t - t_star)
        assert err.max() <= tol, f"{name}: |t − t*| = {err.max():.3g} > {tol:.3g}"
        if name == "steep":
            assert np.all(hits.t <= t_star + 1e-12), "steep stops at the first layer below"


# ---------------------------------------------------------------- tilted plane
# h = A + B·u + C·v in [0.25, 1]; at the texel centres these are multiples of 1/256, which
# float32 stores exactly, so the stored texture is the plane itself
A, B, C = 0.25, 0.5, 0.25
COLS, ROWS = 64, 32


def tilted_field() -> rk.HeightField:
    j, i = np.meshgrid(np.arange(COLS), np.arange(ROWS))
    heights = A + B * (j + 0.5) / COLS + C * (i + 0.5) / ROWS
    # Bilinear filtering reproduces an affine function; clamp keeps it affine inside the
    # texel-centre rectangle, where every ray below stays.
    return rk.HeightField(heights, "clamp")


def tilted_rays(theta: float, phi: float, s: float, n: int = 64):
    view = rk.view_vector(theta, phi)
    reach = s * np.tan(np.radians(theta))  # horizontal length of the ray inside the volume
    margin = 0.5 / min(COLS, ROWS) + reach + 1e-3
    uv = np.random.default_rng(3).uniform(margin, 1 - margin, (n, 2))
    slope = B * view[0] + C * view[1]  # dh/dt along the ray, per unit of t
    t_star = s * (A + B * uv[:, 0] + C * uv[:, 1]) / (view[2] - s * slope)
    return uv, view, t_star, slope


TILTS = [(0.0, 30.0, 0.1), (30.0, 30.0, 0.1), (45.0, 210.0, 0.1), (60.0, 30.0, 0.05),
         (60.0, 210.0, 0.05), (75.0, 120.0, 0.03)]


@pytest.mark.parametrize(("theta", "phi", "s"), TILTS)
def test_tilted_plane_search_methods(theta, phi, s):
    field = tilted_field()
    uv, view, t_star, _ = tilted_rays(theta, phi, s)
    t_max = s / view[2]
    # the construction: the root lies inside the volume, where the heights are affine
    assert np.all((t_star > 0) & (t_star < t_max))
    for name in search_methods():
        for reference in REFERENCES:
            uv_mesh = uv + rk.methods.REFERENCE_PLANES[reference] * t_max * view[:2]
            hits = rk.trace(name, field, uv_mesh, view, scale=s, reference=reference)
            tol = linear_resolution(name, view, s, field.shape) + 1e-12
            err = np.abs(hits.t - t_star)
            assert err.max() <= tol, f"{name}/{reference}: |t − t*| = {err.max():.3g}"


@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize(("theta", "phi", "s"), TILTS[1:])
def test_tilted_plane_iterative_error_ratio(theta, phi, s, reference):
    field = tilted_field()
    uv, view, t_star, slope = tilted_rays(theta, phi, s, n=16)
    t_max = s / view[2]
    t_ref = rk.methods.REFERENCE_PLANES[reference] * t_max
    uv_mesh = uv + t_ref * view[:2]
    ratio = 1.0 - view[2] + s * slope  # 1 + f'(t)
    assert abs(ratio) < 1.0  # the root attracts: the paper's condition V_h − 2 < s·h' < V_h
    for k in range(1, 7):
        hits = rk.trace("iterative", field, uv_mesh, view, scale=s, reference=reference,
                        max_iterations=k, threshold=0.0)
        expected = t_star - (t_star - t_ref) * ratio**k
        np.testing.assert_allclose(hits.t, expected, rtol=0, atol=1e-9 * t_max)
    # and at its defaults it converges onto the root
    hits = rk.trace("iterative", field, uv_mesh, view, scale=s, reference=reference,
                    max_iterations=200)
    assert hits.converged.all()
    # |d| < 1e-4 (units of s) bounds the error by 1e-4·s/|f'| in t
    np.testing.assert_allclose(hits.t, t_star, rtol=0, atol=1e-4 * s / (1 - ratio))


# ---------------------------------------------------------------- normal incidence
@pytest.mark.parametrize("addressing", ["wrap", "clamp"])
@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("name", rk.methods())
def test_normal_incidence(name, reference, addressing):
    rng = np.random.default_rng(4)
    field = rk.HeightField(rng.random((32, 32)), addressing)
    s = 0.1
    view = np.array([0.0, 0.0, 1.0])
    uv = rng.uniform(-0.5, 1.5, (256, 2))
    hits = rk.trace(name, field, uv, view, scale=s, reference=reference)
    np.testing.assert_array_equal(hits.uv, uv)  # a vertical ray does not move in uv
    t_ref = rk.methods.REFERENCE_PLANES[reference] * s
    if name in NO_OFFSET:
        np.testing.assert_allclose(hits.t, t_ref, rtol=0, atol=1e-15)
        assert np.all(hits.fetches == 0)
        return
    t_star = s * field.sample(uv)
    err = hits.t - t_star
    if rk.get(name).local and name != "iterative":
        np.testing.assert_allclose(hits.t, t_star, rtol=0, atol=1e-15)
        assert np.all(hits.fetches == 1)
        return
    if name == "iterative":
        # step 1 lands on the surface (offset limiting), step 2 measures d = 0 — unless the
        # anchor is already within the threshold (1e-4 in units of s) and step 1 stops there
        assert hits.converged.all()
        assert np.all(hits.iterations <= 2)
        two = hits.iterations == 2
        np.testing.assert_allclose(hits.t[two], t_star[two], rtol=0, atol=1e-15)
        assert np.all(np.abs(err[~two]) < 1e-4 * s)
        np.testing.assert_array_equal(~two, np.abs(t_star - t_ref) < 1e-4 * s)
        return
    tol = linear_resolution(name, view, s, field.shape) + 1e-12
    assert np.abs(err).max() <= tol, f"{name}: |t − s·h(P0)| = {np.abs(err).max():.3g}"
    if name == "steep":
        assert np.all(err <= 1e-12)
        # a vertical ray sees one height: steep stops on a layer, the first at or below it
        layers = coarsest_layers(rk.get(name).defaults())
        k = (s - hits.t) / (s / layers)
        np.testing.assert_allclose(k, np.round(k), atol=1e-9)
