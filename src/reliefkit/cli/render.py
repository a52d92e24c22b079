"""``reliefkit render``: one image of a material displaced by one method, with its AOVs."""

from __future__ import annotations

import argparse

from ..render import BACKENDS, RenderResult, render
from ..render.output import IMAGE_SUFFIXES, aov_paths, save_result
from ._common import (
    add_method_options,
    check_method,
    check_output,
    method_params,
    prepare_method,
    progress_bar,
)
from ._material import add_material_options, load_material, material_label
from ._scene import add_scene_options, scene_from_args

EXAMPLE = """examples:
  reliefkit render --material bricks --method iterative --view 75 --azimuth 30 -o out.png
  reliefkit render --material rock_height.png --albedo rock_color.jpg --method pom \\
      --layers 64 --shadows soft -o pom.exr
  reliefkit render --method iterative --max-iterations 32 --reference-plane top --error -o i.png
  reliefkit render --surface sphere --method pom --silhouettes true --reference-plane top -o s.png
  reliefkit render --surface model.glb --method relief --silhouettes true -o model.png
Without -o the image goes to ./render-MATERIAL-METHOD-VIEW.png (render-bricks-iterative-60.png)."""


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "render",
        help="render a material with one displacement method",
        description="Render a relief material on a plane, a cylinder, a sphere, a torus or a mesh "
        "file with one displacement method, lit by the paper's Blinn model; write a PNG or JPEG "
        "(sRGB), an OpenEXR or .npy (linear float32) image and optionally its AOVs (uv, depth, "
        "fetches, iterations, converged, ...) as .npy files. On a curved surface --error "
        "measures against the curved ground truth, traced in 3-D.",
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="output image: .png or .jpg (sRGB), .exr or .npy (linear float32) "
                        "(default ./render-MATERIAL-METHOD-VIEW.png)")
    parser.add_argument("--force", action="store_true", help="overwrite existing outputs")
    parser.add_argument("--bits", type=int, choices=(8, 16), default=8,
                        help="PNG bits per channel (default 8; JPEG is always 8, EXR float)")
    parser.add_argument("--aovs", action="store_true",
                        help="also write every AOV beside the image (OUT.uv.npy, OUT.depth.npy…)")
    parser.add_argument("--error", action="store_true",
                        help="also trace `exact` and report (and with --aovs save) texel error")
    parser.add_argument("--backend", choices=tuple(BACKENDS), default="cpu",
                        help="renderer (default cpu, the reference)")
    add_material_options(parser)
    add_scene_options(parser)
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
    parts.append(timing(result.seconds))
    return "; ".join(parts)


def timing(seconds: dict[str, float]) -> str:
    """Trace time, with the precomputation and first-call compilation apart."""
    text = f"trace {seconds.get('trace', float('nan')):.3f} s"
    extras = [f"{name} {seconds[name]:.3f} s" for name in ("precompute", "compile")
              if seconds.get(name, 0.0) >= 0.0005]
    return text + (f" ({', '.join(extras)} apart)" if extras else "")


def default_output(args: argparse.Namespace) -> str:
    return f"render-{material_label(args.material)}-{args.method}-{args.view:g}.png"


def run(args: argparse.Namespace) -> int:
    method = check_method(args.method)
    params = method_params(args, method)
    output = check_output(args.output or default_output(args), force=args.force,
                          suffixes=IMAGE_SUFFIXES)
    if args.aovs:
        names = [n for n in RenderResult.AOV_NAMES if args.error or n != "error"]
        for path in aov_paths(output, names).values():
            check_output(path, force=args.force, suffixes=(".npy",))
    scene = scene_from_args(args)
    # the defaults of the surface (iterative_robust's silhouettes are on where it is curved)
    params = method_params(args, method, curved=scene.surface.curved)
    material = load_material(args)
    prepare_method(method, material, params)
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
