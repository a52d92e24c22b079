"""What ``reliefkit compare`` writes: the PNG grid, panels at the image size asked for, and the
self-contained HTML page whose text follows the methods shown.

The grid is laid out in pixels: every render and every error heat map is placed with
:meth:`matplotlib.figure.Figure.figimage` at its own resolution (one image pixel, one PNG
pixel), so ``--size 640x480`` gives 640×480 panels; the titles, captions and the colour bar are
drawn around them.
"""

from __future__ import annotations

import base64
import html
import io
import textwrap
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import methods as registry
from ..render.output import encode_png, quantize

if TYPE_CHECKING:
    from .compare import Comparison

#: the roles of the methods in the paper's Figure 5 (shown in titles when they are compared)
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
#: the layout of the grid, in pixels (the figure is drawn at 100 dpi: 8 pt text ≈ 11 px a line)
DPI = 100
MARGIN, GAP, LINE = 12, 14, 12
MIN_COLUMN = 190  # narrower panels get a wider column so that their titles stay readable
TITLE_BAND = 30
COLOURBAR = 90
CHAR_WIDTH = 5.4  # an 8 pt DejaVu Sans character, on average


def label(method: str) -> str:
    return LABELS.get(method, method)


def caption(row: dict[str, Any]) -> str:
    text = (f"mean error {row['mean_error']:.3f} texels\n"
            f"{100 * row['share_over_1']:.2f}% > 1 texel · {row['mean_fetches']:.1f} fetches")
    if np.isfinite(row.get("silhouette_error", float("nan"))):
        text += f"\nsilhouette error {100 * row['silhouette_error']:.1f}% of the outline"
    return text


def reference_name(comparison: Comparison) -> str:
    """What the errors are measured against: ``exact``, or on a curved surface the curved
    ground truth."""
    return "the curved ground truth" if comparison.silhouette else "exact"


def title(comparison: Comparison) -> str:
    return (f"{comparison.material}: θ = {comparison.view:g}°, φ = {comparison.azimuth:g}°, "
            f"s = {comparison.scale:g}, {comparison.reference} reference plane")


@dataclass(frozen=True)
class Layout:
    """Where the grid's panels go: PNG pixel boxes ``(left, top, width, height)``."""

    width: int
    height: int
    renders: list[tuple[int, int, int, int]]
    errors: list[tuple[int, int, int, int]]
    column: int
    text_lines: int


def layout(count: int, image_width: int, image_height: int, text_lines: int = 3) -> Layout:
    """The pixel layout of a grid of ``count`` methods with panels of the image's size and
    ``text_lines`` lines of title or caption above each."""
    column = max(image_width, MIN_COLUMN)
    band = text_lines * LINE + 4
    width = MARGIN + count * column + (count - 1) * GAP + COLOURBAR + MARGIN
    height = TITLE_BAND + 2 * (band + image_height) + GAP + MARGIN
    renders, errors = [], []
    for i in range(count):
        left = MARGIN + i * (column + GAP) + (column - image_width) // 2
        top = TITLE_BAND + band
        renders.append((left, top, image_width, image_height))
        errors.append((left, top + image_height + GAP + band, image_width, image_height))
    return Layout(width, height, renders, errors, column, text_lines)


def _wrap(text: str, column: int, lines: int) -> str:
    width = max(12, int(column / CHAR_WIDTH))
    out = []
    for paragraph in text.split("\n"):
        out.extend(textwrap.wrap(paragraph, width) or [""])
    return "\n".join(out[:lines])


def error_rgb(error: np.ndarray, covered: np.ndarray) -> np.ndarray:
    """The error heat map as sRGB uint8 (magma, clipped at :data:`ERROR_LIMIT`; grey where the
    surface is not covered or the error is unknown: on a curved surface, where the method or
    the truth shows nothing)."""
    from matplotlib import colormaps

    known = covered & np.isfinite(error)
    shown = np.where(known, error, 0.0)
    rgb = colormaps["magma"](np.clip(shown / ERROR_LIMIT, 0.0, 1.0))[..., :3]
    rgb[~known] = 0.85
    return np.rint(rgb * 255).astype(np.uint8)


