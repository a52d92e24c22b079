"""``reliefkit export-shader``: one method as a standalone, commented GLSL function."""

from __future__ import annotations

import argparse
import sys

from .. import methods as registry
from .._atomic import write_text
from ..shaders import has_method
from ..shaders.export import TARGETS, export
from ..shaders.threejs import export_threejs
from . import CLIError


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "export-shader",
        help="write one method as a standalone GLSL function to paste into an engine",
        description="Write one method's shader as a standalone, commented GLSL function with "
        "its conventions (height or depth map, scale, reference plane, V's direction) and "
        "default parameters spelled out.",
        epilog="example: reliefkit export-shader --method pom --target gles300 -o pom.glsl",
    )
    parser.add_argument("--method", required=True,
                        choices=[n for n in registry.names() if has_method(n)])
    parser.add_argument("--target", choices=(*TARGETS, "threejs"), default="glsl330",
                        help="GLSL dialect, or threejs: an ES module with a loader for "
                        "`reliefkit bake` output (default: glsl330)")
    parser.add_argument("--depth-map", action="store_true",
                        help="read the texture as a depth map (1 = deepest)")
    parser.add_argument("-o", "--output", help="file to write (default: standard output)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.target == "threejs":
        if args.depth_map:
            raise CLIError("--depth-map does not apply to threejs: the module reads a bake, "
                           "which converts depth maps (reliefkit bake --depth-map)")
        text = export_threejs(args.method)
    else:
        text = export(args.method, args.target, depth_map=args.depth_map)
    if args.output:
        write_text(args.output, text)
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
