"""DESIGN §4's accuracy claim for ``iterative_robust``, pinned on a photographed material.

At 85° on the gravel photograph (relief at the texel scale, the hardest built-in), on rays one
texel apart, at most 1 % of rays may land more than 1 texel from the exact hit; the engines'
default (``pom``, 8–32 layers) does not come close, so the check can fail.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reliefkit as rk
from reliefkit.evaluate.cost import WarpBench


@pytest.fixture(scope="module")
def bench():
    field = rk.materials.builtin("gravel_photo", size=256).height
    return WarpBench(field, patches=2, side=32)


@pytest.mark.parametrize(("scale", "mean", "block_max"), [(0.05, 17.0, 30.0), (0.1, 20.0, 37.0)])
def test_steps_in_the_cone_of_the_corner_ahead_cost_less_at_grazing(bench, scale, mean,
                                                                     block_max):
    # where cones span a texel or two, the own cone of the cell's corner the ray heads for
    # carries a step up to a texel further than the point's (measured at 85°: 14.7 mean and
    # 25.8 block-max fetches at s = 0.05, 17.1 and 31.6 at s = 0.1; 23.2 and 38.7, 28.2 and
    # 49.4 with the point's cone alone, read bilinearly from each texel's 3×3 minimum)
    own = bench.measure("iterative_robust", 85.0, scale)
    assert own.fetches_mean < mean and own.fetches_block_max < block_max
    assert own.share_over <= 0.001


@settings(max_examples=200, deadline=None)
@given(g=st.floats(0.001, 0.999), gap=st.floats(1e-3, 1.0), wu=st.floats(-0.01, 0.01),
       wv=st.floats(-0.01, 0.01), phi=st.floats(0.0, 2 * np.pi), r=st.floats(1e-3, 2.0))
def test_the_corner_step_ends_where_the_ray_leaves_the_corners_cone(g, gap, wu, wv, phi, r):
    # the ray from the point (offset w from the corner, gap above it) goes down at r uv per unit
    # of H; the step's drop is where it leaves the corner's cone, inside all the way before;
    # none where the point is not inside
    from reliefkit.methods.iterative_robust import _corner_drop

    c = g / (1.0 - g)
    m = r * np.array([np.cos(phi), np.sin(phi)])
    w = np.array([wu, wv])
    drop = _corner_drop(g, gap, wu, wv, m[0], m[1], r)
    if np.hypot(wu, wv) >= c * gap:
        assert drop == 0.0
        return
    assert 0.0 < drop <= gap * (1 + 1e-9)

    def inside(delta):
        return np.linalg.norm(w[None, :] - delta[:, None] * m[None, :], axis=1) <= \
            c * (gap - delta) * (1 + 1e-9)

    assert np.all(inside(np.linspace(0.0, drop, 50)[:-1]))
    # and out of it just past the drop (a millionth of the gap: where the ray passes close by
    # the apex, the two roots nearly meet and the drop is known to about that)
    past = drop + 1e-6 * gap
    assert past >= gap or not inside(np.array([past]))[0]


@pytest.mark.parametrize("scale", [0.05, 0.1])
def test_accuracy_at_grazing_on_a_photograph(bench, scale):
    own = bench.measure("iterative_robust", 85.0, scale)
    assert own.share_over <= 0.01, f"{100 * own.share_over:.2f} % of rays > 1 texel"
    pom = bench.measure("pom", 85.0, scale)
    assert pom.share_over > 0.2  # measured: about half the rays
    # every lane of a block waits for its slowest: the block maximum is at least the mean
    assert own.fetches_max >= own.fetches_block_max >= own.fetches_mean


def test_the_budget_trades_accuracy_for_cost():
    # on a smooth map, where a longer shortest step passes little (measured at 60°, s = 0.05:
    # 5.1 block-max fetches and no ray over 1 texel at budget 0.5; 3.2 and 1.9 % at budget 4)
    bench = WarpBench(rk.materials.builtin("fbm", size=256).height, patches=2, side=32)
    tight = bench.measure("iterative_robust", 60.0, 0.05, budget=0.5)
    loose = bench.measure("iterative_robust", 60.0, 0.05, budget=4.0)
    assert loose.fetches_block_max < 0.8 * tight.fetches_block_max
    assert loose.share_over > tight.share_over


@pytest.mark.parametrize("theta", [45.0, 70.0, 85.0])
def test_a_kept_part_is_solved_before_what_the_descent_found_past_it(theta):
    # the photographed bricks' mortar edges make uncovered parts that hold the visible crossing
    # (the descent keeps them and goes on past them); their solve must win, or the hit lands
    # on a crossing behind the visible one (measured: every ray within 0.8 texel of exact)
    field = rk.materials.builtin("brick_photo", size=256).height
    bench = WarpBench(field, patches=2, side=32)
    view = rk.view_vector(theta, bench.phi)
    own = rk.trace("iterative_robust", field, bench.uv, view, scale=0.1,
                   reference=bench.reference)
    truth = rk.trace("exact", field, bench.uv, view, scale=0.1, reference=bench.reference)
    behind = (own.t < truth.t) & (field.distance_texels(own.uv, truth.uv) > 1.0)
    assert not behind.any(), f"{behind.mean():.2%} of rays past the visible crossing"


@settings(max_examples=300, deadline=None)
@given(c=st.integers(-4, 12), velocity=st.floats(-2.0, 2.0).filter(lambda v: abs(v) > 1e-3),
       p0=st.floats(-1.0, 2.0), wrap=st.booleans())
def test_the_cells_a_step_lands_in_are_the_walks_cells(c, velocity, p0, wrap):
    # the boundaries a step is placed by (the far side of the cell that holds the cone's
    # boundary, the entry of a longer step's cell) are the exact walk's, clamped edges included
    from reliefkit.methods._walk import _axis_step, _clamp_cell, _entry_t, _exit_t
    from reliefkit.methods.iterative_robust import _cell_entry, _cell_exit

    n = 10
    step = _axis_step(velocity, n, 1.0)
    cell = _clamp_cell(c, n, wrap)
    k, o = 1.0 / (n * velocity), p0 / velocity
    walk_exit = _exit_t(cell, step, n, wrap, p0, velocity)
    own_exit = _cell_exit(cell, step, n, wrap, k, o)
    if walk_exit == -1.0:  # the walk's "never"
        assert own_exit == -np.inf
    else:
        assert own_exit == pytest.approx(walk_exit, rel=1e-12, abs=1e-12)
    walk_entry = _entry_t(cell, step, n, wrap, p0, velocity)
    own_entry = _cell_entry(cell, step, n, wrap, k, o)
    assert own_entry == pytest.approx(walk_entry, rel=1e-12, abs=1e-12) or \
        (walk_entry == own_entry == np.inf)
    if np.isfinite(own_exit) and np.isfinite(own_entry):
        assert own_exit < own_entry  # the ray is in the cell between the two, going down


def _inner_uv(count, seed):
    """``count`` float32-exact start points in [0.25, 0.6]², whose rays keep away from texel
    (0, 0) of a small field."""
    rng = np.random.default_rng(seed)
    return ((0.25 + 0.35 * rng.random((count, 2))) * 4096).round() / 4096


def _raised_bricks():
    """Bricks (64²) raised to [0.5, 1], and the same map with texel (0, 0) at 0: the same relief
    where the rays of :func:`_inner_uv` go, but a floor at 0."""
    raised = 0.5 + 0.5 * rk.materials.builtin("bricks", size=64).height.heights
    dropped = raised.copy()
    dropped[0, 0] = 0.0
    return raised, dropped


def _constant_case(n, h, theta, *, seed, floor_at_zero=False):
    """An n² field of constant height ``h`` (a 16-bit code: the map stores it exactly), the view
    at ``theta`` (azimuth 30°) and 512 float32-exact start points.

    ``floor_at_zero``: texel (0, 0) is 0, so the relief volume reaches down to 0 (its floor is
    the map's lowest height), and the start points keep to [0.25, 0.6]² (their rays meet
    only the constant height).
    """
    heights = np.full((n, n), h)
    if floor_at_zero:
        heights[0, 0] = 0.0
        uv = _inner_uv(512, seed)
    else:
        uv = (np.random.default_rng(seed).random((512, 2)) * 4096).round() / 4096
    return rk.HeightField(heights), rk.view_vector(theta, 30.0), uv


def _tracer(backend):
    if backend == "cpu":
        return rk.trace
    from reliefkit.render import gl

    return gl.trace


@pytest.mark.parametrize("backend", ["cpu", "gl"])
def test_a_crossing_in_the_first_fetchs_cell_takes_that_fetch_alone(backend):
    # each fetch's quad is solved on past the point, to where the ray leaves the cell: on a
    # constant height just under the top, a ray that meets it in the cell of its entry point
    # stops at its first fetch (it took two before: the landing read the same quad again)
    n, h, s = 64, 63569 / 65535, 0.1
    field, view, uv = _constant_case(n, h, 60.0, seed=3, floor_at_zero=True)
    hits = _tracer(backend)("iterative_robust", field, uv, view, scale=s)
    t_hit = s * h / view[2]
    assert np.allclose(hits.t, t_hit, rtol=1e-4 if backend == "gl" else 1e-9)
    # the cells (along u and v) of the entry point and of the hit, and how near a boundary
    # each point lies (float32 may put one a hair across it)
    t_top = s / view[2]  # where the ray enters the volume (uv is where it meets the bottom)
    entry, found = (uv + t_top * view[:2]) * n - 0.5, (uv + t_hit * view[:2]) * n - 0.5
    same = np.all(np.floor(entry) == np.floor(found), axis=1)
    margin = np.minimum(np.abs(entry - np.rint(entry)), np.abs(found - np.rint(found)))
    clear = np.all(margin > 1e-3, axis=1)
    assert 0.3 < same[clear].mean() < 0.95  # both kinds of ray are in the sample
    assert np.all(hits.fetches[same & clear] == 1)
    assert np.all(hits.fetches[~same & clear] <= 2)


@pytest.mark.parametrize("backend", ["cpu", "gl"])
def test_a_rest_of_the_ray_within_two_budgets_takes_no_more_fetches(backend):
    # on a constant height a quarter up (a volume down to 0), at 45° and s = 0.1 on 64² texels,
    # the ray's part below the surface spans 1.6 texels: the first fetch's cone lands on the
    # surface, and at budget 1 what is left of the ray (the crossing must lie in it) is within
    # 2·budget, so the ray stops there, within budget of the hit (it took a second fetch
    # before); at budget 0.5 it is not, and the landing's cell gives the exact hit
    field, view, uv = _constant_case(64, 16384 / 65535, 45.0, seed=5, floor_at_zero=True)
    s = 0.1
    trace = _tracer(backend)
    truth = rk.trace("exact", field, uv, view, scale=s)
    loose = trace("iterative_robust", field, uv, view, scale=s)
    assert np.all(loose.fetches == 1) and loose.converged.all()
    error = field.distance_texels(loose.uv, truth.uv)
    assert error.max() <= 1.0 + 1e-3
    assert error.mean() > 0.1  # not the exact hit: the rest is at most a budget off
    tight = trace("iterative_robust", field, uv, view, scale=s, budget=0.5)
    assert np.all(tight.fetches <= 2) and np.mean(tight.fetches == 2) > 0.5
    assert np.mean(field.distance_texels(tight.uv, truth.uv) <= 1e-2) >= 0.99


@pytest.mark.parametrize("backend", ["cpu", "gl"])
@pytest.mark.parametrize("theta", [45.0, 60.0])
def test_the_volume_ends_at_the_maps_floor(backend, theta):
    # bricks raised to [0.5, 1] (64², s = 0.1): a ray below the map's lowest height is under
    # the surface everywhere, so the walk down the mortar stops there (rule 1's rest, or a
    # landing on the floor); the same map with one texel at 0 in a corner, away from the rays,
    # has the same relief where they go but a volume down to 0 (measured: 1.21 and 2.00 mean
    # fetches at 45° and 60° against 1.93 and 2.28, no ray more, on both backends)
    from reliefkit.methods.iterative_robust import relief_floor

    raised, dropped = _raised_bricks()
    assert relief_floor(raised) == (round(raised.min() * 65535) - 1) / 65535
    assert relief_floor(dropped) == 0.0
    uv = _inner_uv(2048, 7)
    view = rk.view_vector(theta, 30.0)
    trace = _tracer(backend)
    fetches = []
    for heights in (raised, dropped):
        field = rk.HeightField(heights)
        truth = rk.trace("exact", field, uv, view, scale=0.1)
        hits = trace("iterative_robust", field, uv, view, scale=0.1)
        assert field.distance_texels(hits.uv, truth.uv).max() <= 1.0 + 1e-3
        fetches.append(hits.fetches)
    assert np.all(fetches[0] <= fetches[1])
    assert fetches[0].mean() < 0.9 * fetches[1].mean()


@pytest.mark.parametrize("backend", ["cpu", "gl"])
def test_a_bent_rays_volume_reaches_zero(backend):
    # on a curved surface (silhouettes on, a bend) the bent ray is a model of the surface, and
    # its volume keeps its bottom at 0: the raised bricks trace as the same map with a texel at
    # 0 far from the rays does, ray by ray; with no bend, the floor holds as on the plane
    raised, dropped = _raised_bricks()
    uv = _inner_uv(1024, 8)
    view = rk.view_vector(50.0, 30.0)
    trace = _tracer(backend)
    for bend, same in ((0.6, True), (-0.6, True), (0.0, False)):
        a, b = (trace("iterative_robust", rk.HeightField(heights), uv, view, scale=0.1,
                      silhouettes=True, bend=np.full(len(uv), bend))
                for heights in (raised, dropped))
        assert np.array_equal(a.fetches, b.fetches) == same
        if same:
            assert np.array_equal(a.t, b.t)


def test_a_failed_checks_landing_keeps_what_it_frees_ahead():
    # on hex at 85°, s = 0.05 (256², 2 patches of 32² rays), a longer step's check fails about
    # once a ray: its landing's cone step and its cell (solved, no root in it) are kept, and
    # the walk back goes on past them (measured: 4.27 mean and 5.36 block-max fetches; 4.52
    # and 5.86 when the walk fetched its way through them again; 3.39 and 4.56 since steps go
    # on in the cone of the corner ahead), never past the visible crossing
    field = rk.materials.builtin("hex", size=256).height
    bench = WarpBench(field, patches=2, side=32)
    own = bench.measure("iterative_robust", 85.0, 0.05)
    assert own.share_over == 0.0
    assert own.fetches_mean < 4.4 and own.fetches_block_max < 5.6
    view = rk.view_vector(85.0, bench.phi)
    hits = rk.trace("iterative_robust", field, bench.uv, view, scale=0.05)
    truth = rk.trace("exact", field, bench.uv, view, scale=0.05)
    behind = (hits.t < truth.t) & (field.distance_texels(hits.uv, truth.uv) > 1.0)
    assert not behind.any()