def figure_png(comparison: Comparison) -> bytes:
    """The grid: renders on top, error heat maps with captions below (PNG bytes), each panel at
    the render's own resolution."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    results = comparison.results
    height, width = results[0].image.shape[:2]
    rows = comparison.rows()
    texts = [label(r.method) for r in results] + [caption(row) for row in rows]
    lines = max(len(_wrap(t, max(width, MIN_COLUMN), 99).split("\n")) for t in texts)
    grid = layout(len(results), width, height, text_lines=max(3, lines))
    fig = Figure(figsize=(grid.width / DPI, grid.height / DPI), dpi=DPI)
    FigureCanvasAgg(fig)

    def place(box: tuple[int, int, int, int], pixels: np.ndarray) -> None:
        left, top, _, rows = box
        # figimage counts from the bottom left; origin="upper" keeps row 0 at the top
        fig.figimage(pixels, xo=left, yo=grid.height - top - rows, origin="upper",
                     resize=False)

    def text_above(box: tuple[int, int, int, int], text: str, **style: Any) -> None:
        left, top, panel_width, _ = box
        fig.text((left + panel_width / 2) / grid.width, 1.0 - (top - 3) / grid.height,
                 _wrap(text, grid.column, grid.text_lines), ha="center", va="bottom",
                 fontsize=8, linespacing=1.1, **style)

    for result, row, render_box, error_box in zip(results, rows, grid.renders,
                                                  grid.errors, strict=True):
        place(render_box, quantize(result.image, 8))
        text_above(render_box, label(result.method))
        place(error_box, error_rgb(result.error, result.covered))
        text_above(error_box, caption(row))
    first_top = grid.renders[-1][1]
    _, last_top, _, rows = grid.errors[-1]
    bar_left = grid.width - MARGIN - COLOURBAR + 10
    bottom = grid.height - last_top - rows
    cax = fig.add_axes((bar_left / grid.width, bottom / grid.height, 12 / grid.width,
                        (last_top + rows - first_top) / grid.height))
    mappable = ScalarMappable(Normalize(0.0, ERROR_LIMIT), colormaps["magma"])
    bar = fig.colorbar(mappable, cax=cax)
    bar.set_label(f"uv error vs {reference_name(comparison)} (texels, clipped at "
                  f"{ERROR_LIMIT:g})", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    fig.text(0.5, 1.0 - 8 / grid.height, title(comparison), ha="center", va="top",
             fontsize=10)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    return buffer.getvalue()


def _data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def introduction(methods: list[str], *, curved: bool = False) -> str:
    """The page's text about what it shows: the methods compared, as the registry describes
    them, and the paper's Figure 5 only where its two methods are among them; ``curved``: the
    errors are against the curved ground truth (shown last, as ``curved_truth``)."""
    shown = set(methods)
    parts = []
    if {"iterative", "offset_limiting"} <= shown:
        parts.append("<p>The paper's Figure 5 sets (a) its iterative method beside (b) "
                     "traditional parallax mapping (offset limiting); here with the other "
                     "methods below.</p>")
    items = []
    for name in methods:
        if name == "curved_truth":
            items.append("<li><b>curved_truth</b>: the eye ray against the displaced surface "
                         "(the base surface moved along its normal by s·h), traced in 3-D "
                         "independently of the tangent-space approximation</li>")
            continue
        method = registry.get(name)
        reference = "" if method.reference in ("", "—") else f" ({html.escape(method.reference)})"
        items.append(f"<li><b>{html.escape(name)}</b>: {html.escape(method.summary)}"
                     f"{reference}</li>")
    parts.append(f"<ul>{''.join(items)}</ul>")
    if curved:
        truth = ("the curved ground truth, where both cover the pixel; the silhouette error "
                 "counts the pixels wrongly covered or uncovered as a share of the true "
                 "outline's length")
    elif "exact" in shown:
        truth = "the exact reference, shown as its own panel"
    else:
        truth = "the exact reference (traced, not shown)"
    parts.append("<p>Error is the distance of each pixel's found texture coordinate from that "
                 f"of {truth}, in texels of the height map; fetches are height reads per pixel. "
                 "Precomputation (a method's cone map or pyramid, once per map) and the first "
                 "call's compilation are timed apart from the trace.</p>")
    return "\n".join(parts)


def _seconds(value: float) -> str:
    return "—" if not np.isfinite(value) else f"{value:.3f}"


def page_html(comparison: Comparison, grid_png: bytes) -> str:
    """A small self-contained HTML page: the grid, one render per method, and the table."""
    rows = comparison.rows()
    curved = bool(comparison.silhouette)

    def silhouette(r: dict[str, Any]) -> str:
        return f"<td>{100 * r['silhouette_error']:.1f}%</td>" if curved else ""

    cells = "".join(
        f"<tr><td>{html.escape(r['method'])}</td><td>{r['mean_error']:.3f}</td>"
        f"<td>{r['p95_error']:.3f}</td><td>{100 * r['share_over_1']:.2f}%</td>"
        f"<td>{r['mean_fetches']:.2f}</td><td>{r['p95_fetches']:.0f}</td>"
        f"<td>{100 * r['converged_share']:.1f}%</td><td>{_seconds(r['precompute_s'])}</td>"
        f"<td>{_seconds(r['compile_s'])}</td><td>{_seconds(r['seconds'])}</td>"
        f"{silhouette(r)}</tr>"
        for r in rows)
    figures = "".join(
        f'<figure><img src="{_data_uri(encode_png(quantize(r.image, 8)))}" '
        f'alt="{html.escape(r.method)}"><figcaption>{html.escape(label(r.method))}'
        f"<br>{html.escape(caption(row)).replace(chr(10), '<br>')}</figcaption></figure>"
        for r, row in zip(comparison.results, rows, strict=True))
    notes = "".join(f"<p class=note>{html.escape(n)}</p>" for n in comparison.notes)
    heading = html.escape(title(comparison))
    intro = introduction([r.method for r in comparison.results], curved=curved)
    silhouette_head = "<th>silhouette error</th>" if curved else ""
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
{intro}
{notes}
<table><tr><th>method</th><th>mean error (texels)</th><th>p95 error</th><th>&gt; 1 texel</th>
<th>mean fetches</th><th>p95 fetches</th><th>converged</th><th>precompute (s)</th>
<th>compile (s)</th><th>trace (s)</th>{silhouette_head}</tr>
{cells}</table>
<img class="grid" src="{_data_uri(grid_png)}" alt="comparison grid">
<div>{figures}</div>
</body></html>
"""
