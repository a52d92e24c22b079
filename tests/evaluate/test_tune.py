"""``reliefkit.evaluate.tune``: the bands, the count searches, and the pick on a small map, held
against fresh measurements that share nothing with the search but the seeded rays."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reliefkit as rk
from reliefkit import materials
from reliefkit.bake import load
from reliefkit.evaluate.cost import Cost, WarpBench
from reliefkit.evaluate.tune import (
    TUNE_FILE,
    Band,
    Setting,
    adaptive_pair,
    baked_heights,
    export_tuning,
    parse_bands,
    smallest_count,
    steps,
    tune,
)

# ---------------------------------------------------------------- bands


def test_a_range_is_cut_at_the_default_edges():
    bands = parse_bands("0:85")
    assert [(b.low, b.high) for b in bands] == [(0, 30), (30, 60), (60, 75), (75, 85)]
    assert [b.angles for b in bands] == [(0, 15, 30), (30, 45, 60), (60, 67.5, 75),
                                         (75, 80, 85)]
    assert [(b.low, b.high) for b in parse_bands("20:40")] == [(20, 30), (30, 40)]
    assert [(b.low, b.high) for b in parse_bands("40:50")] == [(40, 50)]


def test_explicit_edges_and_one_angle():
    assert [(b.low, b.high) for b in parse_bands("10:50:70")] == [(10, 50), (50, 70)]
    assert parse_bands("60") == (Band(60.0, 60.0, (60.0,)),)


@pytest.mark.parametrize("text", ["", "a:b", "80:30", "30:30", "0:95", "-5:10", "nan", "0:30:20"])
def test_bad_angles_are_refused(text):
    with pytest.raises(ValueError, match="angle"):
        parse_bands(text)


# ---------------------------------------------------------------- the count searches


class _Curve:
    """A book whose share over the error is ``share(n)`` at every angle, counting its traces."""

    def __init__(self, share):
        self.share = share
        self.traced: list[int] = []

    def cost(self, setting, theta):
        n = setting.params["layers"]
        self.traced.append(n)
        return Cost(setting.method, setting.params, self.share(n), 0.0, float(n), float(n), n)


@settings(max_examples=200, deadline=None)
@given(need=st.integers(1, 300), hint=st.integers(1, 256))
def test_the_gallop_finds_the_smallest_count_of_a_falling_error(need, hint):
    # the share falls through the level at `need`: every count from there on meets it
    book = _Curve(lambda n: 0.005 if n >= need else 0.5 + 1.0 / n)
    found = smallest_count(book, "pom", "layers", 60.0, 0.01, 256, hint)
    assert found == (need if need <= 256 else None)
    assert len(set(book.traced)) <= 2 * math.ceil(math.log2(256)) + 2
    if found is not None and found > 1:  # the answer's predecessor was measured, and missed
        assert found - 1 in book.traced


def test_a_good_hint_costs_two_traces():
    book = _Curve(lambda n: 0.0 if n >= 40 else 1.0)
    assert smallest_count(book, "pom", "layers", 60.0, 0.01, 256, 40) == 40
    assert sorted(book.traced) == [39, 40]


def _brute_pair(required, v_h, limit):
    best = None
    for n_max, n_min in itertools.product(range(1, limit + 1), repeat=2):
        if n_min > n_max:
            continue
        counts = [max(math.floor(n_max + (n_min - n_max) * v_h[a] + 0.5), 1) for a in required]
        if all(c >= required[a] for c, a in zip(counts, required, strict=True)):
            key = (sum(counts), n_max, n_min)
            best = key if best is None or key < best else best
    return None if best is None else (best[2], best[1])


@settings(max_examples=60, deadline=None)
@given(needs=st.lists(st.integers(1, 20), min_size=1, max_size=4),
       angles=st.lists(st.floats(0, 85), min_size=4, max_size=4, unique=True))
def test_the_adaptive_pair_is_the_cheapest_that_covers_every_angle(needs, angles):
    required = dict(zip(angles, needs, strict=False))
    v_h = {a: float(rk.view_vector(a, 30.0)[2]) for a in required}
    assert adaptive_pair(required, v_h, 24) == _brute_pair(required, v_h, 24)


# ---------------------------------------------------------------- the pick on a small map

BANDS = "30:60:80"
METHODS = ["parallax", "pom", "secant", "iterative_robust", "exact"]
OPTIONS = {"bands": BANDS, "methods": METHODS, "rays": 2048, "budgets": (0.5, 1.0, 2.0)}


@pytest.fixture(scope="module")
def bricks():
    return materials.builtin("bricks", size=48)


@pytest.fixture(scope="module")
def tuned(bricks):
    return tune(bricks.height, 0.05, **OPTIONS)


def test_the_same_map_gives_the_same_answer(bricks, tuned):
    again = tune(bricks.height, 0.05, **OPTIONS)
    assert again.as_dict() == tuned.as_dict()
    assert json.loads(json.dumps(tuned.as_dict())) == tuned.as_dict()


def test_every_step_is_reported(bricks):
    labels = []
    tune(bricks.height, 0.05, bands="45", methods=["pom", "exact"], rays=256,
         progress=labels.append)
    assert len(labels) == steps(["pom", "exact"], parse_bands("45")) == 4


def _fresh(bricks, setting: Setting, theta: float) -> Cost:
    """A measurement that shares nothing with the search but the seeded rays."""
    bench = WarpBench(baked_heights(bricks.height), patches=1, side=46, seed=0, phi=30.0)
    return bench.measure(setting.method, theta, 0.05, **setting.params)


def test_each_pick_meets_the_share_at_every_angle_of_its_band(bricks, tuned):
    assert [b.band.label for b in tuned.bands] == ["30–60°", "60–80°"]
    for result in (*tuned.bands, tuned.whole):
        pick = result.pick
        assert pick is not None
        for theta, recorded in zip(result.band.angles, pick.costs, strict=True):
            fresh = _fresh(bricks, pick.setting, theta)
            assert fresh == recorded  # the same seeded rays, the same numbers
            assert fresh.share_over <= 0.01


def test_no_cheaper_measured_setting_meets_the_share(tuned):
    for result in (*tuned.bands, tuned.whole):
        pick = result.pick
        cheaper = [s for s in result.measured if s.key() < pick.key()]
        assert all(s.share_worst > 0.01 for s in cheaper), [s.label for s in cheaper]
        assert result.ranked[0] is pick
        assert [s.block_max for s in result.ranked] == sorted(s.block_max for s in result.ranked)


def test_one_layer_fewer_than_a_band_needs_misses_somewhere_in_the_band(bricks, tuned):
    for result in (*tuned.bands, tuned.whole):
        for method in ("pom", "secant"):
            counts = [s.setting.params["layers"] for s in result.meeting
                      if s.method == method and not s.setting.adaptive]
            n = min(counts)  # the fewest fixed layers that meet the share in the band
            assert n > 1
            lower = Setting.of(method, {"layers": n - 1})
            assert any(_fresh(bricks, lower, theta).share_over > 0.01
                       for theta in result.band.angles), (result.band.label, method, n)


def test_each_adaptive_pair_runs_each_angle_at_its_mix_count(bricks, tuned):
    for result in (*tuned.bands, tuned.whole):
        adaptive = [s for s in result.meeting if s.setting.adaptive]
        assert {s.method for s in adaptive} == {"pom", "secant"}, result.band.label
    adaptive = {s.setting: s for r in (*tuned.bands, tuned.whole) for s in r.measured
                if s.setting.adaptive}
    for summary in adaptive.values():
        p = summary.setting.params
        for theta, cost in zip(summary.angles, summary.costs, strict=True):
            v_h = float(rk.view_vector(theta, 30.0)[2])
            n = max(math.floor(p["n_max"] + (p["n_min"] - p["n_max"]) * v_h + 0.5), 1)
            fixed = _fresh(bricks, Setting.of(summary.method, {"layers": n}), theta)
            assert (fixed.share_over, fixed.fetches_mean) == (cost.share_over, cost.fetches_mean)


def test_the_why_line_names_the_pick_and_the_runner_up(tuned):
    why = tuned.why()
    pick, second = tuned.whole.ranked[:2]
    assert why.startswith(f"{pick.label} wins over 30–80°")
    assert f"the runner-up {second.label}" in why and "\n" not in why
    assert f"{pick.block_max / second.block_max:.2f}x" in why


def test_nothing_meets_an_impossible_target(bricks):
    result = tune(bricks.height, 0.05, bands="80", methods=["parallax", "offset_limiting"],
                  rays=256, share=0.0, max_error=0.01)
    assert result.pick is None and "no measured setting" in result.why()
    with pytest.raises(ValueError, match="no measured setting"):
        result.params()


@pytest.mark.parametrize("options, word", [
    ({"max_error": 0.0}, "max_error"), ({"share": 1.0}, "share"), ({"rays": 8}, "rays"),
    ({"budgets": (-1.0,)}, "budgets"), ({"methods": ["nosuch"]}, "unknown method"),
    ({"methods": []}, "at least one method"), ({"bands": "90"}, "angles"),
    ({"reference": "side"}, "reference")])
def test_bad_options_are_one_line_value_errors(bricks, options, word):
    with pytest.raises(ValueError, match=word) as error:
        tune(bricks.height, 0.05, **options)
    assert "\n" not in str(error.value)


# ---------------------------------------------------------------- the export


def test_the_export_loads_back_with_the_tuned_parameters(bricks, tuned, tmp_path):
    out = export_tuning(tuned, bricks, tmp_path / "tuned")
    method = tuned.pick.method
    baked = load(out)
    assert baked.methods() == [method] and baked.scale == 0.05
    assert baked.params(method) == tuned.params()
    assert np.array_equal(baked.field.heights, baked_heights(bricks.height).heights)
    assert json.loads((out / TUNE_FILE).read_text(encoding="utf-8")) == tuned.as_dict()
    shader = (out / f"rk_{method}.glsl").read_text(encoding="ascii")
    assert "rk_" + method + "_defaults" in shader
    with pytest.raises(ValueError, match="not empty"):  # and nothing is replaced
        export_tuning(tuned, bricks, out)
    assert baked.params(method) == load(out).params(method)
