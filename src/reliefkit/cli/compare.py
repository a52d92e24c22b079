"""``reliefkit compare``: the paper's Figure 5 and more — one scene, several methods, each beside
its error against ``exact``.

The paper's Figure 5 sets (a) its iterative method beside (b) traditional parallax mapping
(offset_limiting, Welsh 2004). This adds pom (Tatarchuk 2006), reliefkit's iterative_robust and
the exact reference, each with a heat map of its texture-coordinate error in texels and a
caption (mean error, share of pixels more than 1 texel off, mean fetches). The output is one PNG
grid, panels at the image size, and a small self-contained HTML page beside it.

On a curved surface (``--surface sphere``, ``torus``, ``cylinder`` or a mesh file) the reference
is the curved ground truth (``reliefkit.evaluate.curved``: the eye ray against the displaced
surface in 3-D), shown last; every method, ``exact`` included, is measured against it, and the
captions add the silhouette error (pixels wrongly covered or uncovered, as a share of the true
outline's length).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich import box
from rich.table import Table

from .. import methods as registry
from .._atomic import write_bytes, write_text
from ..render import BACKENDS, RenderResult, render
from ..scene import Scene
from ._common import (
    add_param_options,
    check_output,
    params_by_method,
    prepare_method,
    progress_bar,
)
from ._console import Console
from ._material import add_material_options, load_material, material_label
from ._scene import add_scene_options, scene_from_args
from .compare_page import LABELS, figure_png, page_html, title  # noqa: F401  (re-exported)

#: the methods of the comparison, in the order they are shown
DEFAULT_METHODS: tuple[str, ...] = ("offset_limiting", "iterative", "pom", "iterative_robust",
                                    "exact")

EXAMPLE = """examples:
  reliefkit compare --material bricks --view 75 -o compare.png
  reliefkit compare --view 80 --methods parallax,iterative,exact --size 640x480 -o fig5.png
  reliefkit compare --backend gl --material gravel_photo
  reliefkit compare --surface sphere --reference-plane top --silhouettes true -o sphere.png
