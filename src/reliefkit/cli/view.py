"""``reliefkit view``: an interactive window over a relief material (GL backend)."""

from __future__ import annotations

import argparse

from .. import methods as registry
from ..scene import DEFAULT_AZIMUTH, DEFAULT_VIEW, SURFACES
from ._material import add_material_options, load_material
from ._scene import parse_size, surface_from_args


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "view",
        help="open an interactive viewer (orbit with the mouse, switch methods by key)",
        description="Open a window showing a relief material rendered by the GL backend: left "
        "drag orbits, right drag moves the light, M/N switch method, +/- scale, [/] layers or "
        "iterations, S shadows, R reference plane, C silhouettes, O overlay, Esc quits.",
        epilog="example: reliefkit view --material bricks --method pom --surface sphere",
    )
    add_material_options(parser)
    parser.add_argument("--method", default="iterative", choices=registry.names(),
                        help="the method shown first (default iterative)")
    parser.add_argument("--view", type=float, default=DEFAULT_VIEW, metavar="DEG",
                        help=f"view angle θ from the normal (default {DEFAULT_VIEW:g})")
    parser.add_argument("--azimuth", type=float, default=DEFAULT_AZIMUTH, metavar="DEG",
                        help=f"view azimuth φ (default {DEFAULT_AZIMUTH:g})")
    parser.add_argument("--size", default="640x480", metavar="WxH",
                        help="window size (default 640x480)")
    parser.add_argument("--surface", default="plane", metavar="NAME|FILE",
                        help=f"what the relief is mapped onto: {', '.join(SURFACES)}, or a mesh "
                        "file (.obj, .gltf, .glb) (default plane)")
    parser.add_argument("--silhouettes", action="store_true",
                        help="start with silhouettes on (methods that support them; C toggles)")
    parser.add_argument("--screenshot", metavar="FILE.png",
                        help="save the first frame, read back from the window, as a PNG")
    parser.add_argument("--frames", type=int, default=None, metavar="N",
                        help="quit after N frames (default: run until closed)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..render.gl import shader_methods
    from ..render.viewer import ViewState, run_viewer

    if args.method not in shader_methods():
        raise ValueError(f"method {args.method!r} has no shader (the viewer runs on the GL "
                         "backend)")
    width, height = parse_size(args.size)
    material = load_material(args)
    scale = material.default_scale if args.scale is None else args.scale
    surface = surface_from_args(args)
    state = ViewState(method=args.method, scale=float(scale), view=args.view,
                      azimuth=args.azimuth, width=width, height=height, surface=surface)
    if args.silhouettes:
        state.set_silhouettes(True)
    return run_viewer(material, state, screenshot=args.screenshot, frames=args.frames)
