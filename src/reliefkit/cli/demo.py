"""``reliefkit demo`` (what ``make demo`` runs): the paper's Figure 5 comparison on the default
material at a moderate (45°) and a grazing (80°) view, then the summary table.

The demo owns its output folder (``./reliefkit-out/`` by default) and overwrites its own files
there on every run.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .. import materials
from ._common import check_output_dir
from ._scene import scene_from_args
from .compare import DEFAULT_METHODS, compare_once, summary_table, table_console

VIEWS: tuple[float, ...] = (45.0, 80.0)

EXAMPLE = """examples:
  reliefkit demo
  reliefkit demo --out /tmp/demo --size 640x480
"""


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "demo",
        help="the paper's Figure 5 at 45° and 80° on the default material, with a table",
        description="Compare offset limiting (the paper's Fig. 5b), the paper's iterative "
        "method (5a), POM, iterative_robust and the exact reference on the default built-in "
        f"material ({materials.DEFAULT}) at 45° and 80°, write a PNG grid and an HTML page per "
        "view, and print the summary table.",
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--out", default="reliefkit-out", metavar="DIR",
                        help="output folder, created if missing (default ./reliefkit-out)")
    parser.add_argument("--size", default="320x240", metavar="WxH",
                        help="image resolution (default 320x240)")
    parser.add_argument("--texture-size", type=int, default=512, metavar="N",
                        help="resolution of the material (default 512)")
    parser.set_defaults(func=run)


def _compare_args(args: argparse.Namespace) -> argparse.Namespace:
    """The options of ``reliefkit compare`` at their defaults, with the demo's own."""
    return argparse.Namespace(
        methods=",".join(DEFAULT_METHODS), param=[], material=materials.DEFAULT,
        texture_size=args.texture_size, depth_map=False, addressing="wrap", scale=None,
        view=VIEWS[0], azimuth=30.0, size=args.size, surface="plane", tiling=None,
        borders=False, distance=None, fov=40.0, lights=None, reference_plane="bottom",
        shadows="none", shadow_steps=32, samples=1,
    )


def run(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    options = _compare_args(args)
    scene_from_args(options)  # a bad --size fails before anything is made
    folder = check_output_dir(args.out)
    material = materials.builtin(options.material, size=options.texture_size)
    rows, written = [], []
    for view in VIEWS:
        stem = Path(folder) / f"compare-{options.material}-{view:g}"
        png, page = stem.with_suffix(".png"), stem.with_suffix(".html")
        comparison = compare_once(options, material, view, png, page)
        rows.extend(comparison.rows())
        written += [png, page]
    table_console().print(summary_table(rows, title_text=(
        f"{options.material}, s = {material.default_scale:g}, φ = 30°, bottom plane, "
        f"{args.size} pixels: uv error vs exact (texels) and height fetches per pixel")))
    for path in written:
        print(f"wrote {path}")
    print(f"demo finished in {time.perf_counter() - start:.1f} s")
    return 0
