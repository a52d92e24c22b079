"""Properties every registered method keeps on any height field and view (DESIGN §2–§3).

Finite results, ``t ∈ [0, t_max]``, ``uv = P0 + t·V_uv``, honest counts, and ``converged`` only
where the method's own stopping test holds — over random fields (constant 0 and 1, noise, steps,
non-square, 2×2; wrap and clamp), random views down to ``V_h = 1e-4`` and every reference plane.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reliefkit as rk
from reliefkit.methods import REFERENCE_PLANES, make_rays

SINGLE_STEP = {"flat", "normal", "parallax", "offset_limiting", "angle_offset"}
NO_FETCH = {"flat", "normal"}
FIELD_KINDS = ("zero", "one", "noise", "steps", "non-square", "2x2")


def build_field(kind: str, seed: int, addressing: str) -> rk.HeightField:
    rng = np.random.default_rng(seed)
    heights = {
        "zero": lambda: np.zeros((4, 4)),
        "one": lambda: np.ones((4, 4)),
        "noise": lambda: rng.random((16, 16)),
        # flat terraces with cliffs between them: blocks of 4×4 texels at random levels
        "steps": lambda: np.kron(rng.integers(0, 5, (4, 4)) / 4.0, np.ones((4, 4))),
        "non-square": lambda: rng.random((6, 20)),
        "2x2": lambda: rng.random((2, 2)),
    }[kind]()
    return rk.HeightField(heights, addressing)


@st.composite
def cases(draw):
    kind = draw(st.sampled_from(FIELD_KINDS))
    addressing = draw(st.sampled_from(("wrap", "clamp")))
    seed = draw(st.integers(0, 2**16))
    field = build_field(kind, seed, addressing)
    vh = draw(st.floats(1e-4, 1.0))
    phi = draw(st.floats(0.0, 2 * np.pi))
    sin_theta = np.sqrt(max(0.0, 1.0 - vh * vh))
    view = np.array([sin_theta * np.cos(phi), sin_theta * np.sin(phi), vh])
    view /= np.linalg.norm(view)
    scale = draw(st.floats(0.005, 0.3))
    reference = draw(st.sampled_from(tuple(REFERENCE_PLANES)))
    n = draw(st.integers(1, 24))
    uv = np.random.default_rng(seed + 1).uniform(-1.5, 2.5, (n, 2))
    return field, uv, view, scale, reference


def gap(field, hits, view, scale) -> np.ndarray:
    """``f(t) = s·h(P(t)) − t·V_h`` at the found points: ≥ 0 under the surface, 0 on it."""
    return scale * field.sample(hits.uv) - hits.t * view[2]


def bracket_within(field, hits, view, scale, width) -> np.ndarray:
    """Per ray: does f change sign from ≥ 0 to < 0 within ``width`` of t (in t units)?"""
    t_max = scale / view[2]
    offsets = np.linspace(-1.0, 1.0, 129) * width
    t = np.clip(hits.t[:, None] + offsets, 0.0, t_max)
    p0 = hits.uv - hits.t[:, None] * view[:2]
    f = scale * field.sample(p0[:, None, :] + t[..., None] * view[:2]) - t * view[2]
    under = f >= 0.0
    return under[:, :65].any(axis=1) & ~under[:, 64:].all(axis=1)


def own_residual_holds(name: str, field, hits, view, scale, params) -> np.ndarray:
    """Per ray: where ``converged`` is claimed, does the method's own stopping test hold?"""
    eps = 1e-9
    d = gap(field, hits, view, scale) / scale  # h − H, in units of s
    if name == "iterative":
        return np.abs(d) < params["threshold"] + eps  # |h(P) − H| < threshold
    if name == "secant":
        return np.abs(d) <= params["tolerance"] + eps  # its |Δh| ≤ tolerance (height units)
    if name == "cone":
        # a point under the surface of the map it reads, whose heights are 16-bit (half a code)
        return d >= -0.5 / 65535 - eps
    if name == "qdm":
        return d >= -eps  # a point under the surface was found
    if name == "steep":
        return d >= -eps  # the first sample under the surface
    if name == "iterative_robust":
        # on the surface of the map it reads (the landing's cell solved exactly; its heights
        # are 16-bit: half a code), or a bracket of 2·budget texels around the estimate (which
        # covers the whole of a ray that short)
        rows, cols = field.shape
        texels_per_t = np.hypot(view[0] * cols, view[1] * rows)
        width = 2 * params["budget"] / texels_per_t if texels_per_t > 0 else np.inf
        near = np.abs(d) <= 0.5 / 65535 + eps
        short = np.full(hits.shape, (scale / view[2]) <= width)
        return near | short | bracket_within(field, hits, view, scale,
                                             min(width, scale / view[2]) * (1 + 1e-6) + 1e-12)
    if name in {"exact", "maxmip"}:
        # on the surface, or at P0 (f(0) = s·h(P0) ≥ 0: the ray starts under or on it)
        return (np.abs(d) < 1e-6) | ((hits.t == 0.0) & (d >= 0.0))
    # single-step methods and pom/relief: their one test is the search itself (DESIGN §3)
    return np.ones(hits.shape, dtype=bool)


