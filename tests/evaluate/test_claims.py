import numpy as np
import pytest

import reliefkit as rk
from reliefkit.evaluate import claims
from reliefkit.evaluate.sweep import load_field, start_points

TINY = {"thetas": (60.0,), "scales": (0.1,), "size": 32, "resolution": 16, "image_size": 16,
        "progress": False}


@pytest.fixture(scope="module")
def found():
    return claims.evaluate_claims(["sine"], **TINY)


def test_four_claims_with_verdicts_and_numbers(found):
    assert [c.number for c in found] == [1, 2, 3, 4]
    for claim in found:
        assert claim.verdict in {"holds", "partly", "fails", "not measured"}
        assert claim.summary and claim.rule
    assert found[0].verdict == "holds"  # the shader's loop: 3 mul + 4 add (ops issue)
    assert "3 multiplications, 4 additions" in found[0].summary


def test_claim_two_numbers_are_a_direct_measurement(found):
    (row,) = found[1].rows
    field = load_field("sine", 32)
    hits = rk.trace("iterative", field, start_points(16), rk.view_vector(60, 30), scale=0.1)
    assert row["share_converged"] == pytest.approx(np.mean(hits.converged))
    expected = claims._grade(row["share_converged"], 0.95, 0.5)
    assert found[1].verdict == expected


def test_claim_four_cheapest_settings_reach_the_level(found):
    (row,) = found[3].rows
    bench = claims.Bench(size=32, resolution=16)
    for level in claims.ERROR_LEVELS:
        tag = f"{level:.0%}"
        best, rows = bench.cheapest("sine", 60.0, 0.1, ["iterative"], level)
        assert row[f"iterative_{tag}"] == (best["fetches_mean"] if best else None)
        if best is not None:
            assert best["share_over_1"] <= level
            cheaper = [r for r in rows if r["fetches_mean"] < best["fetches_mean"]]
            assert all(r["share_over_1"] > level for r in cheaper)


def test_grades_and_layer_parameters():
    assert claims._grade(0.96, 0.95, 0.5) == "holds"
    assert claims._grade(0.6, 0.95, 0.5) == "partly"
    assert claims._grade(0.1, 0.95, 0.5) == "fails"
    assert claims.fixed_layer_params("pom", 8) == {"layers": 8}
    assert claims.fixed_layer_params("iterative", 8) == {"max_iterations": 8}
    with pytest.raises(ValueError, match="no layer"):
        claims.fixed_layer_params("parallax", 8)


def test_target_table_tiny():
    rows = claims.target_table(["sine"], thetas=(60.0, 75.0), scales=(0.1,), size=32,
                               resolution=8, patches=2, progress=False)
    for row in rows:
        assert 0.0 <= row["share_over_1"] <= 1.0 and row["fetches_block_max"] > 0
        assert row["fetches_block_max"] >= row["fetches_mean"]
        assert row["bound"] == (0.5 if row["theta"] >= 75 else 1.0)
        assert row["met"] == (row["share_over_1"] <= 0.01 and row["ratio"] <= row["bound"])
        assert row["ratio"] == pytest.approx(row["fetches_block_max"] / row["versus_block_max"])
        reached = [p for p in row["peers"].values() if p is not None]
        assert row["peer_reached"] == bool(reached)
        for peer in reached:
            assert peer["share_over_1"] <= 0.01
        if reached:  # the cheapest of them by block max is the one compared against
            assert row["versus_block_max"] == min(p["block_max"] for p in reached)


def test_bad_claim_inputs():
    with pytest.raises(ValueError, match="unknown material"):
        claims.evaluate_claims(["nosuch"], **TINY)
    with pytest.raises(ValueError, match="view angle"):
        claims.evaluate_claims(["sine"], **{**TINY, "thetas": (95.0,)})


def test_claim_one_without_op_counts_is_not_measured(monkeypatch):
    from reliefkit import ops

    def unavailable(method):
        raise OSError("glslangValidator not found")

    monkeypatch.setattr(ops, "method_ops", unavailable)
    claim = claims.claim_ops()
    assert claim.verdict == "not measured"
    assert "glslangValidator not found" in claim.summary
