"""Sweeps: a grid of methods × parameters × materials × view angles × scales, measured per cell.

A cell traces parallel rays from a ``resolution``² grid of start points over one tile (the core
benchmark's set-up: no camera, V from θ and φ as in DESIGN §2) with one method and with ``exact``,
and measures the texel error, the hidden roots, the convergence and the cost; unless ``images``
is off, it also renders the shaded image and compares it with the supersampled exact-shaded
reference (PSNR, SSIM, FLIP; :mod:`reliefkit.evaluate.imaging`). Results go into a
:class:`ResultStore` as each cell finishes; a restarted sweep skips the cells already stored.

A grid is a :class:`~reliefkit.evaluate.spec.SweepSpec`, from command-line strings or a TOML
file::

    materials = ["bricks"]
    theta = "30:85:5"          # or a list; "a:b:step" and "a:b:*factor" ranges
    phi = [30]
    scale = [0.05, 0.1]
    reference = ["bottom"]
    resolution = 64            # rays per side
    [[method]]
    name = "pom"
    params = { "n_min+n_max" = "1:128:*2" }   # "a+b" ties parameters to the same values

References
----------
The paper (``docs/paper.md``); DESIGN §7 (what is measured).
"""

from __future__ import annotations

import os
import platform
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from .. import _progress
from .. import methods as registry
from . import imaging, metrics
from .executors import make_executor
from .inputs import load_field, load_material, start_points
from .spec import (  # noqa: F401  (the grid's names, re-exported for one import place)
    MAX_RESOLUTION,
    Cell,
    MethodGrid,
    SweepSpec,
    check_material,
    parse_values,
    spec_from_args,
)
from .store import ResultStore, now, pack_maps

#: per-pixel maps are stored beside a cell (for heat maps) up to this many rays per side
MAX_MAP_RESOLUTION = 256
TRUTH = "exact"

# --- one cell ---------------------------------------------------------------------------------


@lru_cache(maxsize=4)
def _truth(material: str, size: int | None, theta: float, phi: float, scale: float,
           resolution: int, reference: str):
    # the grid is of mesh uv: with another reference plane the same uv is another ray (P0
    # moves by t_ref·V_uv), so the truth is traced for the cell's own plane
    field_ = load_field(material, size)
    view = registry.view_vector(theta, phi)
    return registry.trace(TRUTH, field_, start_points(resolution), view, scale=scale,
                          reference=reference)


def measure(cell: Cell) -> dict[str, Any]:
    """Measure one cell: returns ``{"row": ..., "maps": bytes | None, "images": {...}}``."""
    field_ = load_field(cell.material, cell.size)
    view = registry.view_vector(cell.theta, cell.phi)
    uv = start_points(cell.resolution)
    params = dict(cell.params)
    truth = _truth(cell.material, cell.size, cell.theta, cell.phi, cell.scale, cell.resolution,
                   cell.reference)
    # warm-up on one ray: the kernel's compile (or cache load) and the method's precomputation
    # are not part of the per-frame time (the kernels' inputs pass read-only and contiguous
    # whatever the number of rays, reliefkit._numba.frozen, so one ray gives the trace's types)
    registry.trace(cell.method, field_, uv[:1, :2], view, scale=cell.scale,
                   reference=cell.reference, **params)
    start = time.perf_counter()
    hits = registry.trace(cell.method, field_, uv, view, scale=cell.scale,
                          reference=cell.reference, **params)
    wall = time.perf_counter() - start
    acc = metrics.accuracy(field_, hits, truth, view, cell.scale)
    row: dict[str, Any] = {
        "key": cell.key, "method": cell.method, "params": cell.params_json,
        "material": cell.material, "size": field_.shape[1], "theta": cell.theta,
        "phi": cell.phi, "scale": cell.scale, "reference": cell.reference,
        "resolution": cell.resolution,
        **acc.stats(),
        **metrics.cost_stats(hits.fetches, "fetches"),
        **metrics.cost_stats(hits.iterations, "iterations"),
        "wall_s": wall, "rays_per_s": hits.t.size / wall if wall > 0 else None,
        "precompute_s": hits.precompute.seconds if hits.precompute else 0.0,
        "precompute_bytes": hits.precompute.nbytes if hits.precompute else 0,
        "finished_at": now(), "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    maps = None
    if cell.resolution <= MAX_MAP_RESOLUTION:
        maps = pack_maps({
            "error": acc.error.astype(np.float32),
            "hidden": acc.hidden,
            "converged": acc.converged,
            "fetches": hits.fetches.astype(np.int32),
            "iterations": hits.iterations.astype(np.int32),
        })
    images: dict[str, bytes] = {}
    if cell.images:
        image_row, images = imaging.measure_images(cell)
        row.update(image_row)
    return {"row": row, "maps": maps, "images": images}


# --- the sweep --------------------------------------------------------------------------------


def software_versions() -> dict[str, str]:
    """Versions of what produced the numbers (stored with each run, shown in reports)."""
    from importlib import metadata

    versions = {"python": platform.python_version(), "platform": platform.platform()}
    for package in ("reliefkit", "numpy", "numba", "scipy", "scikit-image", "flip-evaluator",
                    "matplotlib", "dask", "distributed", "imageio"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


@dataclass(frozen=True)
class SweepSummary:
    total: int
    skipped: int
    computed: int
    seconds: float


def run_sweep(spec: SweepSpec, database: str | os.PathLike[str], *, workers: int | None = None,
              scheduler: Any = None, progress: bool | None = None,
              on_cell: Callable[[Cell, dict[str, Any]], None] | None = None) -> SweepSummary:
    """Run every cell of ``spec`` not yet in ``database``, storing each as it finishes.

    Parameters
    ----------
    spec : SweepSpec
        The grid.
    database : path-like
        The SQLite results file (created if missing; reused to resume).
    workers : int, optional
        Local worker processes (default: all cores; 1 runs in this process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address: run the cells on that cluster instead.
    progress : bool, optional
        Progress on stderr: None (default) only when stderr is a terminal, True always (one
        line per cell without a terminal), False never.
    on_cell : callable, optional
        Called with each stored cell and its row (after the row is committed).

    Returns
    -------
    SweepSummary
        How many cells the grid has, how many were already stored, how many were computed.

    Raises
    ------
    ValueError
        A bad grid or a material that cannot be loaded, before the database is created.
    """
    cells = spec.cells()
    for material in spec.materials:  # a broken file fails here, not in a worker
        if Path(material).exists():
            load_material(material, spec.size)
    begun = time.perf_counter()
    with ResultStore(database) as store:
        done = store.keys()
        todo = [c for c in cells if c.key not in done]
        store.start_run(spec.to_dict(), software_versions(), len(cells), len(cells) - len(todo))
        executor = make_executor(workers, scheduler)
        computed = 0
        with _progress.progress("sweep", len(todo), enabled=progress,
                                transient=False) as advance:
            for cell, result in executor.run(measure, todo):
                store.add(result["row"], result["maps"], result["images"])
                computed += 1
                advance(cell.label)
                if on_cell is not None:
                    on_cell(cell, result["row"])
    return SweepSummary(len(cells), len(cells) - len(todo), computed,
                        time.perf_counter() - begun)
