"""``reliefkit bake MAP -o DIR``: the textures and sidecar an engine loads to run a method."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import materials
from ..bake import bake, shader_methods, steps
from ..methods.rays import REFERENCE_PLANES
from . import CLIError
from ._common import add_param_options, params_by_method, progress_bar
from ._material import MIN_SIDE, READ_ERRORS, add_map_options


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "bake",
        help="write the height, normal and method maps and a JSON sidecar for an engine",
        description="Write everything the chosen methods' shaders read from a height map: the "
        "height map (16-bit PNG), the normal map (8-bit RGB PNG), the albedo, every texture "
        "each method declares (8/16-bit PNG, OpenEXR where float is needed, one file per mip "
        "level) and reliefkit-bake.json, which names every file with its uniform, encoding, "
        "channels, decode, filtering, mips and rounding, and spells out the scale, the "
        "conventions and the method parameters.",
        epilog="example: reliefkit bake bricks_height.png -o bricks-baked --scale 0.05 "
        "--method pom --method iterative_robust",
    )
    parser.add_argument("map", metavar="MAP",
                        help=f"a height-map image, a folder of maps, or a built-in material "
                        f"({', '.join(materials.names())})")
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="the folder to write (created; its parent must exist)")
    parser.add_argument("--method", action="append", default=None, metavar="NAME",
                        choices=shader_methods(),
                        help="a method to bake for (repeatable; default: every method with a "
                        "shader)")
    parser.add_argument("--scale", type=float, default=None, metavar="S",
                        help="relief depth s in texture units (default: the material's)")
    parser.add_argument("--reference-plane", choices=tuple(REFERENCE_PLANES), default="bottom",
                        help="where the polygon sits in the relief volume, recorded in the "
                        "sidecar (default bottom)")
    parser.add_argument("--normal-convention", choices=("opengl", "directx"), default="opengl",
                        help="normal map green = +v (opengl, default) or -v (directx)")
    add_map_options(parser)
    parser.add_argument("--force", action="store_true",
                        help="replace DIR if it exists and is not empty")
    add_param_options(parser)
    parser.set_defaults(func=run)


def _source(args: argparse.Namespace):
    if args.map in materials.names():
        if not 2 <= args.texture_size <= materials.generators.MAX_SIDE:
            raise CLIError(f"--texture-size must lie in [2, {materials.generators.MAX_SIDE}], "
                           f"got {args.texture_size}")
        return materials.builtin(args.map, size=args.texture_size)
    path = Path(args.map)
    if not path.exists():
        raise CLIError(f"{args.map!r} is neither a built-in material "
                       f"({', '.join(materials.names())}) nor an existing file or folder")
    try:
        material = materials.io.load_material(path, depth=True if args.depth_map else None,
                                              addressing=args.addressing)
    except READ_ERRORS as error:
        raise CLIError(f"cannot load {args.map!r}: {str(error) or type(error).__name__}") \
            from None
    if min(material.height.shape) < MIN_SIDE:
        rows, cols = material.height.shape
        raise CLIError(f"{args.map!r} is {cols}x{rows} texels: a height map needs at least "
                       f"{MIN_SIDE}x{MIN_SIDE} to have any relief")
    return material


def run(args: argparse.Namespace) -> int:
    methods = list(dict.fromkeys(args.method or shader_methods()))
    params = params_by_method(args, methods)
    target = Path(args.output)
    if target.exists() and not target.is_dir():
        raise CLIError(f"output {str(target)!r} exists and is not a folder")
    if target.is_dir() and any(target.iterdir()) and not args.force:
        raise CLIError(f"output folder {str(target)!r} is not empty (use --force to replace it)")
    if args.scale is not None and not args.scale > 0.0:
        raise CLIError(f"--scale must be positive, got {args.scale:g}")
    source = _source(args)
    with progress_bar("baking", steps(methods)) as advance:
        out = bake(source, target, methods=methods, scale=args.scale, params=params,
                   reference=args.reference_plane, normal_convention=args.normal_convention,
                   force=args.force, progress=advance)
    print(f"wrote {out}", file=sys.stderr)
    return 0