#: methods whose ``converged`` may be false (their own stopping test can fail)
MAY_NOT_CONVERGE = {"iterative", "iterative_robust", "secant", "cone", "qdm", "maxmip"}


def check(name, field, uv, view, scale, reference):
    method = rk.get(name)
    params = method.defaults()
    before = field.fetches
    hits = rk.trace(name, field, uv, view, scale=scale, reference=reference)
    assert field.fetches - before == int(hits.fetches.sum())

    rays = make_rays(uv, view, scale, reference)
    t_max = scale / view[2]
    assert np.all(np.isfinite(hits.t)) and np.all(np.isfinite(hits.uv))
    slack = 1e-12 * t_max
    assert np.all(hits.t >= -slack), f"t < 0: {hits.t.min()}"
    assert np.all(hits.t <= t_max + slack), f"t > t_max: {hits.t.max()} > {t_max}"
    np.testing.assert_allclose(hits.uv, rays.p0 + hits.t[:, None] * view[:2], rtol=0,
                               atol=1e-12 * max(1.0, t_max))
    assert np.all(hits.fetches >= 0)
    assert np.all(hits.iterations >= 1)
    assert hits.valid.all()  # a tiling plane cuts nothing off
    if name in NO_FETCH:
        assert np.all(hits.fetches == 0)
        np.testing.assert_allclose(hits.t, REFERENCE_PLANES[reference] * t_max, rtol=1e-15)
    if name in SINGLE_STEP:
        assert np.all(hits.iterations == 1) and hits.converged.all()
        assert np.all(hits.fetches <= 1)
    if name == "iterative":
        np.testing.assert_array_equal(hits.fetches, hits.iterations)
        assert np.all(hits.iterations <= params["max_iterations"])
        assert np.all(hits.converged | (hits.iterations == params["max_iterations"]))
    if name not in MAY_NOT_CONVERGE:
        assert hits.converged.all(), f"{name}: a single-step or search method always converges"
    if name in {"steep", "relief"}:
        # both return the sample under the surface that ends their search (never in front)
        assert np.all(gap(field, hits, view, scale) >= -1e-12 * scale)
    ok = own_residual_holds(name, field, hits, view, scale, params)
    bad = hits.converged & ~ok
    assert not bad.any(), f"{name}: converged without meeting its test at {np.flatnonzero(bad)}"


@pytest.mark.parametrize("name", rk.methods())
@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(case=cases())
def test_invariants(name, case):
    check(name, *case)


@pytest.mark.parametrize("name", rk.methods())
@pytest.mark.parametrize("kind", FIELD_KINDS)
@pytest.mark.parametrize("vh", [1e-4, 0.5, 1.0])
def test_invariants_on_every_field_kind_at_the_extremes(name, kind, vh):
    # the same checks on a fixed grid of the corners hypothesis may not visit
    for addressing in ("wrap", "clamp"):
        field = build_field(kind, 99, addressing)
        sin_theta = np.sqrt(1.0 - vh * vh)
        view = np.array([sin_theta * np.cos(0.7), sin_theta * np.sin(0.7), vh])
        uv = np.random.default_rng(3).uniform(-1, 2, (16, 2))
        for reference in REFERENCE_PLANES:
            check(name, field, uv, view, 0.1, reference)
