"""Running sweeps: resume after a kill, executors agree, results are what a direct trace gives."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

import reliefkit as rk
from reliefkit.evaluate import metrics
from reliefkit.evaluate.executors import DaskExecutor
from reliefkit.evaluate.store import ResultStore
from reliefkit.evaluate.sweep import load_field, run_sweep, spec_from_args, start_points

KILL_GRID = ["--method", "iterative max_iterations=1:32:*2", "--material", "bricks",
             "--theta", "30:85:5", "--scale", "0.05,0.1", "--resolution", "128", "--texture-size",
             "64",
             "--workers", "1", "--quiet", "--no-images"]


def _stored(path):
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1) as db:
            return db.execute("SELECT COUNT(*) FROM cells").fetchone()[0]
    except sqlite3.Error:
        return 0


def _sweep(path, *extra):
    return [sys.executable, "-m", "reliefkit", "sweep", "-o", str(path), *KILL_GRID, *extra]


def test_killed_sweep_resumes_without_loss_or_duplication(tmp_path):
    path = tmp_path / "killed.db"
    spec = spec_from_args(methods=["iterative max_iterations=1:32:*2"], materials=["bricks"],
                          theta=["30:85:5"], scale=["0.05,0.1"], resolution=["128"], size=64,
                          images=False)
    expected = {cell.key for cell in spec.cells()}
    assert len(expected) == 144
    process = subprocess.Popen(_sweep(path), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               start_new_session=True)
    deadline = time.monotonic() + 120
    while _stored(path) < 3:
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "the sweep stored nothing"
        time.sleep(0.005)
    os.killpg(process.pid, signal.SIGKILL)  # mid-sweep, possibly mid-transaction
    process.wait()
    after_kill = _stored(path)
    assert 3 <= after_kill < len(expected), "the kill came too late to test a resume"
    with ResultStore(path) as store:
        kept = store.keys()
    assert kept <= expected and len(kept) == after_kill
    done = subprocess.run(_sweep(path), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    measured = len(expected) - after_kill
    assert f"{measured} cells measured, {after_kill} already stored" in done.stdout
    with ResultStore(path, readonly=True) as store:
        assert store.keys() == expected
        assert store.count() == len(expected)  # nothing lost, nothing twice
        runs = store.runs()
        assert [r["cells_skipped"] for r in runs] == [0, after_kill]
        for key in expected:
            assert store.maps(key) is not None  # every row came with its maps (one transaction)


def test_cell_matches_a_direct_trace(tmp_path):
    spec = spec_from_args(methods=["iterative"], materials=["sine"], theta=["60"],
                          resolution=["32"], size=32, scale=["0.05"])
    summary = run_sweep(spec, tmp_path / "r.db", workers=1, progress=False)
    assert (summary.total, summary.computed, summary.skipped) == (1, 1, 0)
    field = load_field("sine", 32)
    view = rk.view_vector(60, 30)
    uv = start_points(32)
    hits = rk.trace("iterative", field, uv, view, scale=0.05)
    truth = rk.trace("exact", field, uv, view, scale=0.05)
    error = field.distance_texels(hits.uv, truth.uv)
    with ResultStore(tmp_path / "r.db", readonly=True) as store:
        (row,) = store.rows()
        maps = store.maps(row["key"])
    assert row["error_mean"] == pytest.approx(error.mean())
    assert row["share_over_1"] == pytest.approx(np.mean(error > 1))
    assert row["fetches_mean"] == pytest.approx(hits.fetches.mean())
    assert row["fetches_block_max"] == pytest.approx(metrics.block_max_mean(hits.fetches))
    assert row["share_not_converged"] == pytest.approx(np.mean(~hits.converged))
    assert row["image_size"] == 32 and 0.0 < row["flip"] < 1.0  # images are on by default
    np.testing.assert_allclose(maps["error"], error, rtol=1e-6, atol=1e-6)


def test_truth_is_traced_for_the_cell_reference_plane(tmp_path):
    spec = spec_from_args(methods=["exact", "iterative"], materials=["sine"], theta=["70"],
                          resolution=["24"], size=32, reference=["top", "middle"])
    run_sweep(spec, tmp_path / "r.db", workers=1, progress=False)
    with ResultStore(tmp_path / "r.db", readonly=True) as store:
        rows = store.rows()
    assert len(rows) == 4
    for row in rows:
        if row["method"] == "exact":  # exact against itself on the same rays
            assert row["error_max"] == 0.0
    # the paper's iteration from the top plane descends to the visible root on a sine map
    (top,) = [r for r in rows if r["method"] == "iterative" and r["reference"] == "top"]
    assert top["share_over_1"] < 0.5


def _summary_rows(path):
    with ResultStore(path, readonly=True) as store:
        return {r["key"]: (r["error_mean"], r["share_over_1"], r["fetches_mean"])
                for r in store.rows()}


def test_processes_and_dask_agree_with_serial(tmp_path):
    from distributed import LocalCluster

    spec = spec_from_args(methods=["iterative", "parallax"], materials=["bricks"],
                          theta=["45,75"], resolution=["32"], size=32)
    run_sweep(spec, tmp_path / "serial.db", workers=1, progress=False)
    run_sweep(spec, tmp_path / "pool.db", workers=2, progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        summary = run_sweep(spec, tmp_path / "dask.db", scheduler=cluster.scheduler_address,
                            progress=False)
    assert summary.computed == 4
    serial = _summary_rows(tmp_path / "serial.db")
    assert len(serial) == 4
    assert _summary_rows(tmp_path / "pool.db") == serial
    assert _summary_rows(tmp_path / "dask.db") == serial


def test_unreachable_scheduler_is_a_value_error():
    executor = DaskExecutor("tcp://127.0.0.1:9", timeout=1.0)
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        list(executor.run(abs, [1, 2]))
