"""``reliefkit sweep``: measure a grid of methods × settings × materials × angles into SQLite."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import CLIError
from ._common import add_deprecated_alias

EXAMPLE = """examples:
  reliefkit sweep -o results.db --method pom --method "iterative max_iterations=1:64:*2" \\
      --material bricks --theta 30:85:5 --scale 0.05,0.1 --resolution 128 --texture-size 256
  reliefkit sweep -o results.db --spec sweep.toml --workers 2
  reliefkit sweep -o results.db --spec sweep.toml --scheduler tcp://10.0.0.5:8786

A method is a name followed by key=values words ("a+b=..." ties two parameters to one value);
values are lists (1,2,4) or ranges (30:85:5 inclusive, 1:128:*2 geometric). Run the same command
again after an interruption: finished cells are skipped."""


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "sweep", help="measure a grid of methods and settings into a results database",
        description="Trace parallel rays for every cell of a grid (methods × parameters × "
        "materials × view angles × azimuths × scales × resolutions), measure error against "
        "exact and cost, and store each cell in an SQLite file as it finishes (resumable).",
        epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", required=True, metavar="DB",
                        help="results database (SQLite; created, or resumed if it exists)")
    parser.add_argument("--spec", metavar="TOML", help="grid from a TOML file (options below "
                        "are then not allowed, except the executor's)")
    parser.add_argument("--method", action="append", default=[], metavar="SPEC",
                        help="method and parameter grid, e.g. 'pom n_min+n_max=8,16'")
    parser.add_argument("--material", action="append", default=[],
                        help="built-in name, height-map file or material folder (repeatable)")
    parser.add_argument("--theta", action="append", default=[], help="view angles, degrees")
    parser.add_argument("--phi", action="append", default=[], help="azimuths (default 30)")
    parser.add_argument("--scale", action="append", default=[],
                        help="relief depths (default: each material's own)")
    parser.add_argument("--reference-plane", action="append", default=[], dest="reference",
                        help="bottom, top, middle (default bottom)")
    parser.add_argument("--resolution", action="append", default=[],
                        help="rays per side of the start-point grid (default 128)")
    parser.add_argument("--texture-size", type=int, metavar="N",
                        help="built-in material size in texels (default 512)")
    add_deprecated_alias(parser, "--size", "--texture-size", "texture_size", type=int)
    parser.add_argument("--images", action=argparse.BooleanOptionalAction, default=None,
                        help="render each cell and compare it with the supersampled "
                        "exact-shaded reference: PSNR, SSIM, FLIP (default: on; --no-images "
                        "measures rays only, faster)")
    parser.add_argument("--workers", type=int, help="local worker processes (default: all "
                        "cores; 1 = in this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run the cells on this Dask distributed scheduler")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress on stderr (default: only when stderr is a terminal; "
                        "--progress prints a line per cell to a log)")
    parser.add_argument("--quiet", action="store_true", help="no progress (--no-progress)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..evaluate.sweep import SweepSpec, run_sweep, spec_from_args

    grid_options = [args.method, args.material, args.theta, args.phi, args.scale,
                    args.reference, args.resolution]
    if args.spec:
        if any(grid_options) or args.texture_size is not None or args.images is not None:
            raise CLIError("--spec holds the whole grid: give no grid options beside it")
        if not Path(args.spec).is_file():
            raise CLIError(f"no sweep file {args.spec}")
        spec = SweepSpec.from_toml(args.spec)
    else:
        if not args.method:
            raise CLIError("give at least one --method (or --spec FILE)")
        if not args.material:
            raise CLIError("give at least one --material (or --spec FILE)")
        if not args.theta:
            raise CLIError("give at least one --theta (or --spec FILE)")
        spec = spec_from_args(methods=args.method, materials=args.material, theta=args.theta,
                              phi=args.phi, scale=args.scale, reference=args.reference,
                              resolution=args.resolution, size=args.texture_size,
                              images=args.images is not False)
    if args.workers is not None and args.workers < 1:
        raise CLIError(f"--workers must be at least 1, got {args.workers}")
    output = Path(args.output)
    if output.is_dir():
        raise CLIError(f"{output} is a folder; give a database file name")
    progress = False if args.quiet else args.progress
    summary = run_sweep(spec, output, workers=args.workers, scheduler=args.scheduler,
                        progress=progress)
    print(f"{summary.computed} cells measured, {summary.skipped} already stored, "
          f"{summary.total} in the grid ({summary.seconds:.1f} s) → {output}")
    return 0
