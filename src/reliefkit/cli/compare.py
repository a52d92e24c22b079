"""``reliefkit compare``: the paper's Figure 5 and more — one scene, several methods, each beside
its error against ``exact``.

The paper's Figure 5 sets (a) its iterative method beside (b) traditional parallax mapping
(``offset_limiting``, Welsh 2004). This adds ``pom`` (Tatarchuk 2006), reliefkit's
``iterative_robust`` and the ``exact`` reference, each with a heat map of its texture-coordinate
error in texels and a caption (mean error, share of pixels more than 1 texel off, mean fetches).
The output is one PNG grid (matplotlib) and a small self-contained HTML page beside it.

On a curved surface (``--surface sphere``, ``torus``, ``cylinder`` or a mesh file) the reference
is the curved ground truth (``reliefkit.evaluate.curved``: the eye ray against the displaced
surface in 3-D), shown last; every method, ``exact`` included, is measured against it, and the
captions add the silhouette error (pixels wrongly covered or uncovered, as a share of the true
outline's length).
"""

from __future__ import annotations

import argparse
import base64
import dataclasses
import html
import io
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich import box
from rich.console import Console
from rich.table import Table

from .. import methods as registry
from .._atomic import write_bytes, write_text
from ..render import RenderResult, render
from ..render.output import encode_png, quantize
from ..scene import Scene
from ._common import (
    add_material_options,
    add_param_options,
    add_scene_options,
    check_output,
    load_material,
    params_by_method,
    progress_bar,
    scene_from_args,
)

#: the methods of the comparison, in the order they are shown
DEFAULT_METHODS: tuple[str, ...] = ("offset_limiting", "iterative", "pom", "iterative_robust",
                                    "exact")
LABELS: dict[str, str] = {
    "offset_limiting": "offset_limiting — traditional parallax (paper's Fig. 5b)",
    "iterative": "iterative — the paper's method (Fig. 5a)",
    "pom": "pom — parallax occlusion mapping",
    "iterative_robust": "iterative_robust — reliefkit",
    "exact": "exact — the reference",
    "curved_truth": "curved ground truth — traced in 3-D",
}
#: error heat maps saturate here (texels)
ERROR_LIMIT = 4.0

EXAMPLE = """examples:
  reliefkit compare --material bricks --view 75 -o compare.png
  reliefkit compare --view 80 --methods parallax,iterative,exact --size 640x480 -o fig5.png
  reliefkit compare --surface sphere --reference-plane top --silhouettes true -o sphere.png
"""


@dataclass
class Comparison:
    """The renders of one scene by several methods, each with its error against ``exact``."""

    scene: Scene
    material: str
    scale: float
    reference: str
    view: float
    azimuth: float
    results: list[RenderResult] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: per method, on a curved surface: the silhouette error against the curved ground truth
    silhouette: dict[str, float] = field(default_factory=dict)

    def rows(self) -> list[dict[str, Any]]:
        """One summary row per method (what the table, the captions and the page show)."""
        rows = []
        for result in self.results:
            stats = result.summary()
            rows.append({
                "method": result.method,
                "view": self.view,
                "mean_error": stats.get("mean_error", float("nan")),
                "p95_error": stats.get("p95_error", float("nan")),
                "share_over_1": stats.get("share_over_1", float("nan")),
                "mean_fetches": stats.get("mean_fetches", float("nan")),
                "p95_fetches": stats.get("p95_fetches", float("nan")),
                "converged_share": stats.get("converged_share", float("nan")),
                "seconds": result.seconds.get("trace", float("nan")),
                "silhouette_error": self.silhouette.get(result.method, float("nan")),
            })
        return rows