Without -o the grid goes to ./compare-MATERIAL-VIEW.png and the page beside it (.html)."""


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
            seconds = result.seconds
            rows.append({
                "method": result.method,
                "view": self.view,
                "mean_error": stats.get("mean_error", float("nan")),
                "p95_error": stats.get("p95_error", float("nan")),
                "share_over_1": stats.get("share_over_1", float("nan")),
                "mean_fetches": stats.get("mean_fetches", float("nan")),
                "p95_fetches": stats.get("p95_fetches", float("nan")),
                "converged_share": stats.get("converged_share", float("nan")),
                "precompute_s": seconds.get("precompute", float("nan")),
                "compile_s": seconds.get("compile", float("nan")),
                "seconds": seconds.get("trace", float("nan")),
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
    backend: str = "cpu",
    advance: Callable[[str], None] | None = None,
    before: Callable[[str], None] | None = None,
) -> Comparison:
    """Render ``scene`` with each registered method of ``methods`` and ``exact``.

    ``exact`` is traced once on the CPU (the reference); every method — ``exact`` too when the
    ``backend`` is not the CPU — is rendered on ``backend`` and its error is its uv distance to
    the reference, in texels (DESIGN §2). A method not registered is skipped with a note.
    ``before(name)`` is called before each method is rendered (the command line builds the
    method's precomputed data there, under a spinner).
    """
    params = params or {}
    available = [m for m in methods if m in registry.names()]
    notes = [f"method {m!r} is not registered in this build of reliefkit; skipped"
             for m in methods if m not in registry.names()]
    if scene.surface.curved:
        return _curved_comparison(scene, material, available, notes, view=view, azimuth=azimuth,
                                  scale=scale, reference=reference, shadows=shadows,
                                  params=params, samples=samples, backend=backend,
                                  advance=advance, before=before)
    if before is not None:
        before("exact")
    truth = render(scene, material, "exact", scale=scale, reference=reference, shadows=shadows,
                   with_error=True, samples=samples, **params.get("exact", {}))
    field_ = truth_field(material)
    comparison = Comparison(scene=scene, material=truth.material, scale=truth.scale,
                            reference=reference, view=view, azimuth=azimuth, notes=notes)
    for name in available:
        if name == "exact" and backend == "cpu":
            result = truth
        else:
            if before is not None:
                before(name)
            result = render(scene, material, name, backend=backend, scale=scale,
                            reference=reference, shadows=shadows, samples=samples,
                            **params.get(name, {}))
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
                       backend: str, advance: Callable[[str], None] | None,
                       before: Callable[[str], None] | None) -> Comparison:
    """The comparison on a curved surface: every method (on ``backend``) against the curved
    ground truth (traced on the CPU)."""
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
            notes.append(f"{name} does not support silhouettes (the flat ground truth); drawn "
                         "without" if registry.get(name).kind == "truth" else
                         f"{name} does not support silhouettes yet; drawn without")
        if before is not None:
            before(name)
        result = render(scene, material, name, backend=backend, scale=scale,
                        reference=reference, shadows=shadows, samples=samples,
                        **params.get(name, {}))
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


def summary_table(rows: Sequence[dict[str, Any]], *, title_text: str) -> Table:
    """The summary: accuracy, cost, and the times — precomputation, first-call compilation
    and the trace — each in its own column."""
    table = Table(title=title_text, box=box.SIMPLE_HEAD)
    curved = any(np.isfinite(r.get("silhouette_error", float("nan"))) for r in rows)
    columns = ["θ", "method", "mean err (tx)", "p95 err", "> 1 tx", "fetches", "p95 f",
               "converged", "precomp s", "compile s", "trace s"]
    if curved:
        columns.append("silhouette err")
    for column in columns:
        table.add_column(column, justify="left" if column == "method" else "right",
                         no_wrap=True)
    for r in rows:
        cells = [f"{r['view']:g}°", r["method"], f"{r['mean_error']:.3f}",
                 f"{r['p95_error']:.3f}", f"{100 * r['share_over_1']:.2f}%",
                 f"{r['mean_fetches']:.2f}", f"{r['p95_fetches']:.0f}",
                 f"{100 * r['converged_share']:.1f}%", f"{r['precompute_s']:.2f}",
                 f"{r['compile_s']:.2f}", f"{r['seconds']:.2f}"]
        if curved:
            cells.append(f"{100 * r['silhouette_error']:.1f}%")
        table.add_row(*cells)
    return table


def table_console() -> Console:
    """stdout; a pipe or file gets 150 columns so the table — with its silhouette column on a
    curved surface — is not folded at 80."""
    console = Console()
    return console if console.is_terminal else Console(width=150)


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
    scene = scene_from_args(args, view=view)
    params = params_by_method(args, [m for m in methods if m in registry.names()],
                              curved=scene.surface.curved)
    backend = getattr(args, "backend", "cpu")

    def before(name: str) -> None:
        prepare_method(name, material, params.get(name, registry.get(name).defaults()))

    with progress_bar(f"θ = {view:g}°", total=len(methods)) as advance:
        comparison = run_comparison(scene, material, methods, view=view, azimuth=args.azimuth,
                                    scale=args.scale, reference=args.reference_plane,
                                    shadows=args.shadows, params=params,
                                    samples=args.samples, backend=backend, advance=advance,
                                    before=before)
    for note in comparison.notes:
        print(f"reliefkit: note: {note}", file=sys.stderr)
    if not comparison.results:
        raise ValueError("none of the methods to compare is registered")
    write_comparison(comparison, png_path, html_path)
    return comparison


def add_compare_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS), metavar="A,B,...",
                        help=f"methods to compare (default {','.join(DEFAULT_METHODS)})")
    parser.add_argument("--backend", choices=tuple(BACKENDS), default="cpu",
                        help="renderer of the methods (default cpu, the reference); the errors "
                        "are always against exact (on a curved surface, the curved ground "
                        "truth) on the CPU")
    add_material_options(parser)


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "compare",
        help="the paper's Figure 5: methods side by side with error heat maps vs exact",
        description=__doc__.split("\n\n")[1].replace("\n", " "),
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", metavar="FILE.png",
                        help="the grid image; the HTML page is written beside it (FILE.html) "
                        "(default ./compare-MATERIAL-VIEW.png)")
    parser.add_argument("--force", action="store_true", help="overwrite existing outputs")
    add_compare_options(parser)
    add_scene_options(parser)
    add_param_options(parser)  # each applies to every compared method that has it
    parser.set_defaults(func=run)


def default_output(args: argparse.Namespace) -> str:
    return f"compare-{material_label(args.material)}-{args.view:g}.png"


def run(args: argparse.Namespace) -> int:
    png_path = check_output(args.output or default_output(args), force=args.force,
                            suffixes=(".png",))
    html_path = check_output(png_path.with_suffix(".html"), force=args.force,
                             suffixes=(".html",))
    parse_methods(args.methods)
    scene_from_args(args)  # every scene error before the material is built
    material = load_material(args)
    comparison = compare_once(args, material, args.view, png_path, html_path)
    table_console().print(summary_table(comparison.rows(), title_text=title(comparison)))
    print(f"wrote {png_path} and {html_path}")
    return 0
