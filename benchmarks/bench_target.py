"""DESIGN §4's target for ``iterative_robust``: cost per warp against each peer's cheapest setting.

    .venv/bin/python benchmarks/bench_target.py [--texture-size 512] [--side 64] [--patches 4]
        [--materials bricks,fbm,...] [--thetas 30,45,60,75,85] [--scales 0.02,0.05,0.1]
        [--state benchmarks/results/target.jsonl] [--markdown FILE] [--fronts DIR]
        [--peers-from OLD_STATE [--remeasure PEER ...]]

Per built-in material × scale × view angle (azimuth 30°), on rays one texel apart — ``--patches``
square patches of ``--side``² rays at seeded places on the tile, each a whole number of 8×4
blocks (:mod:`reliefkit.evaluate.cost`) — it measures ``iterative_robust`` at its defaults (share
of rays more than 1 texel off ``exact``, mean and block-max fetches) and, for each peer (``pom``,
``relief``, ``secant``, ``cone``, ``qdm``, ``maxmip``), the smallest fixed layer/step count in
1…256 that keeps the share ≤ 1 %, found by bisection (error falls as the count grows). The
cheapest of those by block max is the one compared against: the target holds where the share is
≤ 1 % and the ratio of block maxima is ≤ 1.0 (≤ 0.5 at θ ≥ 75°); where no peer setting reaches
1 %, the ratio is taken against the peers at 256.

Each finished case is appended to ``--state`` (JSON lines), so a stopped run resumes where it
stopped. ``--markdown`` writes the table (and a summary) for docs/results.md; ``--fronts``
writes the error–cost front plots of every method for a few cases. ``--peers-from`` takes each
case's peer results from an earlier state file (same sizes and cases) and measures only
``iterative_robust``: after a change to the method alone, the peers' bisections need not run
again; ``--remeasure PEER`` (repeatable) bisects that peer again too, after a change that
touches it (the cheapest peer is then chosen again from the updated ones).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import reliefkit as rk
from reliefkit._atomic import write_text
from reliefkit.evaluate.cost import (
    PEER_COUNTS,
    TARGET_SCALES,
    TARGET_THETAS,
    TargetRow,
    WarpBench,
    cheapest,
    target_row,
)

LEVEL = 0.01  # target_row's default: at most 1 % of rays more than 1 texel off


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x]


def load_state(path: Path) -> dict[tuple, dict]:
    done = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut off by a stop: measured again
            done[(row["material"], row["scale"], row["theta"])] = row
    return done


def summary_by_angle(rows: list[dict]) -> list[str]:
    """One table line per view angle: how often the target holds, and by how much it misses."""
    from collections import Counter
    from statistics import median

    lines = []
    for theta in sorted({r["theta"] for r in rows}):
        group = [r for r in rows if r["theta"] == theta]
        ratios = [r["ratio"] for r in group]
        peers = Counter(r["versus"].split()[0] for r in group)
        lines.append(
            f"| {theta:.0f}° | {len(group)} | {sum(r['share_over_1'] <= LEVEL for r in group)} | "
            f"{sum(r['ratio'] <= r['bound'] for r in group)} (≤ {group[0]['bound']:g}) | "
            f"{median(ratios):.2f} | {min(ratios):.2f}–{max(ratios):.2f} | "
            + ", ".join(f"{name} {count}" for name, count in peers.most_common()) + " |")
    return lines


def markdown(rows: list[dict], args: argparse.Namespace) -> str:
    met = sum(r["met"] for r in rows)
    accurate = sum(r["share_over_1"] <= LEVEL for r in rows)
    grazing = [r for r in rows if r["theta"] >= 75.0]
    lines = [
        f"`python benchmarks/bench_target.py --texture-size {args.texture_size} --side "
        f"{args.side} --patches {args.patches}` — {args.patches} patches of {args.side}² rays one "
        f"texel apart per case, materials at {args.texture_size}², azimuth 30°; each peer's "
        "cheapest count in 1…256 by bisection.",
        "",
        f"- accuracy (≤ 1 % of rays > 1 texel): **{accurate} of {len(rows)}** cases",
        f"- the whole target (accuracy and the block-max ratio): **{met} of {len(rows)}**",
        f"- ratio ≤ 1.0 at θ < 75°: {sum(r['ratio'] <= 1.0 for r in rows if r['theta'] < 75)} "
        f"of {sum(r['theta'] < 75 for r in rows)}; ratio ≤ 0.5 at θ ≥ 75°: "
        f"{sum(r['ratio'] <= 0.5 for r in grazing)} of {len(grazing)}; ratio ≤ 1.0 at θ ≥ 75°: "
        f"{sum(r['ratio'] <= 1.0 for r in grazing)} of {len(grazing)}",
        "",
        "| θ | cases | accurate | ratio ≤ bound | median ratio | range of ratios | cheapest "
        "peer (cases) |",
        "|---|---|---|---|---|---|---|",
        *summary_by_angle(rows),
        "",
        "| material | s | θ | robust > 1 texel | robust mean / block max | cheapest peer "
        "(block max, mean) | ratio (block max) | bound | met |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        reached = "" if r["peer_reached"] else " (none reaches 1 %: at 256)"
        lines.append(
            f"| {r['material']} | {r['scale']:g} | {r['theta']:.0f}° | "
            f"{100 * r['share_over_1']:.2f} % | {r['fetches_mean']:.1f} / "
            f"{r['fetches_block_max']:.1f} | {r['versus']}{reached} ({r['versus_block_max']:.1f}, "
            f"{r['versus_mean']:.1f}) | {r['ratio']:.2f} | ≤ {r['bound']:.1f} | "
            f"{'yes' if r['met'] else 'no'} |")
    return "\n".join(lines) + "\n"


def plot_fronts(args: argparse.Namespace, fields: dict[str, rk.HeightField]) -> None:
    from reliefkit.evaluate.fronts import fronts, plot_fronts

    chosen = [(m, s, t) for m in ("bricks", "fbm", "gravel_photo") if m in fields
              for s, t in ((0.05, 45.0), (0.05, 75.0), (0.1, 85.0))]
    cases = []
    for material, scale, theta in chosen:
        bench = WarpBench(fields[material], patches=args.patches, side=args.side)
        cases.append((f"{material}, s = {scale:g}, θ = {theta:.0f}°",
                      fronts(bench, theta, scale)))
        print(f"fronts: {material} s={scale:g} θ={theta:.0f}", file=sys.stderr, flush=True)
    out = Path(args.fronts)
    out.mkdir(parents=True, exist_ok=True)
    print(f"wrote {plot_fronts(cases, out / 'fronts.png')}", file=sys.stderr)


def with_own(row: dict, own, peers: dict | None = None) -> dict:
    """``row`` (a stored case) with the method's figures replaced by ``own`` (a Cost) and the
    ratios and the verdict recomputed; ``peers`` (name: Cost or None) replaces those peers'
    results, and the cheapest peer is then chosen again."""
    target = replace(TargetRow.from_dict(row, level=LEVEL), own=own)
    return (target.with_peers(peers) if peers else target).as_dict()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--texture-size", type=int, default=512)
    parser.add_argument("--side", type=int, default=64, help="rays per side of a patch")
    parser.add_argument("--patches", type=int, default=4)
    parser.add_argument("--materials", default=",".join(rk.materials.names()))
    parser.add_argument("--thetas", type=floats, default=list(TARGET_THETAS))
    parser.add_argument("--scales", type=floats, default=list(TARGET_SCALES))
    parser.add_argument("--state", default="benchmarks/results/target.jsonl")
    parser.add_argument("--markdown", help="write the table for docs/results.md here")
    parser.add_argument("--fronts", help="write the error-cost front plots into this folder")
    parser.add_argument("--peers-from", help="an earlier state file: reuse its peer results, "
                        "measure only iterative_robust")
    parser.add_argument("--remeasure", action="append", default=[], choices=sorted(PEER_COUNTS),
                        metavar="PEER", help="with --peers-from: bisect this peer again")
    args = parser.parse_args()
    if args.remeasure and not args.peers_from:
        parser.error("--remeasure needs --peers-from")
    peers_from = None
    if args.peers_from:
        if not Path(args.peers_from).is_file():
            parser.error(f"--peers-from: no such file: {args.peers_from}")
        peers_from = load_state(Path(args.peers_from))
    state = Path(args.state)
    state.parent.mkdir(parents=True, exist_ok=True)
    done = load_state(state)
    materials = [m for m in args.materials.split(",") if m]
    fields = {m: rk.materials.builtin(m, size=args.texture_size).height for m in materials}
    start = time.perf_counter()
    rows = []
    total = len(materials) * len(args.scales) * len(args.thetas)
    for material in materials:
        bench = None
        for scale in args.scales:
            for theta in args.thetas:
                key = (material, scale, theta)
                if key not in done:
                    if bench is None:
                        bench = WarpBench(fields[material], patches=args.patches,
                                          side=args.side)
                    if peers_from is not None:
                        if key not in peers_from:
                            sys.exit(f"bench_target.py: {args.peers_from} has no case "
                                     f"{material} s={scale:g} θ={theta:g}")
                        own = bench.measure("iterative_robust", theta, scale)
                        again = {peer: cheapest(bench, peer, theta, scale, level=LEVEL)[0]
                                 for peer in args.remeasure}
                        try:
                            row = with_own(peers_from[key], own, again)
                        except ValueError as error:
                            sys.exit(f"bench_target.py: {material} s={scale:g} "
                                     f"θ={theta:g}: {error}")
                    else:
                        row = target_row(bench, material, theta, scale).as_dict()
                    with state.open("a") as f:
                        f.write(json.dumps(row) + "\n")
                    done[key] = row
                row = done[key]
                rows.append(row)
                print(f"[{len(rows)}/{total}] {material} s={scale:g} θ={theta:.0f}°: "
                      f"{100 * row['share_over_1']:.2f} % > 1 texel, block max "
                      f"{row['fetches_block_max']:.1f} vs {row['versus']} "
                      f"{row['versus_block_max']:.1f}: ratio {row['ratio']:.2f} "
                      f"{'met' if row['met'] else 'not met'}", file=sys.stderr, flush=True)
    table = markdown(rows, args)
    sys.stdout.write(table)
    if args.markdown:
        write_text(args.markdown, table)
    if args.fronts:
        plot_fronts(args, fields)
    print(f"({time.perf_counter() - start:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
