"""``reliefkit claims``: the paper's four claims measured, each with a verdict and its numbers."""

from __future__ import annotations

import argparse
import json

from rich.table import Table

from ._common import add_deprecated_alias
from ._console import Console

EXAMPLE = """examples:
  reliefkit claims                                   # every built-in material, 30–85°
  reliefkit claims --material bricks --theta 60,85 --json
  reliefkit claims --target                          # DESIGN §4's target for iterative_robust
"""

_COLOURS = {"holds": "green", "partly": "yellow", "fails": "red", "not measured": "magenta"}


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "claims", help="measure the paper's claims and print a verdict for each",
        description="Measure each claim of the paper on the built-in materials (or the ones "
        "given) and print a verdict with its numbers; a claim the numbers do not support is "
        "reported as failing. --target prints DESIGN §4's target table for iterative_robust "
        "instead.", epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--material", action="append", default=[],
                        help="built-in name or material path (repeatable; default: all)")
    parser.add_argument("--theta", action="append", default=[],
                        help="view angles (default 30,45,60,75,85)")
    parser.add_argument("--scale", action="append", default=[],
                        help="relief depths (default 0.1; target: 0.02,0.05,0.1)")
    parser.add_argument("--texture-size", type=int, metavar="N",
                        help="material size in texels (default 128; target 512)")
    parser.add_argument("--resolution", type=int,
                        help="rays per side (default 64; target: 4 patches of 64² rays one "
                        "texel apart)")
    parser.add_argument("--size", type=int, default=64, metavar="N", dest="image_size",
                        help="rendered image side in pixels for claim 3 (default 64)")
    add_deprecated_alias(parser, "--image-size", "--size", "image_size", type=int)
    parser.add_argument("--target", action="store_true",
                        help="the iterative_robust target table of DESIGN §4 instead")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress on stderr (default: only when stderr is a terminal)")
    parser.add_argument("--quiet", action="store_true", help="no progress (--no-progress)")
    parser.set_defaults(func=run)


def _values(items, default):
    from ..evaluate.sweep import parse_values

    out = []
    for item in items:
        out.extend(float(v) for v in parse_values(item))
    return out or list(default)


def _check_positive(name: str, value: int | None) -> None:
    if value is not None and value < 1:
        raise ValueError(f"--{name} must be a positive integer, got {value}")


def run(args: argparse.Namespace) -> int:
    from ..evaluate import claims

    for name, option in (("texture_size", "texture-size"), ("resolution", "resolution"),
                         ("image_size", "size")):
        _check_positive(option, getattr(args, name))
    progress = False if args.quiet else args.progress
    materials = [m for item in args.material for m in item.split(",") if m]
    if args.target:
        rows = claims.target_table(
            materials or None, thetas=_values(args.theta, claims.TARGET_THETAS),
            scales=_values(args.scale, claims.TARGET_SCALES), size=args.texture_size or 512,
            resolution=args.resolution or 64, progress=progress)
        if args.json:
            print(json.dumps(rows, indent=2))
        else:
            print_target(rows)
        return 0
    found = claims.evaluate_claims(
        materials or None, thetas=_values(args.theta, claims.CLAIM_THETAS),
        scales=_values(args.scale, (0.1,)), size=args.texture_size or 128,
        resolution=args.resolution or 64, image_size=args.image_size, progress=progress)
    if args.json:
        print(json.dumps([c.as_dict() for c in found], indent=2))
        return 0
    console = Console(soft_wrap=True)
    for claim in found:
        colour = _COLOURS.get(claim.verdict, "white")
        console.print(f"[bold]Claim {claim.number}[/bold]: {claim.statement}")
        console.print(f"  verdict: [bold {colour}]{claim.verdict.upper()}[/bold {colour}]")
        console.print(f"  {claim.summary}")
        console.print(f"  [dim]rule: {claim.rule}[/dim]")
    return 0


def _pct(value) -> str:
    return "—" if value is None else f"{100 * value:.2f} %"


def print_target(rows) -> None:
    table = Table(title="iterative_robust vs DESIGN §4's target: ≤ 1 % > 1 texel; block-max "
                  "fetches ≤ 1.0× (θ ≥ 75°: 0.5×) the cheapest peer reaching 1 %")
    for column in ("material", "θ", "s", "> 1 texel", "fetches mean / block max",
                   "cheapest peer at 1 %", "its block max", "ratio", "met", "iterative bottom",
                   "iterative top"):
        table.add_column(column, overflow="fold")
    for r in rows:
        peer = r["versus"] if r["peer_reached"] else f"none (vs {r['versus']})"
        table.add_row(
            r["material"], f"{r['theta']:g}", f"{r['scale']:g}", _pct(r["share_over_1"]),
            f"{r['fetches_mean']:.1f} / {r['fetches_block_max']:.1f}", peer,
            f"{r['versus_block_max']:.1f}", f"{r['ratio']:.2f} (≤ {r['bound']:g})",
            "yes" if r["met"] else "NO",
            f"{_pct(r['iterative_bottom_share'])} / {r['iterative_bottom_fetches']:.1f}",
            f"{_pct(r['iterative_top_share'])} / {r['iterative_top_fetches']:.1f}")
    console = Console()
    if not console.is_terminal:  # a file or a pipe: wide enough that no cell wraps
        console = Console(width=180)
    console.print(table)
    met = sum(r["met"] for r in rows)
    console.print(f"target met in {met} of {len(rows)} cases"
                  + (f"; peers not registered: {rows[0]['peers_missing']}"
                     if rows and rows[0]["peers_missing"] else ""))
