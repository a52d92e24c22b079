"""Cost per warp: rays one texel apart, block maxima, the peers' cheapest counts, fronts."""

from __future__ import annotations

import json

import numpy as np
import pytest

import reliefkit as rk
from reliefkit.evaluate import cost
from reliefkit.evaluate.fronts import front, fronts, plot_fronts


@pytest.fixture(scope="module")
def bench():
    return cost.WarpBench(rk.materials.builtin("bricks", size=64).height, patches=2, side=16)


def test_rays_are_one_texel_apart_in_whole_blocks():
    uv = cost.texel_patches((64, 128), patches=3, side=10, seed=4)
    assert uv.shape == (3, 12, 16, 2)  # rounded up to whole 8×4 blocks (rows of 4, columns of 8)
    assert np.allclose(np.diff(uv[..., 0], axis=2), 1 / 128)
    assert np.allclose(np.diff(uv[..., 1], axis=1), 1 / 64)
    assert np.array_equal(uv, cost.texel_patches((64, 128), patches=3, side=10, seed=4))
    assert not np.array_equal(uv, cost.texel_patches((64, 128), patches=3, side=10, seed=5))


def test_measure_counts_block_maxima(bench):
    c = bench.measure("pom", 60.0, 0.1, layers=8)
    assert c.fetches_max >= c.fetches_block_max >= c.fetches_mean > 0
    hits = rk.trace("pom", bench.field, bench.uv, rk.view_vector(60.0, 30.0), scale=0.1,
                    layers=8)
    blocks = hits.fetches.reshape(2, 4, 4, 2, 8).max(axis=(2, 4))
    assert c.fetches_block_max == pytest.approx(blocks.mean())
    assert c.params == {"layers": 8} and c.label() == "pom layers=8"


def test_cheapest_is_the_smallest_count_reaching_the_level(bench):
    best, measured = cost.cheapest(bench, "pom", 60.0, 0.1, level=0.05, limit=64)
    assert best is not None and best.share_over <= 0.05
    n = best.params["layers"]
    if n > 1:  # the count below it fails (bisection assumes the error falls with the count)
        assert bench.measure("pom", 60.0, 0.1, layers=n - 1).share_over > 0.05
    assert len(measured) <= 8  # 1 + log2(64) settings measured, not 64
    none, _ = cost.cheapest(bench, "pom", 85.0, 0.1, level=0.0, limit=2)
    assert none is None


def test_target_row(bench):
    row = cost.target_row(bench, "bricks", 75.0, 0.1, peers=["pom", "cone"], limit=64)
    assert row.bound == 0.5
    assert row.ratio == pytest.approx(row.own.fetches_block_max / row.versus.fetches_block_max)
    reached = [c for c in row.peers.values() if c is not None]
    if reached:
        assert row.versus.fetches_block_max == min(c.fetches_block_max for c in reached)
    assert row.met == (row.own.share_over <= 0.01 and row.ratio <= 0.5)
    assert set(row.as_dict()["peers"]) == {"pom", "cone"}
    with pytest.raises(ValueError, match="no peer"):
        cost.target_row(bench, "bricks", 75.0, 0.1, peers=["nosuch"])
    # a state file's line reads back as the same case
    stored = json.loads(json.dumps(row.as_dict()))
    again = cost.TargetRow.from_dict(stored)
    assert again.as_dict() == stored
    assert again.ratio == row.ratio and again.met == row.met and again.peers == row.peers


def test_a_stored_case_reads_back_and_takes_new_peers():
    own = cost.Cost("iterative_robust", {}, 0.0, 0.2, 5.0, 6.0, 30)
    pom = cost.Cost("pom", {"layers": 256}, 0.3, 4.0, 60.0, 70.0, 256)
    at_limit = cost.TargetRow("fbm", 85.0, 0.1, own, {"pom": None}, pom, 0.01, False,
                              {"seconds": 2.5})
    stored = json.loads(json.dumps(at_limit.as_dict()))
    back = cost.TargetRow.from_dict(stored)
    assert back.versus.label() == "pom layers=256" and back.versus.fetches_block_max == 70.0
    assert not back.reached and back.extra == {"seconds": 2.5}
    assert back.as_dict() == stored
    with pytest.raises(ValueError, match="no peer reaches"):
        back.with_peers({"pom": None})
    secant = cost.Cost("secant", {"layers": 9}, 0.004, 0.5, 8.0, 10.0, 12)
    joined = back.with_peers({"secant": secant})
    assert joined.reached and joined.versus == secant and joined.ratio == 6.0 / 10.0
    assert not joined.met  # 0.6 > 0.5 at 85°
    # labels carry any parameter: numbers come back as numbers, other values as text
    odd = cost.Cost("iterative_robust", {"budget": 1.5, "max_steps": 64, "reference": "top"},
                    0.0, 0.1, 3.0, 4.0, 9)
    assert cost.Cost.from_stored(odd.stored()) == odd
    with pytest.raises(ValueError, match="label"):
        cost.Cost.from_stored({"setting": "pom layers", "block_max": 1.0, "mean": 1.0})


def test_fronts_follow_the_parameter(bench, tmp_path):
    f = front(bench, "pom", 75.0, 0.1, values=[16, 1, 4])
    assert [c.params["layers"] for c in f.points] == [1, 4, 16]
    own = front(bench, "iterative_robust", 75.0, 0.1, values=[0.5, 4.0])
    assert [c.params["budget"] for c in own.points] == [4.0, 0.5]
    both = fronts(bench, 75.0, 0.1, methods=["pom", "iterative_robust", "nosuch"])
    assert [x.method for x in both] == ["pom", "iterative_robust"]
    out = plot_fronts([("bricks", both)], tmp_path / "fronts.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="no front"):
        front(bench, "parallax", 75.0, 0.1)
