"""CPU overhead of a search method over the height fetches it makes (issue 2's target).

    .venv/bin/python benchmarks/bench_overhead.py [--rays 256] [--size 512] [--repeats 9]

``pom`` with a fixed 32 layers and ``early_exit=False`` samples all 33 layers of every ray. Its
time through ``reliefkit.trace`` is compared with 33 calls of ``HeightField.sample`` on the very
points ``pom`` visited (precomputed outside the timing): the target is a ratio ≤ 1.2, so the
method costs little beyond its fetches. Rays: a 256² grid of P0 over one tile of a 512² smooth
random field (Gaussian-filtered noise, wrap), θ = 60°, φ = 30°, s = 0.1. Both sides are timed in
the same run, alternately, after a warm-up; the medians are printed.

The precomputation of the methods that need one is timed by ``benchmarks/bench_precompute.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
from scipy import ndimage

import reliefkit as rk


def smooth_field(size: int, sigma: float = 8.0, seed: int = 0) -> rk.HeightField:
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.random((size, size)), sigma, mode="wrap")
    return rk.HeightField((noise - noise.min()) / (noise.max() - noise.min()), name="smooth")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rays", type=int, default=256, help="rays per side of the P0 grid")
    parser.add_argument("--size", type=int, default=512, help="height field size")
    parser.add_argument("--repeats", type=int, default=9, help="timed runs of each side")
    args = parser.parse_args(argv)

    field = smooth_field(args.size)
    centres = (np.arange(args.rays) + 0.5) / args.rays
    p0 = np.stack(np.meshgrid(centres, centres), axis=-1).reshape(-1, 2)
    view = rk.view_vector(60.0, 30.0)
    s, layers = 0.1, 32
    params = {"layers": layers, "early_exit": False}

    hits = rk.trace("pom", field, p0, view, scale=s, **params)  # warm-up (numba cache)
    assert np.all(hits.fetches == layers + 1)
    t_max = s / view[2]
    points = [np.ascontiguousarray(p0 + t_max * (layers - k) / layers * view[:2])
              for k in range(layers + 1)]
    for uv in points:
        field.sample(uv)

    method, baseline = [], []
    for _ in range(args.repeats):
        start = time.perf_counter()
        rk.trace("pom", field, p0, view, scale=s, **params)
        method.append(time.perf_counter() - start)
        start = time.perf_counter()
        for uv in points:
            field.sample(uv)
        baseline.append(time.perf_counter() - start)
    t_method = statistics.median(method)
    t_base = statistics.median(baseline)
    threads = os.environ.get("NUMBA_NUM_THREADS") or str(os.cpu_count())
    print(f"rays {args.rays}², field {args.size}², θ = 60°, s = {s}, pom layers {layers}, "
          f"no early exit, {layers + 1} fetches per ray, {threads} threads")
    print(f"pom (reliefkit.trace)            median {t_method * 1e3:8.2f} ms  "
          f"(min {min(method) * 1e3:.2f})")
    print(f"{layers + 1} × HeightField.sample         median {t_base * 1e3:8.2f} ms  "
          f"(min {min(baseline) * 1e3:.2f})")
    ratio = t_method / t_base
    print(f"ratio of medians {ratio:.3f} (target ≤ 1.2): {'met' if ratio <= 1.2 else 'NOT met'}; "
          f"ratio of minima {min(method) / min(baseline):.3f}")


if __name__ == "__main__":
    main()
