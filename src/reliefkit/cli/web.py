"""``reliefkit web [MAP]``: serve the three.js page on 127.0.0.1 and print its address."""

from __future__ import annotations

import argparse
import sys
import webbrowser

from .. import materials
from . import CLIError
from ._material import add_map_options
from .bake import _source


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "web",
        help="serve a local three.js page that runs the methods on a height map",
        description="Serve a page on 127.0.0.1 that runs every method's exported three.js "
        "module on MAP (baked at start) on a plane and a torus: orbit controls, a method "
        "switch, sliders for the scale and the layer counts, the fetch count as a heat map, "
        "and any height map dropped on the page (baked by the server).",
        epilog="example: reliefkit web bricks_height.png --scale 0.05",
    )
    parser.add_argument("map", metavar="MAP", nargs="?", default=materials.DEFAULT,
                        help=f"a height-map image, a folder of maps, or a built-in material "
                        f"(default {materials.DEFAULT})")
    parser.add_argument("--port", type=int, default=0,
                        help="port to listen on (default: a free one)")
    parser.add_argument("--scale", type=float, default=None, metavar="S",
                        help="relief depth s in texture units (default: the material's)")
    add_map_options(parser, texture_size=256)
    parser.add_argument("--open", action="store_true", help="open the page in a browser")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..web.server import ReliefServer

    if not 0 <= args.port <= 65535:
        raise CLIError(f"--port must lie in [0, 65535], got {args.port}")
    if args.scale is not None and not args.scale > 0.0:
        raise CLIError(f"--scale must be positive, got {args.scale:g}")
    server = ReliefServer(_source(args), port=args.port, scale=args.scale)
    print(f"reliefkit web: serving {server.url} (Ctrl-C to stop)", file=sys.stderr, flush=True)
    if args.open:
        webbrowser.open(server.url)
    try:
        server.serve_forever()
    finally:
        server.close()
    return 0
