"""``reliefkit materials``: the built-in materials, and a thumbnail sheet on request."""

from __future__ import annotations

import argparse
import io
import json

import numpy as np
from rich.table import Table

from .. import materials
from .. import methods as registry
from .._atomic import write_bytes
from ..render import render
from ..render.output import quantize
from ..scene import DEFAULT_AZIMUTH, DEFAULT_VIEW, make_scene
from ._common import check_output, progress_bar
from .compare import table_console

EXAMPLE = """examples:
  reliefkit materials
  reliefkit materials --sheet materials.png --texture-size 256
"""
#: the method a sheet's render column uses: the reference when it is registered
SHEET_METHODS = ("exact", "relief", "pom", "iterative")


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "materials",
        help="list the built-in materials (and draw a thumbnail sheet)",
        description="List the built-in materials: name, size, addressing, default relief "
        "scale and what each is. With --sheet, draw one row per material: height map, albedo, "
        "normal map and a rendered view.",
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--sheet", metavar="FILE.png", help="write a thumbnail sheet")
    parser.add_argument("--texture-size", type=int, default=128, metavar="N",
                        help="material resolution for the sheet (default 128)")
    parser.add_argument("--view", type=float, default=DEFAULT_VIEW, metavar="DEG",
                        help=f"view angle of the sheet's renders (default {DEFAULT_VIEW:g})")
    parser.add_argument("--force", action="store_true", help="overwrite an existing sheet")
    parser.set_defaults(func=run)


def sheet_png(names: list[str], *, size: int, view: float) -> bytes:
    """One row per material: height, albedo, normal map, a render (PNG bytes)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    method = next(m for m in SHEET_METHODS if m in registry.names())
    scene = make_scene(view, DEFAULT_AZIMUTH, width=160, height=120)
    columns = ("height", "albedo", "normal map", f"{method}, θ = {view:g}°")
    fig = Figure(figsize=(2.0 * len(columns) + 0.4, 1.6 * len(names) + 0.5), dpi=100,
                 layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(names), len(columns), squeeze=False)
    with progress_bar("materials", total=len(names)) as advance:
        for row, name in enumerate(names):
            material = materials.builtin(name, size=size)
            normal = material.normal_map(material.default_scale)
            panels = (
                (material.height.heights, "gray"),
                (quantize(material.albedo, 8), None),
                (np.clip(normal * 0.5 + 0.5, 0, 1), None),
                (quantize(render(scene, material, method).image, 8), None),
            )
            for col, (image, cmap) in enumerate(panels):
                ax = axes[row, col]
                # texture rows run with v (row 0 at v ≈ 0): show +v up, as the image files are
                origin = "upper" if col == 3 else "lower"
                ax.imshow(image, cmap=cmap, vmin=0, vmax=1 if cmap else None, origin=origin,
                          interpolation="nearest")
                ax.set_xticks([])
                ax.set_yticks([])
                if row == 0:
                    ax.set_title(columns[col], fontsize=9)
            axes[row, 0].set_ylabel(f"{name}\ns = {material.default_scale:g}", fontsize=9)
            advance(name)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    return buffer.getvalue()


def run(args: argparse.Namespace) -> int:
    rows = materials.describe()
    target = None
    if args.sheet:
        target = check_output(args.sheet, force=args.force, suffixes=(".png",))
        if not 8 <= args.texture_size <= 1024:
            raise ValueError(f"--texture-size for a sheet must lie in [8, 1024], got "
                             f"{args.texture_size}")
    if args.json:
        print(json.dumps(rows, indent=2, default=str))
    else:
        table = Table(title="reliefkit built-in materials")
        for column in ("name", "size", "addressing", "default scale", "description"):
            table.add_column(column, overflow="fold")
        for row in rows:
            name = row["name"] + (" (default)" if row.get("default") else "")
            table.add_row(name, str(row["size"]), str(row["addressing"]),
                          f"{row['default_scale']:g}", str(row["description"]))
        table_console().print(table)
    if target is not None:
        write_bytes(target, sheet_png([r["name"] for r in rows], size=args.texture_size,
                                      view=args.view))
        print(f"wrote {target}")
    return 0
