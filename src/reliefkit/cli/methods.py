"""``reliefkit methods``: every registered method, its parameters, defaults and reference."""

from __future__ import annotations

import argparse
import json

from rich.table import Table
from rich.text import Text

from .. import methods as registry
from ._console import Console


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "methods",
        help="list the registered methods and their parameters",
        description="List every registered method with its parameters, defaults and reference.",
        epilog="example: reliefkit methods --json",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def describe() -> list[dict]:
    rows = []
    for name in registry.names():
        method = registry.get(name)
        rows.append({
            "name": name,
            "kind": method.kind,
            "summary": method.summary,
            "reference": method.reference,
            "params": [{"name": p.name, "default": p.default, "doc": p.doc} for p in method.params],
        })
    return rows


def param_text(params: list[dict]) -> str:
    """``name=default: doc`` per parameter, one a line."""
    return "\n".join(f"{p['name']}={p['default']!r}: {p['doc']}" for p in params) or "—"


def table(rows: list[dict]) -> Table:
    """Readable at 80 columns: names and ``name=default`` words are never broken; the
    descriptions wrap at spaces."""
    out = Table(title="reliefkit methods", show_lines=True)
    longest_name = max(len(r["name"]) for r in rows)
    longest_setting = max((len(f"{p['name']}={p['default']!r}:") for r in rows
                           for p in r["params"]), default=1)
    out.add_column("method (kind)", no_wrap=True, min_width=longest_name)
    out.add_column("what it does — reference", ratio=1, overflow="fold")
    out.add_column("parameters (defaults)", ratio=1, min_width=longest_setting,
                   overflow="fold")
    for row in rows:
        name = Text(row["name"], style="bold")
        name.append(f"\n{row['kind']}", style="dim")
        summary = Text(row["summary"])
        if row["reference"] and row["reference"] != "—":
            summary.append(f"\n{row['reference']}", style="dim")
        out.add_row(name, summary, param_text(row["params"]))
    return out


def run(args: argparse.Namespace) -> int:
    rows = describe()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    Console().print(table(rows))
    return 0
