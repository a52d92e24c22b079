"""Accuracy and cost of every registered method against ``exact`` (issue 2's core benchmark).

Parallel rays from an N×N grid of start points ``P0`` over one tile (default N = 256), the view
vector from θ and the azimuth φ = 30° (DESIGN §2); bricks, sine bumps and fBm heights (512²,
``reliefkit.materials.generators``, wrap); s = 0.05 and 0.1; θ = 0, 30, 45, 60, 75, 85°. For
every method at its defaults — the local methods from both reference planes, bottom and top —
it measures the uv error in texels against ``exact`` (mean, p95, share of rays more than 1 texel
off), height fetches (mean, p95, max, mean of 8×4-block maxima) and wall time (median of a few
runs). Then an error-vs-fetches sweep with fixed layer/iteration counts, and the issue's two
speed targets (pom overhead over bare bilinear sampling; ``exact`` at 80°). DESIGN §4's target
for ``iterative_robust`` (cost per warp on rays one texel apart, each peer's cheapest count by
bisection) is ``benchmarks/bench_target.py``.

Run ``python benchmarks/bench_methods.py`` (``--quick`` for a smoke run, ``--help`` for the
options). Results go to ``benchmarks/results/`` as CSV and JSON, each written atomically.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from rich import box
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import reliefkit as rk
from _common import ErrorStats, FetchStats, median_seconds, ray_grid, texel_error
from reliefkit._atomic import write_text
from reliefkit.materials import generators
from reliefkit.methods import REFERENCE_PLANES

MATERIALS = {"bricks": generators.bricks, "sine": generators.sine_bumps, "fbm": generators.fbm}
ANGLES = (0.0, 30.0, 45.0, 60.0, 75.0, 85.0)
SCALES = (0.05, 0.1)
PHI = 30.0
SWEEP_COUNTS = (1, 2, 4, 8, 16, 32, 64, 128)
#: the angles of DESIGN §4's target
SWEEP_ANGLES = (60.0, 75.0, 85.0)
#: the parameter that fixes each swept method's layer / step / iteration count
SWEEP_PARAM = {
    "iterative": "max_iterations",
    "pom": "layers",
    "relief": "layers",
    "secant": "layers",
    "cone": "cone_steps",
    "qdm": "max_iterations",
    "maxmip": "max_iterations",
    "iterative_robust": "max_steps",
}
RESULTS = Path(__file__).resolve().parent / "results"


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--methods", nargs="+", metavar="NAME",
                        help="methods to measure (default: every registered one)")
    parser.add_argument("--materials", nargs="+", choices=tuple(MATERIALS), metavar="NAME",
                        help=f"height fields (default: {' '.join(MATERIALS)})")
    parser.add_argument("--angles", nargs="+", type=float, metavar="DEG",
                        help="view angles θ in degrees (default: 0 30 45 60 75 85)")
    parser.add_argument("--scales", nargs="+", type=float, metavar="S",
                        help="relief scales s (default: 0.05 0.1)")
    parser.add_argument("--size", type=int, metavar="N", help="N×N rays (default 256)")
    parser.add_argument("--heights", type=int, metavar="N",
                        help="N×N texels of each height field (default 512)")
    parser.add_argument("--repeats", type=int, metavar="K",
                        help="timed runs per measurement, the median is kept (default 3)")
    parser.add_argument("--sweep-counts", nargs="*", type=int, metavar="N",
                        help="fixed layer/iteration counts of the sweep (default 1 2 4 … 128; "
                        "none: no sweep)")
    parser.add_argument("--sweep-angles", nargs="+", type=float, metavar="DEG",
                        help="view angles of the sweep (default 60 75 85)")
    parser.add_argument("--no-targets", action="store_true",
                        help="skip the speed targets (pom overhead, exact at 80°)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: 64² rays, 128² heights, θ = 0 60 85, s = 0.1, one "
                        "timed run, a short sweep")
    parser.add_argument("--out", type=Path, default=RESULTS,
                        help="folder for the CSV and JSON results (default benchmarks/results)")
    args = parser.parse_args(argv)
    quick = args.quick
    defaults = {
        "size": 64 if quick else 256,
        "heights": 128 if quick else 512,
        "angles": [0.0, 60.0, 85.0] if quick else list(ANGLES),
        "scales": [0.1] if quick else list(SCALES),
        "repeats": 1 if quick else 3,
        "sweep_counts": [1, 8, 32] if quick else list(SWEEP_COUNTS),
        "sweep_angles": [85.0] if quick else list(SWEEP_ANGLES),
        "materials": list(MATERIALS),
        "methods": rk.methods(),
    }
    for key, value in defaults.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    unknown = sorted(set(args.methods) - set(rk.methods()))
    if unknown:
        parser.error(f"unknown method {unknown[0]!r} (valid: {', '.join(rk.methods())})")
    if "exact" not in rk.methods():
        parser.error("the ground truth 'exact' is not registered")
    for name in ("size", "heights", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1")
    for theta in [*args.angles, *args.sweep_angles]:
        if not 0.0 <= theta < 90.0:
            parser.error(f"view angles must lie in [0, 90), got {theta:g}")
    if any(s <= 0 for s in args.scales):
        parser.error("scales must be positive")
    if any(n < 1 for n in args.sweep_counts):
        parser.error("sweep counts must be at least 1")
    return args


def height_field(name: str, size: int) -> rk.HeightField:
    return rk.HeightField(MATERIALS[name](size), "wrap", name=name)


def variants(methods: Sequence[str]) -> list[tuple[str, str]]:
    """(method, reference) pairs: the local methods from both planes, the others once."""
    out = []
    for name in methods:
        refs = ("bottom", "top") if rk.get(name).local else ("bottom",)
        out.extend((name, ref) for ref in refs)
    return out


def sweep_variants(methods: Sequence[str]) -> list[tuple[str, str, str]]:
    """(method, reference, parameter) triples of the sweep, for the registered methods."""
    out = []
    for name in methods:
        param = SWEEP_PARAM.get(name)
        if param is None:
            continue
        if param not in rk.get(name).defaults():
            print(f"note: {name} has no parameter {param!r}; left out of the sweep",
                  file=sys.stderr)
            continue
        refs = ("bottom", "top") if rk.get(name).local else ("bottom",)
        out.extend((name, ref, param) for ref in refs)
    return out


class Scene:
    """One (material, scale, angle) configuration: the rays and the exact hits."""

    def __init__(self, field: rk.HeightField, size: int, scale: float, theta: float) -> None:
        self.field = field
        self.scale = scale
        self.theta = theta
        self.view = rk.view_vector(theta, PHI)
        self.p0 = ray_grid(size)
        self.t_max = scale / self.view[2]
        self.exact = rk.trace("exact", field, self.p0, self.view, scale=scale)

    def uv_mesh(self, reference: str) -> np.ndarray:
        """The mesh coordinate of each ray for ``reference``, so that P0 stays the grid."""
        return self.p0 + REFERENCE_PLANES[reference] * self.t_max * self.view[:2]

    def trace(self, name: str, reference: str, **params: Any) -> rk.Hits:
        return rk.trace(name, self.field, self.uv_mesh(reference), self.view, scale=self.scale,
                        reference=reference, **params)

    def key(self) -> dict[str, Any]:
        return {"material": self.field.name, "scale": self.scale, "theta": self.theta}

    def measure(self, hits: rk.Hits) -> dict[str, Any]:
        errors = ErrorStats.of(texel_error(self.field, hits.uv, self.exact.uv))
        fetches = FetchStats.of(hits.fetches)
        return {
            "err_mean": errors.mean, "err_p95": errors.p95, "over_1": errors.over_1,
            "fetch_mean": fetches.mean, "fetch_p95": fetches.p95, "fetch_max": fetches.max,
            "fetch_block": fetches.block_max, "iter_mean": float(hits.iterations.mean()),
            "converged": float(hits.converged.mean()),
        }


def run_methods(scene: Scene, pairs, repeats: int, progress, task) -> list[dict[str, Any]]:
    rows = []
    for name, reference in pairs:
        hits = scene.trace(name, reference)  # also warms up (compiles, prepares)
        seconds = median_seconds(lambda n=name, r=reference: scene.trace(n, r), repeats)
        row = {**scene.key(), "method": name, "reference": reference, **scene.measure(hits),
               "ms": 1e3 * seconds}
        if hits.precompute is not None:
            row["precompute"] = hits.precompute.name
            row["precompute_s"] = hits.precompute.seconds
            row["precompute_bytes"] = hits.precompute.nbytes
        rows.append(row)
        progress.advance(task)
    return rows


def run_sweep(scene: Scene, triples, counts, progress, task) -> list[dict[str, Any]]:
    rows = []
    for name, reference, param in triples:
        for count in counts:
            start = time.perf_counter()
            hits = scene.trace(name, reference, **{param: count})
            seconds = time.perf_counter() - start
            rows.append({**scene.key(), "method": name, "reference": reference, "param": param,
                         "count": count, **scene.measure(hits), "ms": 1e3 * seconds})
            progress.advance(task)
    return rows


def speed_targets(fields, size: int, repeats: int) -> dict[str, Any]:
    """The issue's CPU targets: pom's overhead over bare sampling, and exact at 80°."""
    out: dict[str, Any] = {"pom_overhead": [], "exact_80": []}
    s = 0.1
    p0 = ray_grid(size)
    view60, view80 = rk.view_vector(60.0, PHI), rk.view_vector(80.0, PHI)
    pom_params = {"scale": s, "layers": 32, "early_exit": False}
    # the very points pom reads: its 33 layers t_k = t_max·(1 − k/32) on every ray
    t = (s / view60[2]) * (1.0 - np.arange(33) / 32.0)
    points = (p0.reshape(-1, 1, 2) + t[None, :, None] * view60[:2]).reshape(-1, 2)
    exact_grid = ray_grid(512 if size >= 256 else size)  # the target is stated for 512² rays
    for field in fields:
        def pom(f=field):
            return rk.trace("pom", f, p0, view60, **pom_params)

        def sample(f=field):
            return f.sample(points)

        def exact(f=field):
            return rk.trace("exact", f, exact_grid, view80, scale=s)

        hits = pom()
        assert points.shape[0] == int(hits.fetches.sum()), "pom read other points than assumed"
        sample()
        exact()
        # interleaved, so that a change in the machine's load hits both sides of the ratio
        pom_times, sample_times = [], []
        for _ in range(max(5, repeats)):
            pom_times.append(median_seconds(pom, 1))
            sample_times.append(median_seconds(sample, 1))
        pom_s, sample_s = float(np.median(pom_times)), float(np.median(sample_times))
        exact_s = median_seconds(exact, repeats)
        out["pom_overhead"].append({"material": field.name, "rays": p0.shape[0] ** 2,
                                    "fetches": points.shape[0], "pom_ms": 1e3 * pom_s,
                                    "sample_ms": 1e3 * sample_s, "ratio": pom_s / sample_s,
                                    "met": bool(pom_s <= 1.2 * sample_s)})
        out["exact_80"].append({"material": field.name, "rays": exact_grid.shape[0] ** 2,
                                "seconds": exact_s, "met": bool(exact_s <= 5.0)})
    return out


def csv_text(rows: list[dict[str, Any]]) -> str:
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def label(row: dict[str, Any]) -> str:
    return row["method"] if row["reference"] == "bottom" else f"{row['method']} (top)"


def pivot(title: str, rows, angles, cell) -> Table:
    table = Table(title=title, box=box.MARKDOWN, title_justify="left")
    table.add_column("method")
    for theta in angles:
        table.add_column(f"θ={theta:g}°", justify="right")
    order = list(dict.fromkeys(label(r) for r in rows))
    index = {(label(r), r["theta"]): r for r in rows}
    for name in order:
        table.add_row(name, *(cell(index[(name, t)]) if (name, t) in index else "—"
                              for t in angles))
    return table


def print_report(console: Console, args, main_rows, sweep_rows, speed) -> None:
    console.print(f"[b]reliefkit {rk.__version__}[/b] — {args.size}² rays, {args.heights}² "
                  f"heights, φ = {PHI:g}°, timing: median of {args.repeats}")
    for material in args.materials:
        for scale in args.scales:
            rows = [r for r in main_rows if r["material"] == material and r["scale"] == scale]
            console.print(pivot(
                f"{material}, s = {scale:g}: uv error in texels vs exact — mean / p95 / "
                "share > 1 texel", rows, args.angles,
                lambda r: f"{r['err_mean']:.2f} / {r['err_p95']:.2f} / {100 * r['over_1']:.1f}%"))
            console.print(pivot(
                f"{material}, s = {scale:g}: fetches per ray — mean/p95/max/8×4-block max · "
                "wall time in ms", rows, args.angles,
                lambda r: (f"{r['fetch_mean']:.1f}/{r['fetch_p95']:.0f}/{r['fetch_max']}/"
                           f"{r['fetch_block']:.1f} · {r['ms']:.0f}")))
    if sweep_rows:
        for material in args.materials:
            for scale in args.scales:
                for theta in args.sweep_angles:
                    rows = [r for r in sweep_rows if r["material"] == material
                            and r["scale"] == scale and r["theta"] == theta]
                    if not rows:
                        continue
                    table = Table(title=f"sweep {material}, s = {scale:g}, θ = {theta:g}°: "
                                  "share > 1 texel · mean fetches", box=box.MARKDOWN,
                                  title_justify="left")
                    table.add_column("method · swept parameter")
                    for count in args.sweep_counts:
                        table.add_column(str(count), justify="right")
                    names = list(dict.fromkeys((label(r), r["param"]) for r in rows))
                    index = {(label(r), r["count"]): r for r in rows}
                    for name, param in names:
                        table.add_row(f"{name} · {param}", *(
                            f"{100 * index[(name, n)]['over_1']:.1f}% · "
                            f"{index[(name, n)]['fetch_mean']:.1f}"
                            for n in args.sweep_counts))
                    console.print(table)
    if speed:
        table = Table(title="speed targets", box=box.MARKDOWN, title_justify="left")
        for column in ("target", "material", "measured", "met"):
            table.add_column(column)
        for r in speed["pom_overhead"]:
            table.add_row("pom 32 layers, no early exit ≤ 1.2× bare sampling", r["material"],
                          f"{r['pom_ms']:.1f} ms vs {r['sample_ms']:.1f} ms "
                          f"({r['ratio']:.2f}×, {r['fetches']} fetches)",
                          "yes" if r["met"] else "NO")
        for r in speed["exact_80"]:
            table.add_row(f"exact at 80° on {r['rays']} rays ≤ 5 s", r["material"],
                          f"{r['seconds']:.2f} s", "yes" if r["met"] else "NO")
        console.print(table)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    console = Console(width=240)
    pairs = variants([m for m in args.methods if m != "exact"] + ["exact"])
    triples = sweep_variants(args.methods) if args.sweep_counts else []
    n_configs = len(args.materials) * len(args.scales)
    total = n_configs * (len(args.angles) * len(pairs)
                         + len(args.sweep_angles) * len(triples) * len(args.sweep_counts))
    main_rows: list[dict[str, Any]] = []
    sweep_rows: list[dict[str, Any]] = []
    started = time.perf_counter()
    fields = {}
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=True) as progress:
        task = progress.add_task("benchmark", total=total)
        for material in args.materials:
            fields[material] = field = height_field(material, args.heights)
            for scale in args.scales:
                for theta in args.angles:
                    progress.update(task, description=f"{material} s={scale:g} θ={theta:g}°")
                    scene = Scene(field, args.size, scale, theta)
                    main_rows += run_methods(scene, pairs, args.repeats, progress, task)
                for theta in args.sweep_angles if triples else ():
                    progress.update(task, description=f"sweep {material} s={scale:g} "
                                    f"θ={theta:g}°")
                    scene = Scene(field, args.size, scale, theta)
                    sweep_rows += run_sweep(scene, triples, args.sweep_counts, progress, task)
    speed = {} if args.no_targets else speed_targets(list(fields.values()), args.size,
                                                     args.repeats)
    print_report(console, args, main_rows, sweep_rows, speed)
    elapsed = time.perf_counter() - started

    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "bench_methods.csv", csv_text(main_rows))
    if sweep_rows:
        write_text(args.out / "bench_methods_sweep.csv", csv_text(sweep_rows))
    config = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    document = {
        "config": {**config, "phi": PHI, "reliefkit": rk.__version__,
                   "python": platform.python_version(), "machine": platform.machine(),
                   "seconds": elapsed},
        "methods": main_rows, "sweep": sweep_rows, "speed": speed,
        "metrics": {"errors": list(ErrorStats.__dataclass_fields__),
                    "fetches": list(asdict(FetchStats(0, 0, 0, 0)))},
    }
    write_text(args.out / "bench_methods.json", json.dumps(document, indent=1))
    console.print(f"{len(main_rows)} measurements, {len(sweep_rows)} sweep points in "
                  f"{elapsed:.0f} s; results in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