def run_comparison(
    scene: Scene,
    material,
    methods: Sequence[str] = DEFAULT_METHODS,
    *,
    view: float = float("nan"),
    azimuth: float = float("nan"),
    scale: float | None = None,
    reference: str = "bottom",
    shadows: str | None = None,
    params: dict[str, dict[str, Any]] | None = None,
    samples: int = 1,
    advance: Callable[[str], None] | None = None,
) -> Comparison:
    """Render ``scene`` with each registered method of ``methods`` and ``exact``.

    ``exact`` is traced once; every other method's error is its uv distance to that, in texels
    (DESIGN §2). A method not registered is skipped with a note.
    """
    params = params or {}
    available = [m for m in methods if m in registry.names()]
    notes = [f"method {m!r} is not registered in this build of reliefkit; skipped"
             for m in methods if m not in registry.names()]
    if scene.surface.curved:
        return _curved_comparison(scene, material, available, notes, view=view, azimuth=azimuth,
                                  scale=scale, reference=reference, shadows=shadows,
                                  params=params, samples=samples, advance=advance)
    truth = render(scene, material, "exact", scale=scale, reference=reference, shadows=shadows,
                   with_error=True, samples=samples, **params.get("exact", {}))
    field_ = truth_field(material)
    comparison = Comparison(scene=scene, material=truth.material, scale=truth.scale,
                            reference=reference, view=view, azimuth=azimuth, notes=notes)
    for name in available:
        if name == "exact":
            result = truth
        else:
            result = render(scene, material, name, scale=scale, reference=reference,
                            shadows=shadows, samples=samples, **params.get(name, {}))
            error = np.full(result.t.shape, np.nan)
            covered = result.covered
            error[covered] = field_.distance_texels(result.uv[covered], truth.uv[covered])
            result.error = error
        comparison.results.append(result)
        if advance is not None:
            advance(name)
    return comparison


def _curved_comparison(scene: Scene, material, methods: Sequence[str], notes: list[str], *,
                       view: float, azimuth: float, scale: float | None, reference: str,
                       shadows: str | None, params: dict[str, dict[str, Any]], samples: int,
                       advance: Callable[[str], None] | None) -> Comparison:
    """The comparison on a curved surface: every method against the curved ground truth."""
    from ..evaluate.curved import render_curved_truth, silhouette_error
    from ..render import _downsample

    if samples > 1:
        big = dataclasses.replace(scene, camera=dataclasses.replace(
            scene.camera, width=scene.camera.width * samples,
            height=scene.camera.height * samples))
        truth = _downsample(render_curved_truth(big, material, scale=scale, reference=reference,
                                                shadows=shadows), samples)
    else:
        truth = render_curved_truth(scene, material, scale=scale, reference=reference,
                                    shadows=shadows)
    field_ = truth_field(material)
    comparison = Comparison(scene=scene, material=truth.material, scale=truth.scale,
                            reference=reference, view=view, azimuth=azimuth, notes=notes)
    wanted = any(p.get("silhouettes") for p in params.values())
    for name in methods:
        own = registry.get(name).resolve(params.get(name, {}))
        if wanted and "silhouettes" not in own:
            notes.append(f"{name} does not support silhouettes yet; drawn without")
        result = render(scene, material, name, scale=scale, reference=reference,
                        shadows=shadows, samples=samples, **params.get(name, {}))
        both = result.mask & truth.mask
        error = np.full(result.t.shape, np.nan)
        error[both] = field_.distance_texels(result.uv[both], truth.uv[both])
        result.error = error
        comparison.silhouette[name] = silhouette_error(result.mask, truth.mask)
        comparison.results.append(result)
        if advance is not None:
            advance(name)
    comparison.silhouette["curved_truth"] = 0.0
    comparison.results.append(truth)
    return comparison


def truth_field(material):
    from ..render.cpu import as_material
    return as_material(material).height


def caption(row: dict[str, Any]) -> str:
    text = (f"mean error {row['mean_error']:.3f} texels\n"
            f"{100 * row['share_over_1']:.2f}% > 1 texel · {row['mean_fetches']:.1f} fetches")
    if np.isfinite(row.get("silhouette_error", float("nan"))):
        text += f"\nsilhouette error {100 * row['silhouette_error']:.1f}% of the outline"
    return text


