"""A smoke run of benchmarks/bench_curved.py on one tiny configuration, and its warp cost."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def load():
    spec = importlib.util.spec_from_file_location("bench_curved", BENCHMARKS / "bench_curved.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


bench = load()


def test_warp_cost_counts_only_blocks_that_trace():
    fetches = np.zeros((8, 16))
    traced = np.zeros((8, 16), dtype=bool)
    fetches[0, 0], traced[0, 0] = 10, True
    fetches[5, 9], traced[5, 9] = 3, True
    traced[6, 1] = True  # a block that traces a ray which read nothing
    assert bench.warp_cost(fetches, traced) == pytest.approx((10 + 3 + 0) / 3)


def test_one_row_and_its_table():
    row = bench.measure("torus", 8.0, "pom", True, size=32, resolution=24, reference="top",
                        scale=0.05, cache={})
    assert 0.0 <= row["share_over_1"] <= 1.0 and row["pixels"] > 50
    assert row["warp_fetches"] >= 1.0
    text = bench.table([row])
    assert text.count("\n") == 2 and "| torus | 8 | pom | on |" in text
