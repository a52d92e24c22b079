"""``cone``: relaxed cone stepping on the relaxed cone map, then bisection."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

import reliefkit as rk
from reliefkit.materials import conemap
from reliefkit.materials.maps import quantize
from reliefkit.methods.cone import cone_step


@pytest.fixture(autouse=True)
def _cone_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


def smooth_field(shape=(48, 48), sigma=2.0, seed=0):
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.standard_normal(shape), sigma, mode="wrap")
    return rk.HeightField((noise - noise.min()) / (noise.max() - noise.min()))


def grid(n):
    centres = (np.arange(n) + 0.5) / n
    return np.stack(np.meshgrid(centres, centres), axis=-1)


def test_step_rule():
    # δ = c·(z − h)/(c + r); no move on or under the surface
    assert cone_step(0.9, 0.5, 0.3, 0.1) == pytest.approx(0.9 - 0.3 * 0.4 / 0.4)
    assert cone_step(0.9, 0.5, 0.2, 0.6) == pytest.approx(0.9 - 0.2 * 0.4 / 0.8)
    assert cone_step(0.4, 0.5, 0.2, 0.6) == 0.4
    assert cone_step(0.5, 0.5, 0.2, 0.6) == 0.5


def test_precompute_is_reported():
    field = smooth_field(seed=1)
    hits = rk.trace("cone", field, grid(8), rk.view_vector(45.0), scale=0.1)
    assert hits.precompute is not None
    assert hits.precompute.name == "relaxed cone map"
    assert hits.precompute.nbytes == field.heights.size * 4
    cones, info = conemap.cone_map(field, "relaxed")  # the map traced with, cached on disk
    assert info.cached and cones.shape == field.shape


def test_fetch_and_iteration_counts():
    level = float(np.float32(0.25))
    field = rk.HeightField(np.full((8, 8), level))
    view = rk.view_vector(70.0)
    for steps in (1, 4, 15):
        for binary in (0, 3, 6):
            hits = rk.trace("cone", field, [0.2, 0.7], view, scale=0.1, cone_steps=steps,
                            binary_steps=binary)
            # flat ground is approached, never pierced: every step and bisection is made
            assert int(hits.fetches) == steps + binary == int(hits.iterations)
            assert not bool(hits.converged)
    # the top of the volume on the surface: one fetch, exact
    top = rk.HeightField(np.ones((4, 4)))
    hits = rk.trace("cone", top, [0.3, 0.3], view, scale=0.1)
    assert int(hits.fetches) == 1 and bool(hits.converged)
    assert float(hits.t) == pytest.approx(0.1 / view[2], rel=1e-15)


def test_pierced_rays_bracket_the_visible_crossing():
    field = smooth_field(seed=2)
    s = 0.1
    uv = grid(24)
    for theta in (40.0, 65.0, 80.0):
        view = rk.view_vector(theta, 20.0)
        hits = rk.trace("cone", field, uv, view, scale=s)
        stored = rk.HeightField(quantize(field.heights, "unorm16"))  # the map's 16-bit heights
        under = s * stored.sample(hits.uv) - hits.t * view[2]
        # where converged, the returned point is under the surface the map holds
        assert np.all(under[hits.converged] >= -1e-12)
        exact = rk.trace("exact", field, uv, view, scale=s)
        slack = 2e-3 / field.shape[1] / math.sin(math.radians(theta))
        # a relaxed cone step never passes two crossings: a ray that pierced the surface did so
        # at the visible crossing, so it stops in front of no other; a ray that did not pierce
        # is still in front of the visible crossing
        assert 0.05 < hits.converged.mean() < 0.95  # both kinds of ray are tested
        assert np.all(hits.t[hits.converged] <= exact.t[hits.converged] + slack)
        assert np.all(hits.t[~hits.converged] >= exact.t[~hits.converged] - slack)


def test_more_steps_converge():
    field = smooth_field(seed=3)
    s = 0.1
    uv = grid(24)
    view = rk.view_vector(60.0, 100.0)
    reference = rk.trace("pom", field, uv, view, scale=s, layers=1024)
    errors = []
    for steps in (2, 8, 32, 128):
        hits = rk.trace("cone", field, uv, view, scale=s, cone_steps=steps)
        errors.append(float(field.distance_texels(hits.uv, reference.uv).mean()))
    assert errors == sorted(errors, reverse=True)
    assert errors[-1] < 0.02 < errors[0]
