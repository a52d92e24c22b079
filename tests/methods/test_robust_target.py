"""DESIGN §4's accuracy claim for ``iterative_robust``, pinned on a photographed material.

At 85° on the gravel photograph (relief at the texel scale, the hardest built-in), on rays one
texel apart, at most 1 % of rays may land more than 1 texel from the exact hit; the engines'
default (``pom``, 8–32 layers) does not come close, so the check can fail.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reliefkit as rk
from reliefkit.evaluate.cost import WarpBench


@pytest.fixture(scope="module")
def bench():
    field = rk.materials.builtin("gravel_photo", size=256).height
    return WarpBench(field, patches=2, side=32)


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
    # 9.1 block-max fetches and no ray over 1 texel at budget 0.5; 6.3 and 0.4 % at budget 4)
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
@given(g=st.floats(0.001, 0.999), gap=st.floats(1e-4, 1.0), r=st.floats(0.01, 20.0),
       rise=st.floats(0.5, 2.0), cover=st.floats(1e-4, 1.0))
def test_a_kept_part_leaves_out_only_what_the_landing_cone_covers(g, gap, r, rise, cover):
    # the ray point u above the landing (horizontally u·r away, g·(gap + u·rise) high in the
    # encoded cone's units) lies inside the cone below the returned u and outside above it
    from reliefkit.methods.iterative_robust import _covered_back

    def inside(u):
        return g * (gap + u * rise) > u * r * (1.0 - g)

    if inside(cover):
        return  # a covered part is never kept
    u = _covered_back(g, gap, r, rise, cover)
    assert 0.0 <= u <= cover
    assert inside(u * (1.0 - 1e-9))
    assert not inside(u * (1.0 + 1e-6))