def title(comparison: Comparison) -> str:
    return (f"{comparison.material}: θ = {comparison.view:g}°, φ = {comparison.azimuth:g}°, "
            f"s = {comparison.scale:g}, {comparison.reference} reference plane")


def figure_png(comparison: Comparison) -> bytes:
    """The grid: renders on top, error heat maps with captions below (PNG bytes)."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    count = len(comparison.results)
    height, width = comparison.results[0].image.shape[:2]
    panel = 3.2
    fig = Figure(figsize=(panel * count + 0.8, 2 * panel * height / width + 1.1), dpi=100,
                 layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, count, squeeze=False)
    cmap = colormaps["magma"].with_extremes(bad=(0.85, 0.85, 0.85))
    heat = None
    for col, (result, row) in enumerate(zip(comparison.results, comparison.rows(),
                                            strict=True)):
        top, bottom = axes[0, col], axes[1, col]
        top.imshow(quantize(result.image, 8), interpolation="nearest")
        top.set_title(LABELS.get(result.method, result.method), fontsize=8)
        error = np.where(result.covered, result.error, np.nan)
        heat = bottom.imshow(np.clip(error, 0.0, ERROR_LIMIT), cmap=cmap, vmin=0.0,
                             vmax=ERROR_LIMIT, interpolation="nearest")
        bottom.set_title(caption(row), fontsize=8)
        for ax in (top, bottom):
            ax.set_xticks([])
            ax.set_yticks([])
    reference = "the curved ground truth" if comparison.silhouette else "exact"
    fig.colorbar(heat, ax=list(axes[:, -1]), fraction=0.05, pad=0.02, shrink=0.6,
                 label=f"uv error vs {reference} (texels, clipped at {ERROR_LIMIT:g})")
    fig.suptitle(title(comparison), fontsize=10)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    return buffer.getvalue()


def _data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def page_html(comparison: Comparison, grid_png: bytes) -> str:
    """A small self-contained HTML page: the grid, one render per method, and the table."""
    rows = comparison.rows()
    cells = "".join(
        f"<tr><td>{html.escape(r['method'])}</td><td>{r['mean_error']:.3f}</td>"
        f"<td>{r['p95_error']:.3f}</td><td>{100 * r['share_over_1']:.2f}%</td>"
        f"<td>{r['mean_fetches']:.2f}</td><td>{r['p95_fetches']:.0f}</td>"
        f"<td>{100 * r['converged_share']:.1f}%</td></tr>"
        for r in rows)
    figures = "".join(
        f'<figure><img src="{_data_uri(encode_png(quantize(r.image, 8)))}" '
        f'alt="{html.escape(r.method)}"><figcaption>{html.escape(LABELS.get(r.method, r.method))}'
        f"<br>{html.escape(caption(row)).replace(chr(10), '<br>')}</figcaption></figure>"
        for r, row in zip(comparison.results, rows, strict=True))
    notes = "".join(f"<p class=note>{html.escape(n)}</p>" for n in comparison.notes)
    heading = html.escape(title(comparison))
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>reliefkit compare — {heading}</title>
<style>
body {{ font: 14px/1.4 system-ui, sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: .25em .6em; text-align: right; }}
td:first-child {{ text-align: left; }}
figure {{ display: inline-block; margin: 0 1em 1em 0; vertical-align: top; }}
figcaption {{ font-size: 12px; max-width: 20em; }}
img.grid {{ max-width: 100%; }}
.note {{ color: #a40; }}
</style></head><body>
<h1>{heading}</h1>
<p>The paper's Figure 5 — (a) its iterative method, (b) traditional parallax mapping (offset
limiting) — with parallax occlusion mapping, reliefkit's iterative_robust and the exact reference.
Error is the distance of each pixel's found texture coordinate from the exact one, in texels of
the height map; fetches are height reads per pixel.</p>
{notes}
<table><tr><th>method</th><th>mean error (texels)</th><th>p95 error</th><th>&gt; 1 texel</th>
<th>mean fetches</th><th>p95 fetches</th><th>converged</th></tr>
{cells}</table>
<img class="grid" src="{_data_uri(grid_png)}" alt="comparison grid">
<div>{figures}</div>
</body></html>
"""


