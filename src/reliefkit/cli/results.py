"""``reliefkit results``: export a results database as CSV or JSON, filtered."""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys

from . import CLIError

EXAMPLE = """examples:
  reliefkit results results.db --method pom --theta 75 --format csv -o pom75.csv
  reliefkit results results.db --where material=bricks --columns method,params,share_over_1
"""


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "results", help="export sweep results as CSV or JSON, with filters",
        description="Print or write the rows of a results database made by `reliefkit sweep`.",
        epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("database", metavar="DB",
                        help="the results database (SQLite) written by `reliefkit sweep -o DB`")
    parser.add_argument("--format", choices=("csv", "json"), default="csv",
                        help="csv (one header line, one row per cell) or json (a list of "
                        "objects); default csv")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="write to this file (default: standard output)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing output")
    filters = parser.add_argument_group(
        "filters", "each repeatable; a row is kept when it matches one of the values given "
        "for every option used")
    filters.add_argument("--method", action="append", default=[], metavar="NAME",
                         help="a method name (e.g. pom)")
    filters.add_argument("--material", action="append", default=[], metavar="NAME",
                         help="a material as the sweep named it (built-in name or path)")
    filters.add_argument("--theta", action="append", default=[], type=float, metavar="DEG",
                         help="a view angle θ in degrees")
    filters.add_argument("--scale", action="append", default=[], type=float, metavar="S",
                         help="a relief depth s")
    filters.add_argument("--reference-plane", action="append", default=[], dest="reference",
                         metavar="PLANE", help="bottom, top or middle")
    filters.add_argument("--where", action="append", default=[], metavar="COLUMN=VALUE",
                         help="any column equal to a value")
    parser.add_argument("--columns", metavar="A,B,...",
                        help="comma-separated columns to export (default: all)")
    parser.set_defaults(func=run)


def _convert(value: str):
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def run(args: argparse.Namespace) -> int:
    from .._atomic import write_text
    from ..evaluate.store import ResultStore

    filters: dict[str, list] = {}
    for column, values in (("method", args.method), ("material", args.material),
                           ("theta", args.theta), ("scale", args.scale),
                           ("reference", args.reference)):
        if values:
            filters[column] = list(values)
    for item in args.where:
        column, sep, value = item.partition("=")
        if not sep or not column:
            raise CLIError(f"--where needs COLUMN=VALUE, got {item!r}")
        filters.setdefault(column, []).append(_convert(value))
    columns = [c.strip() for c in args.columns.split(",")] if args.columns else None
    with ResultStore(args.database, readonly=True) as store:
        rows = store.rows(filters, columns)
    if args.format == "json":
        text = json.dumps(rows, indent=2) + "\n"
    else:
        buffer = io.StringIO()
        from ..evaluate.store import COLUMNS

        writer = csv.DictWriter(buffer, fieldnames=columns or list(COLUMNS),
                                lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        text = buffer.getvalue()
    if args.output:
        from pathlib import Path

        out = Path(args.output)
        if out.exists() and not args.force:
            raise CLIError(f"{out} exists (use --force to overwrite)")
        if not out.parent.is_dir():
            raise CLIError(f"folder {out.parent} does not exist")
        write_text(out, text)
        print(f"{len(rows)} rows → {out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
