"""Compile reliefkit's kernels into numba's disk cache, once per machine (``make test`` first).

A numba kernel is compiled the first time a process calls it with a given set of argument types
and loaded from the cache (:mod:`reliefkit._numba`) after that. On a fresh install each command's
first run would compile what it uses — about a minute for ``reliefkit compare`` — and processes
started together (a sweep's workers, a test run's) would compile the same kernels side by side.
This renders a small frame with every registered method on the CPU, on a plane and on a sphere
(with and without silhouettes, where a method has them), with shadows, and the curved ground
truth, and builds a new map's cone maps, spread over a pool of processes, so that later runs find
every kernel compiled.

    python -m reliefkit._precompile
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from rich.progress import Progress

#: the frame each job renders: small, so that the job is its kernels' compilation
_SIZE = (12, 8)


def _jobs() -> list[tuple[str, str]]:
    from . import methods

    jobs = [(name, surface) for name in methods.names() for surface in ("plane", "sphere")]
    # a method's silhouettes may be a kernel of its own (the local methods' bent step)
    jobs += [(name, "silhouettes") for name in methods.names()
             if any(param.name == "silhouettes" for param in methods.get(name).params)]
    return [("curved_truth", "sphere"), ("maps", "plane"), *jobs]


def _build_maps() -> None:
    """What a first use of a new height map compiles: its cone maps (built, not read from the
    disk cache), the brute-force check of them, and point reads of heights and colours."""
    import numpy as np

    from .materials.conemap import build_cone_map, cone_map_brute
    from .materials.field import HeightField
    from .materials.generators import fbm
    from .shading.texture import sample_rgb

    field = HeightField(fbm((16, 16)), name="precompile")
    for kind in ("conservative", "relaxed"):
        build_cone_map(field, kind)
        cone_map_brute(field, kind)
    points = np.array([[0.25, 0.5], [0.75, 0.125]])
    field.sample(points)
    field.gradient(points)
    sample_rgb(np.zeros((2, 2, 3), np.float32), points)


def _render(job: tuple[str, str]) -> tuple[str, str, float]:
    """Render the job's frame (its kernels compile or load); its name and seconds."""
    from .evaluate.curved import render_curved_truth
    from .materials.builtin import builtin
    from .render.cpu import render_cpu
    from .scene import make_scene

    method, surface = job
    start = time.perf_counter()
    if method == "maps":
        _build_maps()
        return method, surface, time.perf_counter() - start
    material = builtin("bricks", size=32)
    width, height = _SIZE
    bent = surface == "silhouettes"
    scene = make_scene(60, 30, width=width, height=height, surface="sphere" if bent else surface)
    if method == "curved_truth":
        render_curved_truth(scene, material)
    else:
        render_cpu(scene, material, method, shadows="soft" if surface == "plane" else "hard",
                   with_error=True, **({"silhouettes": True} if bent else {}))
    return method, surface, time.perf_counter() - start


def precompile(workers: int | None = None) -> float:
    """Compile (or load) every kernel; the seconds it took."""
    start = time.perf_counter()
    jobs = _jobs()
    workers = workers or max(1, min(os.cpu_count() or 1, 4))
    with Progress(transient=True) as progress, ProcessPoolExecutor(workers) as pool:
        task = progress.add_task("compiling reliefkit's kernels (once per machine)",
                                 total=len(jobs))
        for done in as_completed([pool.submit(_render, job) for job in jobs]):
            done.result()
            progress.advance(task)
    return time.perf_counter() - start


def main() -> int:
    seconds = precompile()
    print(f"reliefkit: kernels compiled or loaded in {seconds:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
