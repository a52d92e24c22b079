"""``reliefkit export-shader``: one method as a standalone, commented shader for an engine.

The targets are :data:`reliefkit.shaders.export.TARGETS`, a table of name, summary and writer
function; a new one is one ``register_target(Target(name, summary, write, suffix))`` call made
before :func:`add_parser` runs (at import of this module, or of the module that defines it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import methods as registry
from .._atomic import write_text
from ..shaders import has_method
from ..shaders.export import TARGETS, export
from . import CLIError


def add_parser(sub) -> None:
    targets = "; ".join(f"{t.name}: {t.summary}" for t in TARGETS.values())
    parser = sub.add_parser(
        "export-shader",
        help="write one method as a standalone shader (GLSL, HLSL, MSL, WGSL) for an engine, "
        "or as a three.js module",
        description="Write one method's shader as standalone, commented source for an engine: "
        "its structs and functions (rk_<method>, rk_<method>_defaults, rk_<method>_uv), no entry "
        "point, and a header that spells out every convention (height or depth map, V's "
        "direction, reference plane, texel centres, scale), the textures it reads and the "
        "default parameters. HLSL and MSL are translated from reliefkit's GLSL by glslang and "
        "SPIRV-Cross, WGSL by naga; nothing is written by hand per dialect. The threejs target "
        "is an ES module: that GLSL, a loader for `reliefkit bake` output and two materials.",
        epilog="example: reliefkit export-shader --method pom --target hlsl -o rk_pom.hlsl",
    )
    parser.add_argument("--method", required=True,
                        choices=[n for n in registry.names() if has_method(n)])
    parser.add_argument("--target", choices=tuple(TARGETS), default="glsl330",
                        help=f"the shading language or module (default: glsl330). {targets}")
    parser.add_argument("--depth-map", action="store_true",
                        help="read the texture as a depth map (1 = deepest)")
    parser.add_argument("-o", "--output", help="file to write (default: standard output)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    output = Path(args.output) if args.output else None
    if output is not None:
        # checked first, so that a bad path costs no translation and names no temporary file
        if output.is_dir():
            raise CLIError(f"{output} is a folder; give a file name")
        if not output.parent.is_dir():
            raise CLIError(f"cannot write {output}: folder {str(output.parent)!r} does not exist")
    text = export(args.method, args.target, depth_map=args.depth_map)
    if output is None:
        sys.stdout.write(text)
        return 0
    try:
        write_text(output, text)
    except OSError as error:
        raise CLIError(f"cannot write {output}: {error.strerror or error}") from None
    print(f"wrote {output}", file=sys.stderr)
    return 0
