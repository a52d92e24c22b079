"""``reliefkit report``: a self-contained HTML report of a results database."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "report", help="write an offline HTML report of a results database",
        description="Write one self-contained HTML page (images embedded) with the tables, "
        "Pareto fronts, error vs angle, failure maps, convergence histograms, rendered "
        "comparisons, the settings and the software versions of a sweep.",
        epilog="example: reliefkit report results.db -o report/",
    )
    parser.add_argument("database", metavar="DB",
                        help="the results database (SQLite) written by `reliefkit sweep -o DB`")
    parser.add_argument("-o", "--output", required=True, metavar="FOLDER",
                        help="folder for index.html (created when its parent exists)")
    parser.add_argument("--force", action="store_true", help="replace an existing report")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..evaluate.report import write_report

    page = write_report(args.database, args.output, force=args.force)
    print(f"report → {page}")
    return 0
