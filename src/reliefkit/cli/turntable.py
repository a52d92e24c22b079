"""``reliefkit turntable``: an orbiting view per method, its swimming, as a GIF or MP4."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.table import Table

from .. import materials
from ..methods.rays import REFERENCE_PLANES
from ..scene import DEFAULT_VIEW
from . import CLIError
from ._common import add_deprecated_alias
from ._console import Console

EXAMPLE = """examples:
  reliefkit turntable --material bricks --method offset_limiting --method iterative \\
      --view 60 -o bricks.gif
  reliefkit turntable --material sine --method parallax --frames 48 -o sine.mp4
The exact reference is always shown on the right and scores 0 swimming; each panel of the
animation is labelled with its method."""
#: the methods shown when none is named
DEFAULT_METHODS = ("offset_limiting", "iterative")


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "turntable", help="orbit the eye around a material: swimming per method, and a video",
        description="Orbit the eye around the surface at a fixed angle from the normal; "
        "measure how far each method's texture drifts against exact across the frames "
        "(swimming, in texels) and save the rendered turntable, methods side by side with "
        "exact, as an animated GIF or an MP4.",
        epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--material", default=materials.DEFAULT, metavar="NAME|FILE|DIR",
                        help=f"a built-in ({', '.join(materials.names())}), a height-map file "
                        f"or a material folder (default {materials.DEFAULT})")
    parser.add_argument("--method", action="append", default=[], metavar="NAME",
                        help="method to show (repeatable; default: "
                        f"{', '.join(DEFAULT_METHODS)})")
    parser.add_argument("--view", type=float, default=DEFAULT_VIEW, metavar="DEG",
                        help=f"the orbit's angle θ from the normal, [0, 90) (default "
                        f"{DEFAULT_VIEW:g})")
    add_deprecated_alias(parser, "--theta", "--view", "view", type=float)
    parser.add_argument("--frames", type=int, default=24, metavar="N",
                        help="frames over one full turn (default 24)")
    parser.add_argument("--scale", type=float, metavar="S",
                        help="relief depth s (default: the material's own)")
    parser.add_argument("--texture-size", type=int, default=128, metavar="N",
                        help="built-in material size in texels (default 128)")
    parser.add_argument("--size", type=int, default=128, metavar="N", dest="image_size",
                        help="pixels per side of each panel (default 128)")
    add_deprecated_alias(parser, "--image-size", "--size", "image_size", type=int)
    parser.add_argument("--reference-plane", default="bottom", dest="reference",
                        choices=tuple(REFERENCE_PLANES),
                        help="where the polygon sits in the relief volume (default bottom)")
    parser.add_argument("--fps", type=float, default=12.0,
                        help="frames per second of the animation (default 12)")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="animation to write, .gif or .mp4 (default: none, the table only)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing output")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..evaluate import motion
    from ..evaluate.spec import check_material

    methods = args.method or list(DEFAULT_METHODS)
    if args.frames < 2:
        raise CLIError(f"--frames must be at least 2, got {args.frames}")
    if args.image_size < 8 or args.texture_size < 2:
        raise CLIError("--size must be at least 8 and --texture-size at least 2")
    if not 0.0 <= args.view < 90.0:
        raise CLIError(f"--view must lie in [0, 90), got {args.view:g}")
    if args.fps <= 0:
        raise CLIError(f"--fps must be positive, got {args.fps:g}")
    output = Path(args.output) if args.output else None
    if output is not None:
        if output.suffix.lower() not in motion.FORMATS:
            raise CLIError(f"output must end in {' or '.join(motion.FORMATS)}, got {output.name}")
        if output.exists() and not args.force:
            raise CLIError(f"{output} exists (use --force to overwrite)")
        if not output.parent.is_dir():
            raise CLIError(f"folder {output.parent} does not exist")
    check_material(args.material)
    material = args.material
    if materials.is_builtin(material) and not Path(material).exists():
        material = materials.canonical(material)
    table = Table(title=f"swimming on {material}, θ = {args.view:g}°, {args.frames} frames")
    for column in ("method", "swimming (texels)", "jitter (texels/frame)", "mean error"):
        table.add_column(column)
    for name in [*methods, "exact"]:
        found = motion.swimming(material, name, theta=args.view, frames=args.frames,
                                scale=args.scale, size=args.texture_size,
                                reference=args.reference)
        table.add_row(name, f"{found.swimming:.3f}", f"{found.jitter:.3f}",
                      f"{found.error_mean:.3f}")
    Console(soft_wrap=True).print(table)
    if output is not None:
        frames = motion.turntable_frames(material, [*methods, "exact"], theta=args.view,
                                         frames=args.frames, scale=args.scale,
                                         size=args.texture_size, image_size=args.image_size,
                                         reference=args.reference)
        motion.save_animation(output, frames, fps=args.fps)
        print(f"turntable ({', '.join(methods)} | exact) → {output}")
    return 0
