"""``reliefkit ops``: float operations per loop iteration, read from each method's SPIR-V."""

from __future__ import annotations

import argparse
import json
import re

from rich import box
from rich.table import Table

from .. import methods as registry
from .. import ops, shaders
from ._console import Console


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "ops",
        help="count the arithmetic per loop iteration in each method's compiled shader",
        description="Compile each method's shader with glslang to SPIR-V and count float "
        "multiplies, adds, FMAs, divisions, square roots, transcendental functions, comparisons "
        "and texture fetches per loop iteration and per pixel (DESIGN §4's rule: loop-invariant "
        "work hoisted, an FMA is one multiply and one add, the loop counter not counted).",
        epilog="example: reliefkit ops --method iterative",
    )
    parser.add_argument("--method", choices=registry.names(), action="append",
                        help="only this method (repeatable; default: every method)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--markdown", action="store_true",
                        help="print a Markdown table (as in docs/shaders.md)")
    parser.set_defaults(func=run)


def rows(names: list[str]) -> list[dict]:
    """One row per loop of each method and one for its per-pixel work outside the loops."""
    table = []
    for name in names:
        if not shaders.has_method(name):
            raise ValueError(f"method {name!r} has no shader yet")
        counted = ops.method_ops(name)
        for loop in counted.loops:
            table.append({"method": name, "region": "per iteration", "loop": loop.source,
                          "line": loop.line, "depth": loop.depth,
                          **loop.per_iteration.as_dict()})
        table.append({"method": name, "region": "per pixel", "loop": "", "line": 0, "depth": 0,
                      **counted.per_pixel.as_dict()})
    return table


_SHORT = {"transcendental": "trans", "compare": "cmp"}


def loop_label(source: str) -> str:
    """A loop's header line shortened to its condition: ``for i < n``, ``while h > t``."""
    match = re.match(r"\s*for\s*\(([^;]*);([^;]*);", source)
    if match:
        return f"for {match.group(2).strip()}"
    match = re.match(r"\s*while\s*\((.*)\)", source)
    if match:
        return f"while {match.group(1).strip()}"
    return source.rstrip("{ ").strip() or "loop"


def short_label(source: str) -> str:
    """:func:`loop_label` with the arguments of function calls elided: ``f(…) >= t``."""
    return re.sub(r"\b(\w+)\([^()]*\)", r"\1(…)", loop_label(source))


def markdown(table_rows: list[dict]) -> str:
    """The rows as a Markdown table, one line per loop and one per method's per-pixel work."""
    lines = ["| method | loop (per iteration) / per pixel | " + " | ".join(ops.COLUMNS) + " |",
             "|" + " --- |" * (len(ops.COLUMNS) + 2)]
    for row in table_rows:
        loop = (f"`{loop_label(row['loop'])}` (depth {row['depth']})" if row["loop"]
                else "per pixel")
        lines.append(f"| `{row['method']}` | {loop} | "
                     + " | ".join(str(row[c]) for c in ops.COLUMNS) + " |")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    names = args.method or [n for n in registry.names() if shaders.has_method(n)]
    table_rows = rows(names)
    if args.json:
        print(json.dumps(table_rows, indent=2))
        return 0
    if args.markdown:
        print(markdown(table_rows))
        return 0
    Console().print(table(table_rows))
    return 0


def table(table_rows: list[dict]) -> Table:
    """Readable at 80 columns: the counts and the method names are never wrapped; the loop's
    header wraps in what is left."""
    out = Table(title="float operations in the compiled shaders (SPIR-V), per iteration of "
                "each loop and per pixel outside the loops", box=box.SIMPLE_HEAD,
                collapse_padding=True, pad_edge=False)
    out.add_column("method", no_wrap=True)
    out.add_column("loop", ratio=1, min_width=10, overflow="fold")
    for column in ops.COLUMNS:
        out.add_column(_SHORT.get(column, column), justify="right", no_wrap=True)
    for row in table_rows:
        loop = (f"{'  ' * max(row['depth'] - 1, 0)}{short_label(row['loop'])} "
                f"(line {row['line']})" if row["loop"] else "per pixel")
        out.add_row(row["method"], loop, *(str(row[column]) for column in ops.COLUMNS))
    return out
