"""The HTML report of a results database: one self-contained page, readable offline.

Every image (plots, heat maps, rendered comparisons) is embedded as a ``data:`` URI, the style
sheet is inline, and nothing is fetched from the network, so the page can be mailed or archived
as one file. It holds the settings of every run, the software versions, the tables of results,
the Pareto fronts (against mean and 8×4 block-max fetches), error against view angle, failure
heat maps, convergence histograms and, when the sweep rendered images, the method / exact /
difference images side by side.

References
----------
DESIGN §7; the paper (``docs/paper.md``).
"""

from __future__ import annotations

import base64
import html
import json
import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .._atomic import write_text
from . import plots
from .store import ResultStore, now

#: the columns of the results tables, with their headings and formats
TABLE_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("error_mean", "mean err (texels)", "{:.3f}"),
    ("error_p95", "p95 err", "{:.3f}"),
    ("share_over_1", "> 1 texel", "{:.1%}"),
    ("share_hidden", "hidden root", "{:.1%}"),
    ("share_not_converged", "not conv.", "{:.1%}"),
    ("fetches_mean", "fetches mean", "{:.2f}"),
    ("fetches_p95", "p95", "{:.0f}"),
    ("fetches_max", "max", "{:.0f}"),
    ("fetches_block_max", "8×4 block max", "{:.2f}"),
    ("iterations_mean", "iters mean", "{:.2f}"),
    # the trace alone, after a warm-up; the method's precomputation (once per map) apart
    ("wall_s", "trace (ms)", "ms"),
    ("precompute_s", "precompute (ms)", "ms"),
    ("psnr", "PSNR (dB)", "{:.2f}"),
    ("ssim", "SSIM", "{:.4f}"),
    ("flip", "FLIP", "{:.4f}"),
)

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1400px; color: #222; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; font-size: 0.82em; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #ddd; padding: 2px 6px; text-align: right; }
th { background: #f3f3f3; } td.name { text-align: left; white-space: nowrap; }
img { max-width: 100%; border: 1px solid #eee; }
img.pixels { width: 256px; image-rendering: pixelated; }
figure { display: inline-block; margin: 0.3em; vertical-align: top; }
figcaption { font-size: 0.8em; color: #555; max-width: 360px; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
nav a { margin-right: 1em; }
"""


def data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _img(png: bytes, alt: str, caption: str = "", *, css: str = "") -> str:
    cap = f"<figcaption>{html.escape(caption)}</figcaption>" if caption else ""
    cls = f' class="{css}"' if css else ""
    return (f'<figure><img{cls} src="{data_uri(png)}" alt="{html.escape(alt)}">{cap}'
            "</figure>")


def _format(value: Any, fmt: str) -> str:
    if value is None:
        return "—"
    if fmt == "ms":
        return f"{1000.0 * value:.1f}"
    if isinstance(value, float) and value == float("inf"):
        return "∞"
    return fmt.format(value)


def results_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """An HTML table of result rows (one per method setting)."""
    present = [c for c in TABLE_COLUMNS if any(r.get(c[0]) is not None for r in rows)]
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h, _ in present)
    body = []
    for row in rows:
        cells = "".join(f"<td>{_format(row.get(c), f)}</td>" for c, _, f in present)
        body.append(f'<tr><td class="name">{html.escape(plots.setting_label(row))}</td>'
                    f"{cells}</tr>")
    return (f"<table><thead><tr><th>method setting</th>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>")


def _groups(rows, keys):
    out: dict[tuple, list] = defaultdict(list)
    for row in rows:
        out[tuple(row[k] for k in keys)].append(row)
    return dict(sorted(out.items(), key=lambda item: tuple(map(str, item[0]))))


def _representatives(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """One setting per method and reference plane (the most expensive one it was run with)."""
    chosen = []
    for _key, group in _groups(rows, ["method", "reference"]).items():
        chosen.append(max(group, key=lambda r: (r["fetches_mean"] or 0.0, r["params"])))
    return chosen


def build_report(store: ResultStore, *, title: str = "reliefkit evaluation report",
                 max_map_panels: int = 12, max_image_cells: int = 48) -> str:
    """The report page of ``store`` as one HTML string.

    Heat maps and rendered images are shown for one setting per method and reference plane
    (its most expensive) in each (material, scale, angle) group; the tables hold every cell.
    """
    rows = store.rows()
    if not rows:
        raise ValueError(f"{store.path} holds no results yet (run `reliefkit sweep` first)")
    runs = store.runs()
    sections: list[str] = []
    nav: list[str] = []

    def section(anchor: str, heading: str, content: str) -> None:
        nav.append(f'<a href="#{anchor}">{html.escape(heading)}</a>')
        sections.append(f'<h2 id="{anchor}">{html.escape(heading)}</h2>{content}')

    groups = _groups(rows, ["material", "scale"])
    # tables
    parts = []
    for (material, scale), group in groups.items():
        for (theta, phi), cells in _groups(group, ["theta", "phi"]).items():
            parts.append(f"<h3>{html.escape(str(material))}, s = {scale:g}, θ = {theta:g}°, "
                         f"φ = {phi:g}°</h3>{results_table(cells)}")
    section("tables", "Results", "".join(parts))

    # Pareto fronts and error vs angle
    parts = []
    for (material, scale), group in groups.items():
        label = f"{material}, s = {scale:g}"
        parts.append(_img(plots.pareto_plot(group, title=label), f"Pareto fronts, {label}",
                          "share of pixels more than 1 texel off vs mean fetches; the lines "
                          "join each method's non-dominated settings"))
        parts.append(_img(plots.pareto_plot(group, cost="fetches_block_max", title=label),
                          f"fronts per warp, {label}",
                          "share of pixels more than 1 texel off vs the mean over 8×4 blocks "
                          "of each block's maximum fetches (what a SIMD group pays; rays one "
                          "texel apart when the sweep's resolution equals the texture size)"))
        parts.append(_img(plots.error_vs_angle_plot(group, title=label),
                          f"error vs view angle, {label}",
                          "share of pixels more than 1 texel off, per method setting"))
    section("plots", "Error against cost and angle", "".join(parts))

    # failure maps and convergence
    maps_parts, conv_parts = [], []
    for (material, scale, theta), group in _groups(rows, ["material", "scale", "theta"]).items():
        chosen = _representatives(group)[:max_map_panels]
        panels, conv = [], []
        for row in chosen:
            maps = store.maps(row["key"])
            if maps is None:
                continue
            label = plots.setting_label(row)
            panels.append((label, maps["error"]))
            if row["method"] != "exact" and row["iterations_max"] and row["iterations_max"] > 1:
                conv.append((label, maps["iterations"], maps["converged"]))
        label = f"{material}, s = {scale:g}, θ = {theta:g}°"
        if panels:
            maps_parts.append(_img(plots.failure_maps_plot(panels, title=label),
                                   f"failure maps, {label}",
                                   "per-pixel texel error against exact over the tile "
                                   "(origin bottom left, +v up)"))
        if conv:
            conv_parts.append(_img(plots.convergence_plot(conv, title=label),
                                   f"convergence, {label}"))
    if maps_parts:
        section("maps", "Where methods fail", "".join(maps_parts))
    if conv_parts:
        section("convergence", "Convergence", "".join(conv_parts))

    # rendered comparisons
    image_parts = []
    shown = [r for _k, group in _groups(rows, ["material", "scale", "theta"]).items()
             for r in _representatives(group)][:max_image_cells]
    for row in shown:
        images = store.images(row["key"])
        if not images:
            continue
        label = (f"{plots.setting_label(row)} — {row['material']}, s = {row['scale']:g}, "
                 f"θ = {row['theta']:g}°")
        order = ["image", "reference", "difference"]
        captions = {"image": "method, 1 sample per pixel",
                    "reference": "exact, supersampled",
                    "difference": "|difference| (sRGB, saturates at 0.25)"}
        figures = "".join(
            _img(images[kind], f"{kind}: {label}", captions[kind], css="pixels")
            for kind in order if kind in images)
        metrics = ", ".join(f"{name} {_format(row.get(name), fmt)}" for name, fmt in
                            (("psnr", "{:.2f}"), ("ssim", "{:.4f}"), ("flip", "{:.4f}")))
        image_parts.append(f"<h3>{html.escape(label)}</h3><p>{html.escape(metrics)}</p>"
                           f"{figures}")
    if image_parts:
        section("images", "Rendered images against the exact reference", "".join(image_parts))

    # settings and versions
    parts = []
    for run in runs:
        parts.append(f"<h3>run {run['id']} — {html.escape(str(run['started_at']))} — "
                     f"{run['cells_total']} cells, {run['cells_skipped']} already stored</h3>"
                     f"<pre>{html.escape(json.dumps(run['spec'], indent=2))}</pre>")
    section("settings", "Settings", "".join(parts) or "<p>no run recorded</p>")
    versions = runs[-1]["versions"] if runs else {}
    table = "".join(f'<tr><td class="name">{html.escape(k)}</td><td class="name">'
                    f"{html.escape(str(v))}</td></tr>" for k, v in sorted(versions.items()))
    section("versions", "Software", f"<table><tbody>{table}</tbody></table>")

    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>{html.escape(title)}</title><style>{_STYLE}</style></head>
<body><h1>{html.escape(title)}</h1>
<p>{len(rows)} cells from <code>{html.escape(store.path.name)}</code>, written {now()}.
Error is the distance in texels between the texture coordinate a method found and the exact
visible one; cost is height fetches per pixel (the 8×4 block max is what a GPU's SIMD group
pays). A hidden root is a crossing of the view ray with the surface that is not the visible
one.</p>
<nav>{''.join(nav)}</nav>
{''.join(sections)}
</body></html>
"""


def write_report(database: str | os.PathLike[str], output: str | os.PathLike[str], *,
                 force: bool = False) -> Path:
    """Write ``output/index.html`` for the results in ``database``; returns the page's path.

    ``output`` is created when its parent exists; an existing page is replaced only with
    ``force``.
    """
    folder = Path(output)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{folder} exists and is not a folder")
    if not folder.parent.is_dir():
        raise ValueError(f"folder {folder.parent} does not exist")
    page = folder / "index.html"
    if page.exists() and not force:
        raise ValueError(f"{page} exists (use --force to overwrite)")
    with ResultStore(database, readonly=True) as store:
        text = build_report(store)
    folder.mkdir(exist_ok=True)
    write_text(page, text)
    readable(page)
    return page


def readable(path: Path) -> None:
    """Give ``path`` the permissions of an ordinary new file (the atomic writer's temporary
    file is private to its owner, but a report or a video is made to be shared)."""
    umask = os.umask(0)
    os.umask(umask)
    path.chmod(0o666 & ~umask)