def summary_table(rows: Sequence[dict[str, Any]], *, title_text: str) -> Table:
    table = Table(title=title_text, box=box.SIMPLE_HEAD)
    curved = any(np.isfinite(r.get("silhouette_error", float("nan"))) for r in rows)
    columns = ["θ", "method", "mean err (tx)", "p95 err", "> 1 tx", "fetches", "p95 f",
               "converged", "trace s"]
    if curved:
        columns.append("silhouette err")
    for column in columns:
        table.add_column(column, justify="left" if column == "method" else "right",
                         no_wrap=True)
    for r in rows:
        cells = [f"{r['view']:g}°", r["method"], f"{r['mean_error']:.3f}",
                 f"{r['p95_error']:.3f}", f"{100 * r['share_over_1']:.2f}%",
                 f"{r['mean_fetches']:.2f}", f"{r['p95_fetches']:.0f}",
                 f"{100 * r['converged_share']:.1f}%", f"{r['seconds']:.2f}"]
        if curved:
            cells.append(f"{100 * r['silhouette_error']:.1f}%")
        table.add_row(*cells)
    return table


def table_console() -> Console:
    """stdout; a pipe or file gets 120 columns so the table is not folded at 80."""
    console = Console()
    return console if console.is_terminal else Console(width=120)


def write_comparison(comparison: Comparison, png_path: Path, html_path: Path) -> None:
    grid = figure_png(comparison)
    write_bytes(png_path, grid)
    write_text(html_path, page_html(comparison, grid))


def parse_methods(text: str) -> list[str]:
    methods = [m.strip() for m in text.split(",") if m.strip()]
    if not methods:
        raise ValueError("--methods needs at least one method name")
    known = set(registry.names()) | set(DEFAULT_METHODS)
    for name in methods:
        if name not in known:
            registry.get(name)  # a ValueError listing the valid names
    return methods


def compare_once(args: argparse.Namespace, material, view: float, png_path: Path,
                 html_path: Path) -> Comparison:
    methods = parse_methods(args.methods)
    params = params_by_method(args, [m for m in methods if m in registry.names()])
    scene = scene_from_args(args, view=view)
    with progress_bar(f"θ = {view:g}°", total=len(methods)) as advance:
        comparison = run_comparison(scene, material, methods, view=view, azimuth=args.azimuth,
                                    scale=args.scale, reference=args.reference_plane,
                                    shadows=args.shadows, params=params,
                                    samples=args.samples, advance=advance)
    for note in comparison.notes:
        print(f"reliefkit: note: {note}", file=sys.stderr)
    if not comparison.results:
        raise ValueError("none of the methods to compare is registered")
    write_comparison(comparison, png_path, html_path)
    return comparison


def add_compare_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS), metavar="A,B,...",
                        help=f"methods to compare (default {','.join(DEFAULT_METHODS)})")
    add_material_options(parser)


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "compare",
        help="the paper's Figure 5: methods side by side with error heat maps vs exact",
        description=__doc__.split("\n\n")[1].replace("\n", " "),
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", required=True, metavar="FILE.png",
                        help="the grid image; the HTML page is written beside it (FILE.html)")
    parser.add_argument("--force", action="store_true", help="overwrite existing outputs")
    add_compare_options(parser)
    add_scene_options(parser, view=75.0)
    add_param_options(parser)  # each applies to every compared method that has it
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    png_path = check_output(args.output, force=args.force, suffixes=(".png",))
    html_path = check_output(png_path.with_suffix(".html"), force=args.force,
                             suffixes=(".html",))
    parse_methods(args.methods)
    scene_from_args(args)  # every scene error before the material is built
    material = load_material(args)
    comparison = compare_once(args, material, args.view, png_path, html_path)
    table_console().print(summary_table(comparison.rows(), title_text=title(comparison)))
    print(f"wrote {png_path} and {html_path}")
    return 0
