"""``reliefkit render``: one image of a material displaced by one method, with its AOVs."""

from __future__ import annotations

import argparse

from ..render import BACKENDS, RenderResult, render
from ..render.output import aov_paths, save_result
from ._common import (
    add_material_options,
    add_method_options,
    add_scene_options,
    check_method,
    check_output,
    load_material,
    method_params,
    progress_bar,
    scene_from_args,
)

EXAMPLE = """examples:
  reliefkit render --material bricks --method iterative --view 75 --azimuth 30 -o out.png
  reliefkit render --material rock_height.png --method pom --layers 64 --shadows soft -o pom.png
  reliefkit render --method iterative --max-iterations 32 --reference-plane top --error -o i.png
  reliefkit render --surface sphere --method pom --silhouettes true --reference-plane top -o s.png
  reliefkit render --surface model.glb --method relief --silhouettes true -o model.png
"""


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "render",
        help="render a material with one displacement method",
        description="Render a relief material on a plane, a cylinder, a sphere, a torus or a mesh "
        "file with one displacement method, lit by the paper's Blinn model; write a PNG (sRGB) "
        "or .npy (linear) image and optionally its AOVs (uv, depth, fetches, iterations, "
        "converged, ...) as .npy files. On a curved surface --error measures against the "
        "curved ground truth, traced in 3-D.",
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="output image, .png (sRGB) or .npy (linear float32)")
    parser.add_argument("--force", action="store_true", help="overwrite existing outputs")
    parser.add_argument("--bits", type=int, choices=(8, 16), default=8,
                        help="PNG bits per channel (default 8)")
    parser.add_argument("--aovs", action="store_true",
                        help="also write every AOV beside the image (OUT.uv.npy, OUT.depth.npy…)")
    parser.add_argument("--error", action="store_true",
                        help="also trace `exact` and report (and with --aovs save) texel error")
    parser.add_argument("--backend", choices=tuple(BACKENDS), default="cpu",
                        help="renderer (default cpu, the reference)")
    add_material_options(parser)
    add_scene_options(parser, view=45.0)
    add_method_options(parser)
    parser.set_defaults(func=run)


def describe(result) -> str:
    stats = result.summary()
    parts = [f"{result.method} on {result.material}, s={result.scale:g}, "
             f"{result.reference} plane"]
    if stats.get("pixels"):
        parts.append(f"mean fetches {stats['mean_fetches']:.2f}")
        parts.append(f"converged {100 * stats['converged_share']:.1f}%")
        if "mean_error" in stats:
            parts.append(f"mean error {stats['mean_error']:.3f} texels, "
                         f"{100 * stats['share_over_1']:.2f}% > 1 texel")
    return "; ".join(parts)


def run(args: argparse.Namespace) -> int:
    method = check_method(args.method)
    params = method_params(args, method)
    output = check_output(args.output, force=args.force, suffixes=(".png", ".npy"))
    if args.aovs:
        names = [n for n in RenderResult.AOV_NAMES if args.error or n != "error"]
        for path in aov_paths(output, names).values():
            check_output(path, force=args.force, suffixes=(".npy",))
    scene = scene_from_args(args)
    material = load_material(args)
    with progress_bar(f"rendering {method}", total=1) as advance:
        result = render(scene, material, method, backend=args.backend,
                        reference=args.reference_plane, scale=args.scale, shadows=args.shadows,
                        shadow_steps=args.shadow_steps, with_error=args.error,
                        samples=args.samples, **params)
        advance()
    written = save_result(result, output, bits=args.bits, aovs=args.aovs)
    height, width = result.image.shape[:2]
    print(f"wrote {written[0]} ({width}x{height}): {describe(result)}")
    if len(written) > 1:
        print(f"wrote {len(written) - 1} AOVs beside it ({', '.join(p.name for p in written[1:])})")
    return 0
