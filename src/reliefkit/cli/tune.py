"""``reliefkit tune MAP``: the cheapest method and setting that meets an error target on a height
map, per band of view angles (:mod:`reliefkit.evaluate.tune`); ``--export DIR`` writes its bake
and its shader with the tuned constants."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from rich import box
from rich.table import Table

from .. import materials
from .. import methods as registry
from .._atomic import write_text
from ..evaluate import tune as tuning
from ..methods.rays import REFERENCE_PLANES
from ..shaders.export import TARGETS
from . import CLIError
from ._common import check_output, prepare_method, progress_bar
from ._material import add_map_options
from .bake import _source
from .compare import table_console

#: rows of each band's table: the pick and its runners-up
TOP = 5


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "tune",
        help="measure every method on a height map and recommend the cheapest one that meets "
        "an error target, per band of view angles",
        description="Trace rays one texel apart (whole 8x4 blocks, as a GPU's SIMD groups run "
        "them) over MAP with every method and setting, against exact, at the edges and the "
        "middle of each band of view angles, and recommend per band the setting with the "
        "fewest block-max fetches (the mean over 8x4 blocks of each block's maximum: what a "
        "warp pays) whose share of pixels more than --max-error texels off is at most --share "
        "at every angle of the band; then the one setting (for the linear searches an engine's "
        "n = mix(n_max, n_min, V_h), derived from the per-angle layer counts and verified) "
        "that does so over the whole range: the shader to export. Prints each band's pick and "
        "runners-up with their measured error and cost, and one line saying why the pick won. "
        "Seeded rays: the same map gives the same answer. A 1024x1024 map took 11-16 s at the "
        "defaults on 2 idle cores, 33-40 s on 2 busy ones (a little more the first time: its "
        "cone maps are built, then cached). See docs/tune.md.",
        epilog="example: reliefkit tune my_height.png --scale 0.05 --max-error 1 --angles 0:85 "
        "--export tuned --target hlsl --plot fronts.png",
    )
    parser.add_argument("map", metavar="MAP",
                        help=f"a height-map image, a folder of maps, or a built-in material "
                        f"({', '.join(materials.names())})")
    parser.add_argument("--scale", type=float, default=None, metavar="S",
                        help="relief depth s in texture units (default: the material's)")
    parser.add_argument("--max-error", type=float, default=1.0, metavar="TEXELS",
                        help="the error budget: a pixel whose hit is more than this many texels "
                        "of the height map from the exact one is wrong (default 1)")
    parser.add_argument("--share", type=float, default=0.01, metavar="FRACTION",
                        help="the share of wrong pixels accepted at every measured angle "
                        "(default 0.01: 1 %%)")
    parser.add_argument("--angles", default=tuning.ANGLES, metavar="A:B",
                        help="view angles from the normal, degrees: A:B is the range, cut into "
                        "bands at 30, 60 and 75 where they fall inside; A:B:C:... gives the band "
                        f"edges; A one angle; each band is measured at its edges and its middle "
                        f"(default {tuning.ANGLES}: 0-30, 30-60, 60-75, 75-85)")
    parser.add_argument("--budget", default=None, metavar="TEXELS[,TEXELS...]",
                        help="the error budgets (texels) that iterative_robust's budget "
                        "parameter is measured at: the error it accepts, which sets how far "
                        "a longer step may go past its cone and, over a texel, how many "
                        "texels of cells a landing passes unread; a larger budget is "
                        "cheaper and less exact (default "
                        f"{','.join(f'{b:g}' for b in tuning.BUDGETS)})")
    parser.add_argument("--methods", nargs="+", default=None, metavar="METHOD",
                        help="the methods to consider, comma- or space-separated (default: "
                        "every method with a shader)")
    parser.add_argument("--azimuth", type=float, default=30.0, metavar="DEG",
                        help="azimuth φ of every view, degrees (default 30)")
    parser.add_argument("--rays", type=int, default=tuning.RAYS, metavar="N",
                        help=f"rays per measured angle, in patches of 64x64 rays one texel "
                        f"apart (default {tuning.RAYS})")
    parser.add_argument("--reference-plane", choices=tuple(REFERENCE_PLANES), default="bottom",
                        help="where the polygon sits in the relief volume (the local methods "
                        "depend on it; recorded in the export; default bottom)")
    parser.add_argument("--export", metavar="DIR",
                        help="write the pick's bake (reliefkit bake), its shader with the tuned "
                        f"parameters filled in (rk_METHOD.<ext>) and {tuning.TUNE_FILE} into "
                        "this folder")
    parser.add_argument("--target", choices=tuple(TARGETS), default="glsl330",
                        help="the shader language of --export (default glsl330)")
    parser.add_argument("--normal-convention", choices=("opengl", "directx"), default="opengl",
                        help="the exported normal map's green = +v (opengl, default) or -v")
    parser.add_argument("--json", metavar="FILE", help="write everything measured and the "
                        "recommendation as JSON")
    parser.add_argument("--plot", metavar="FILE",
                        help="plot the error-cost fronts of every band (.png or .svg)")
    add_map_options(parser)
    parser.add_argument("--force", action="store_true",
                        help="overwrite --json and --plot files and replace a non-empty --export "
                        "folder")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress on stderr (default: only when stderr is a terminal)")
    parser.set_defaults(func=run)


def _methods(args: argparse.Namespace) -> list[str]:
    if args.methods is None:
        return tuning.tunable_methods()
    names = [n.strip() for item in args.methods for n in item.split(",") if n.strip()]
    if not names:
        raise CLIError("--methods needs at least one method")
    return list(dict.fromkeys(names))


def _budgets(args: argparse.Namespace, methods: list[str]) -> tuple[float, ...]:
    if args.budget is None:
        return tuning.BUDGETS
    if "iterative_robust" not in methods:
        raise CLIError("--budget sets iterative_robust's budgets, and --methods leaves it out")
    try:
        return tuple(float(part) for part in args.budget.split(",") if part.strip())
    except ValueError:
        raise CLIError(f"--budget takes texels, comma-separated; got {args.budget!r}") from None


def _check_export(args: argparse.Namespace) -> None:
    if args.export is None:
        return
    folder = Path(args.export)
    parent = folder.parent if str(folder.parent) else Path(".")
    if not parent.is_dir():
        raise CLIError(f"output folder {str(parent)!r} does not exist")
    if folder.exists() and not folder.is_dir():
        raise CLIError(f"output {str(folder)!r} exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()) and not args.force:
        raise CLIError(f"output folder {str(folder)!r} is not empty (use --force to replace it)")


def _band_table(result: tuning.BandResult, max_error: float, *, whole: bool = False) -> Table:
    angles = ", ".join(f"{a:g}" for a in result.band.angles)
    what = ": one setting for the whole range, the shader to export" if whole else ""
    table = Table(title=f"θ {result.band.label}{what} (measured at {angles}°)",
                  box=box.SIMPLE_HEAD, title_justify="left")
    for name in ("method", "setting", f"> {max_error:g}\ntx", "p95\ntx", "mean\nfetch",
                 "block\nmax", "×\npick"):
        table.add_column(name, justify="left" if name in ("method", "setting") else "right")
    pick = result.pick
    for summary in result.ranked[:TOP]:
        table.add_row(summary.method, summary.setting.label(),
                      f"{100 * summary.share_worst:.2f}%", f"{summary.error_p95_worst:.2f}",
                      f"{summary.fetches_mean:.1f}", f"{summary.block_max:.1f}",
                      f"{summary.block_max / max(pick.block_max, 1e-9):.2f}")
    missing = sorted(result.missing, key=lambda s: s.share_worst)
    if missing:
        table.caption = ("over the target at some angle: "
                         + ", ".join(f"{s.method} ({100 * s.share_worst:.0f}%)" for s in missing))
        table.caption_justify = "left"
    if pick is None:
        table.add_row("—", "no setting meets the target", "", "", "", "", "")
    return table


def run(args: argparse.Namespace) -> int:
    methods = _methods(args)
    for name in methods:
        registry.get(name)  # one line naming the registered methods
    budgets = _budgets(args, methods)
    try:
        bands = tuning.parse_bands(args.angles)
    except ValueError as error:
        raise CLIError(f"--angles: {error}") from None
    if args.scale is not None and not args.scale > 0.0:
        raise CLIError(f"--scale must be positive, got {args.scale:g}")
    try:
        tuning.check_options(max_error=args.max_error, share=args.share, rays=args.rays,
                             budgets=budgets)
    except ValueError as error:
        raise CLIError(str(error)) from None
    json_path = check_output(args.json, force=args.force, suffixes=(".json",)) \
        if args.json else None
    plot_path = check_output(args.plot, force=args.force, suffixes=(".png", ".svg")) \
        if args.plot else None
    _check_export(args)
    source = _source(args)
    scale = source.default_scale if args.scale is None else args.scale
    field = tuning.baked_heights(source.height)
    for name in methods:  # built before the bar starts: a cone map shows its own progress
        prepare_method(name, field, {}, enabled=args.progress)
    start = time.perf_counter()
    with progress_bar("tuning", tuning.steps(methods, bands), enabled=args.progress) as step:
        result = tuning.tune(field, scale, max_error=args.max_error, share=args.share,
                             bands=bands, methods=methods, budgets=budgets, rays=args.rays,
                             phi=args.azimuth, reference=args.reference_plane, progress=step)
    seconds = time.perf_counter() - start
    rows, cols = result.shape
    texels = f"{args.max_error:g} texel" + ("" if args.max_error == 1 else "s")
    print(f"{result.source} ({cols}x{rows}), s = {scale:g}: at most {100 * args.share:g} % of "
          f"pixels more than {texels} off exact, at every angle; {result.rays} rays per angle, "
          f"azimuth {args.azimuth:g}°", flush=True)
    console = table_console()
    for band in result.bands:
        console.print(_band_table(band, args.max_error))
    if len(result.bands) > 1:
        console.print(_band_table(result.whole, args.max_error, whole=True))
    print(f"pick: {result.why()}", flush=True)
    print(f"tuned in {seconds:.0f} s", file=sys.stderr)
    if args.export is not None:
        if result.pick is None:
            raise CLIError(f"nothing to export: {result.why()}")
        out = tuning.export_tuning(result, source, args.export, target=args.target,
                                   normal_convention=args.normal_convention, force=args.force)
        print(f"wrote {out}", file=sys.stderr)
    if json_path is not None:
        write_text(json_path, json.dumps(result.as_dict(), indent=2, ensure_ascii=False) + "\n")
        print(f"wrote {json_path}", file=sys.stderr)
    if plot_path is not None:
        from ..evaluate.fronts import plot_fronts

        cases = [(f"θ {b.band.label}", b.fronts()) for b in (*result.bands, result.whole)]
        marks = [None if b.pick is None else b.pick.as_cost()
                 for b in (*result.bands, result.whole)]
        plot_fronts(cases, plot_path, level=args.share, max_error=args.max_error, marks=marks)
        print(f"wrote {plot_path}", file=sys.stderr)
    return 0
