"""A smoke run of benchmarks/bench_methods.py at 64² rays, and its metric helpers.

The benchmark's numbers are not asserted (they are measurements); that it runs, covers every
registered method, and writes well-formed results is.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import reliefkit as rk

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def load_common():
    spec = importlib.util.spec_from_file_location("bench_common", BENCHMARKS / "_common.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while being defined
    spec.loader.exec_module(module)
    return module


common = load_common()


def test_block_max_mean():
    grid = np.zeros((8, 16))
    grid[0, 0] = 10  # one block of the 2×2 blocks of 4 rows × 8 columns
    grid[5, 9] = 3
    grid[7, 15] = 1  # same block as (5, 9): its max is 3
    assert common.block_max_mean(grid) == pytest.approx((10 + 0 + 0 + 3) / 4)
    # a partial block at the edges counts as one block
    assert common.block_max_mean(np.arange(10.0).reshape(1, 10)) == pytest.approx((7 + 9) / 2)
    with pytest.raises(ValueError):
        common.block_max_mean(np.zeros(5))


def test_block_max_agrees_with_reliefkit_evaluate():
    # the benchmark's helper and the library's must define the SIMD-block cost the same way
    from reliefkit.evaluate import metrics

    rng = np.random.default_rng(0)
    for shape in [(8, 16), (64, 64), (7, 13), (1, 1), (30, 9)]:
        grid = rng.integers(0, 50, shape)
        assert common.block_max_mean(grid) == pytest.approx(metrics.block_max_mean(grid))


def test_error_and_fetch_stats():
    errors = common.ErrorStats.of(np.concatenate([np.zeros(90), np.full(10, 2.0)]))
    assert errors.mean == pytest.approx(0.2)
    assert errors.over_1 == pytest.approx(0.1)
    assert errors.p95 == pytest.approx(2.0)
    fetches = common.FetchStats.of(np.arange(32).reshape(4, 8))
    assert fetches.max == 31 and fetches.block_max == 31.0
    assert fetches.mean == pytest.approx(15.5)
    with pytest.raises(ValueError):
        common.FetchStats.of(np.arange(4))


def test_texel_error_wraps_and_ray_grid():
    field = rk.HeightField(np.zeros((8, 16)))
    err = common.texel_error(field, [[0.01, 0.5]], [[0.99 + 2.0, 0.5]])
    assert err[0] == pytest.approx(0.02 * 16)
    grid = common.ray_grid(4)
    assert grid.shape == (4, 4, 2)
    np.testing.assert_allclose(grid[1, 2], [2.5 / 4, 1.5 / 4])  # row = v, column = u


@pytest.mark.slow
def test_benchmark_smoke_run(tmp_path):
    command = [sys.executable, str(BENCHMARKS / "bench_methods.py"), "--quick", "--materials",
               "sine", "--angles", "60", "--sweep-counts", "1", "8", "--sweep-angles", "75",
               "--out", str(tmp_path)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "share > 1 texel" in done.stdout

    with (tmp_path / "bench_methods.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    measured = {(r["method"], r["reference"]) for r in rows}
    for name in rk.methods():
        assert (name, "bottom") in measured
        assert ((name, "top") in measured) == rk.get(name).local
    for row in rows:
        assert 0.0 <= float(row["over_1"]) <= 1.0
        assert float(row["fetch_mean"]) <= float(row["fetch_block"]) <= int(row["fetch_max"])
    exact = next(r for r in rows if r["method"] == "exact")
    assert float(exact["err_mean"]) == 0.0

    document = json.loads((tmp_path / "bench_methods.json").read_text())
    assert document["config"]["size"] == 64
    assert len(document["methods"]) == len(rows)
    swept = {(r["method"], r["count"]) for r in document["sweep"]}
    if "pom" in rk.methods():
        assert {("pom", 1), ("pom", 8)} <= swept
    assert (tmp_path / "bench_methods_sweep.csv").is_file()
    # written atomically: no temporary files left beside the results
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "bench_methods.csv", "bench_methods.json", "bench_methods_sweep.csv"]


def _run(script: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCHMARKS / script), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_target_benchmark_smoke_and_resume(tmp_path):
    state = tmp_path / "target.jsonl"
    args = ("--texture-size", "32", "--side", "8", "--patches", "1", "--materials", "sine",
            "--thetas", "60,85", "--scales", "0.1", "--state", str(state),
            "--markdown", str(tmp_path / "target.md"))
    done = _run("bench_target.py", *args, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = [json.loads(line) for line in state.read_text().splitlines()]
    assert [(r["material"], r["theta"]) for r in rows] == [("sine", 60.0), ("sine", 85.0)]
    for r in rows:
        assert r["bound"] == (0.5 if r["theta"] >= 75 else 1.0)
        assert set(r["peers"]) >= {"pom", "relief", "secant", "cone", "qdm", "maxmip"}
    table = (tmp_path / "target.md").read_text()
    assert table.count("| sine | 0.1 |") == 2 and "cases" in table
    # a second run resumes: nothing is measured again, the table is the same
    again = _run("bench_target.py", *args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert len(state.read_text().splitlines()) == 2
    assert (tmp_path / "target.md").read_text() == table
    # --peers-from: the method measured again, the peers taken from the earlier state
    fresh = tmp_path / "fresh.jsonl"
    reused = _run("bench_target.py", *args[:-4], "--state", str(fresh), "--peers-from",
                  str(state), cwd=tmp_path)
    assert reused.returncode == 0, reused.stderr
    assert [json.loads(line) for line in fresh.read_text().splitlines()] == rows
    # --remeasure: that peer bisected again (the same code: the same rows)
    again = tmp_path / "again.jsonl"
    redone = _run("bench_target.py", *args[:-4], "--state", str(again), "--peers-from",
                  str(state), "--remeasure", "cone", cwd=tmp_path)
    assert redone.returncode == 0, redone.stderr
    assert [json.loads(line) for line in again.read_text().splitlines()] == rows
    alone = _run("bench_target.py", *args[:-4], "--state", str(tmp_path / "y.jsonl"),
                 "--remeasure", "cone", cwd=tmp_path)
    assert alone.returncode == 2 and "--remeasure needs --peers-from" in alone.stderr
    missing = _run("bench_target.py", *args[:-4], "--state", str(tmp_path / "x.jsonl"),
                   "--peers-from", str(tmp_path / "none.jsonl"), cwd=tmp_path)
    assert missing.returncode == 2 and "no such file" in missing.stderr


@pytest.mark.parametrize("method", ["iterative_robust", "cone"])
def test_precompute_benchmark_smoke(tmp_path, method):
    done = _run("bench_precompute.py", "--sizes", "64", "--repeats", "1", "--material", "sine",
                "--method", method, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert method in done.stdout and " 64²" in done.stdout


def test_a_remeasured_peer_that_got_cheaper_is_compared_against():
    spec = importlib.util.spec_from_file_location("bench_target", BENCHMARKS / "bench_target.py")
    target = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(target)
    from reliefkit.evaluate.cost import Cost

    row = {"material": "sine", "theta": 60.0, "scale": 0.1, "share_over_1": 0.0,
           "fetches_mean": 9.0, "fetches_block_max": 12.0, "fetches_max": 40, "bound": 1.0,
           "versus": "pom layers=8", "versus_block_max": 8.0, "versus_mean": 7.0,
           "ratio": 1.5, "ratio_mean": 9.0 / 7.0, "met": False, "peer_reached": True,
           "seconds": 3.0,
           "peers": {"pom": {"setting": "pom layers=8", "block_max": 8.0, "mean": 7.0,
                             "share_over_1": 0.01},
                     "cone": {"setting": "cone cone_steps=20", "block_max": 20.0, "mean": 19.0,
                              "share_over_1": 0.0}}}
    own = Cost("iterative_robust", {}, 0.0, 0.1, 5.0, 6.0, 30)
    same = target.with_own(row, own)
    assert same["versus"] == "pom layers=8" and same["ratio"] == 6.0 / 8.0 and same["met"]
    assert same["fetches_block_max"] == 6.0 and same["ratio_mean"] == 5.0 / 7.0
    assert same["seconds"] == 3.0  # what the row held besides is kept
    cheaper = Cost("cone", {"cone_steps": 4}, 0.005, 0.2, 3.5, 4.0, 4)
    new = target.with_own(row, own, {"cone": cheaper})
    assert new["versus"] == "cone cone_steps=4" and new["versus_block_max"] == 4.0
    assert new["ratio"] == 6.0 / 4.0 and not new["met"]
    assert row["peers"]["cone"]["block_max"] == 20.0  # the stored row is left as it was


def test_frame_benchmark_against_a_peer_and_itself(tmp_path):
    out = tmp_path / "gl.json"
    done = _run("bench_gl.py", "--size", "40x24", "--view", "70", "--method", "iterative_robust",
                "--versus", "pom", "--rounds", "3", "--repeat", "1", "--control", "--json",
                str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "medians of 3 rounds" in done.stdout and "pom against itself" in done.stdout
    row = json.loads(out.read_text())["rows"][0]
    low, high = row["versus_quartiles"]
    assert row["rounds"] == 3 and low <= row["versus_ratio"] <= high
    assert row["control_ratio"] > 0 and row["baseline_fetches_match"]


@pytest.mark.parametrize("args", [["--size", "40by24"], ["--rounds", "0"], ["--control"]])
def test_frame_benchmark_refuses_bad_arguments(tmp_path, args):
    done = _run("bench_gl.py", "--method", "pom", *args, cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_instruction_benchmark_counts_a_frame(tmp_path):
    out = tmp_path / "instructions.json"
    done = _run("bench_gl_instructions.py", "--size", "16x8", "--method", "pom", "--frames", "1",
                "--json", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "no trace" in done.stdout
    rows = {row["pass"]: row for row in json.loads(out.read_text())["rows"]}
    assert set(rows) == {"pom", "no trace"}
    pom, base = rows["pom"], rows["no trace"]
    # pom's layers are code the frame runs over the pass without a trace, and fetches it makes
    assert pom["instructions"] > base["instructions"] > 0
    assert pom["trace_instructions"] > 0 and pom["trace_ratio"] == 1.0 and pom["ratio"] == 1.0
    assert pom["mean_fetches"] >= 1 and base["mean_fetches"] == 0


@pytest.mark.parametrize("args", [["--size", "16by8"], ["--method", "nope"], ["--frames", "0"],
                                  ["--json", "no/such/dir/out.json"]])
def test_instruction_benchmark_refuses_bad_arguments(tmp_path, args):
    done = _run("bench_gl_instructions.py", *args, cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
