"""Relief on curved surfaces: every method with and without the silhouettes option, against the
curved ground truth (the eye ray against the displaced surface, traced in 3-D).

For the sphere and the torus at three curvatures (the texture repeats 16, 8 and 4 times around,
so one texture unit spans 2π/16 … 2π/4 radians of the surface) and one view of each, every
method that supports ``silhouettes`` is rendered with it off and on (CPU backend, ``bricks``
at 256², s = 0.05) and measured against ``reliefkit.evaluate.curved.trace_curved``:

- share of pixels more than 1 texel off, over the pixels both cover, in all and binned by the
  pixel's own view angle θ = arccos V_h (30°, 45°, 60°, 75°, 85°, each ±5°);
- silhouette error: pixels wrongly covered or uncovered, as a share of the true outline's length;
- cost per warp: the mean over the 8×4 pixel blocks that trace any ray of each block's maximum
  fetches (a ray that leaves the volume pays for what it read).

Run: ``.venv/bin/python benchmarks/bench_curved.py [--size 256] [--reference top]
[--out results.json]``; finished rows are kept in ``--out`` and skipped when it is run again.
Prints a Markdown table (docs/curved.md).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import reliefkit as rk
from reliefkit._atomic import write_text
from reliefkit.evaluate.curved import curved_errors, trace_curved
from reliefkit.render import render
from reliefkit.scene import Sphere, Torus, generate_rays, make_scene

METHODS = ("steep", "pom", "relief", "secant", "iterative", "parallax", "offset_limiting",
           "angle_offset", "cone", "qdm", "maxmip", "iterative_robust")
TILINGS = (16.0, 8.0, 4.0)
ANGLES = (30.0, 45.0, 60.0, 75.0, 85.0)
VIEWS = {"sphere": (30.0, 20.0), "torus": (55.0, 30.0)}


def surface(name: str, tiling: float):
    if name == "sphere":
        return Sphere(radius=0.5, tiling=tiling)
    return Torus(tube=0.25, tiling=tiling, tube_tiling=tiling / 2.0)


def warp_cost(fetches: np.ndarray, traced: np.ndarray) -> float:
    """Mean over 8×4 blocks that trace any ray of each block's maximum fetches."""
    rows, cols = fetches.shape
    pad_r, pad_c = -rows % 4, -cols % 8
    f = np.pad(fetches, ((0, pad_r), (0, pad_c))).reshape((rows + pad_r) // 4, 4,
                                                           (cols + pad_c) // 8, 8)
    t = np.pad(traced, ((0, pad_r), (0, pad_c))).reshape(f.shape)
    maxima = f.max(axis=(1, 3))
    used = t.any(axis=(1, 3))
    return float(maxima[used].mean())


def view_angles(scene, method_rays) -> np.ndarray:
    """Per pixel, the angle (degrees) between the view vector and the surface normal."""
    angle = np.full(scene.camera.width * scene.camera.height, np.nan)
    angle[method_rays.pixel] = np.degrees(np.arccos(np.clip(method_rays.view[:, 2], -1, 1)))
    return angle.reshape(scene.camera.shape)


def measure(name: str, tiling: float, method: str, silhouettes: bool, *, size: int,
            resolution: int, reference: str, scale: float, cache: dict) -> dict:
    theta, azimuth = VIEWS[name]
    scene = make_scene(theta, azimuth, width=resolution, height=resolution,
                       surface=surface(name, tiling))
    material = rk.materials.builtin("bricks", size=size)
    key = (name, tiling, reference, scale, size, resolution)
    if key not in cache:
        cache.clear()
        cache[key] = trace_curved(scene, material.height, scale=scale, reference=reference)
    truth = cache[key]
    result = render(scene, material, method, scale=scale, reference=reference,
                    silhouettes=silhouettes)
    errors = curved_errors(result, truth, material.height)
    angle = view_angles(scene, generate_rays(scene))
    both = result.mask & truth.hit
    row = {"surface": name, "tiling": tiling, "method": method, "silhouettes": silhouettes,
           "reference": reference, "pixels": errors["pixels"],
           "share_over_1": errors["share_over_1"],
           "silhouette_error": errors["silhouette_error"],
           "warp_fetches": warp_cost(result.fetches, result.covered),
           "seconds": result.seconds["trace"]}
    for target in ANGLES:
        inside = both & (np.abs(angle - target) <= 5.0)
        values = errors["error"][inside]
        row[f"over_1_{target:g}"] = float((values > 1.0).mean()) if values.size else None
    return row


def percent(value) -> str:
    return "—" if value is None else f"{100 * value:.1f}"


def table(rows: list[dict]) -> str:
    head = ("| surface | texture repeats | method | silhouettes | > 1 texel % | "
            + " | ".join(f"{a:g}°" for a in ANGLES)
            + " | silhouette error % | fetches per warp |")
    rule = "|" + "---|" * (7 + len(ANGLES))
    lines = [head, rule]
    for r in rows:
        lines.append(
            f"| {r['surface']} | {r['tiling']:g} | {r['method']} | "
            f"{'on' if r['silhouettes'] else 'off'} | {percent(r['share_over_1'])} | "
            + " | ".join(percent(r[f"over_1_{a:g}"]) for a in ANGLES)
            + f" | {100 * r['silhouette_error']:.1f} | {r['warp_fetches']:.1f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=256, help="material size in texels")
    parser.add_argument("--resolution", type=int, default=256, help="image side in pixels")
    parser.add_argument("--reference", default="top", choices=("top", "bottom", "middle"))
    parser.add_argument("--scale", type=float, default=0.05)
    parser.add_argument("--surface", action="append", choices=tuple(VIEWS))
    parser.add_argument("--method", action="append", choices=METHODS)
    parser.add_argument("--out", type=Path, default=None, help="JSON of rows (resumable)")
    args = parser.parse_args()
    done: list[dict] = []
    if args.out is not None and args.out.exists():
        done = json.loads(args.out.read_text())

    def ident(r):
        return (r["surface"], r["tiling"], r["method"], r["silhouettes"], r["reference"])

    finished = {ident(r) for r in done}
    start = time.perf_counter()
    truths: dict = {}
    for name in args.surface or tuple(VIEWS):
        for tiling in TILINGS:
            for method in args.method or METHODS:
                for silhouettes in (False, True):
                    if (name, tiling, method, silhouettes, args.reference) in finished:
                        continue
                    done.append(measure(name, tiling, method, silhouettes, size=args.size,
                                        resolution=args.resolution, reference=args.reference,
                                        scale=args.scale, cache=truths))
                    if args.out is not None:
                        write_text(args.out, json.dumps(done, indent=1))
    rows = [r for r in done if r["reference"] == args.reference]
    print(f"bricks {args.size}², s = {args.scale:g}, {args.reference} reference plane, "
          f"{args.resolution}² pixels, CPU backend")
    print(table(rows))
    print(f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
