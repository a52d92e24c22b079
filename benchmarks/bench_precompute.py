"""Precomputation at the map sizes artists use: every map a method needs, from an empty cache.

    .venv/bin/python benchmarks/bench_precompute.py [--sizes 1024 2048 4096] [--repeats 3]
                                                    [--method iterative_robust] [--material fbm]

For each size the material's height field is built at that size (a built-in name, or a file),
the disk cache of cone maps is pointed at an empty folder, and the method's ``prepare`` — every
map its shader samples, quantised as shipped — is timed (median of ``--repeats`` runs, each from
an empty cache; the numba kernels are compiled once beforehand, outside the timing, as an
installed package has them). DESIGN §4's target for ``iterative_robust``: ≤ 2 s at 1024², ≤ 5 s at
2048², ≤ 10 s at 4096² on 2 cores. The bytes of the maps as an engine holds them are printed
beside.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np

import reliefkit as rk
from reliefkit.methods import registry

TARGETS = {1024: 2.0, 2048: 5.0, 4096: 10.0}


def field_of(material: str, size: int) -> rk.HeightField:
    if os.path.exists(material):
        from reliefkit.materials import io

        return io.load_material(material).height
    return rk.materials.builtin(material, size=size).height


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1024, 2048, 4096])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--method", default="iterative_robust")
    parser.add_argument("--material", default="fbm")
    args = parser.parse_args()
    method = registry.get(args.method)
    if method.prepare is None:
        raise SystemExit(f"{args.method} precomputes nothing")
    params = registry.data_params(method.defaults())  # what the maps depend on
    # compile the kernels outside the timing (an installed package has them cached)
    with tempfile.TemporaryDirectory() as cache:
        os.environ["XDG_CACHE_HOME"] = cache
        method.prepare(rk.HeightField(np.random.default_rng(0).random((64, 64))), **params)
    print(f"{args.method}: {args.material}, median of {args.repeats} builds from an empty cache")
    print(f"{'size':>6} {'median s':>9} {'min s':>7} {'target s':>9} {'met':>4} {'MiB':>7}")
    for size in args.sizes:
        field = field_of(args.material, size)
        times = []
        nbytes = 0
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as cache:
                os.environ["XDG_CACHE_HOME"] = cache
                fresh = rk.HeightField(field.heights.copy(), field.addressing)
                start = time.perf_counter()
                data, report = method.prepare(fresh, **params)
                times.append(time.perf_counter() - start)
                nbytes = report.nbytes
                del data
        target = TARGETS.get(size)
        median = statistics.median(times)
        met = "—" if target is None else ("yes" if median <= target else "no")
        print(f"{size:>5}² {median:>9.2f} {min(times):>7.2f} "
              f"{'' if target is None else f'{target:.0f}':>9} {met:>4} {nbytes / 2**20:>7.1f}",
              flush=True)


if __name__ == "__main__":
    main()
