"""``reliefkit survey``: Kendall's W of rankings, and the blind ranking survey (create, serve)."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from rich.console import Console

from . import CLIError


def add_parser(sub) -> None:
    parser = sub.add_parser(
        "survey",
        help="the realism study: Kendall's W, and a blind ranking survey in the browser",
        description="Run the paper's realism study again: render image sets, rank them blind in "
        "a local web page, and measure the raters' agreement with Kendall's W.",
        epilog="example: reliefkit survey create --methods iterative parallax pom "
        "--materials bricks --views 60/0 75/45 -o study && reliefkit survey serve study",
    )
    commands = parser.add_subparsers(dest="survey_command", required=True,
                                     metavar="SURVEY_COMMAND", parser_class=type(parser))

    stats = commands.add_parser(
        "stats",
        help="Kendall's W (tie-corrected), chi-square test, mean ranks of a CSV or a study",
        description="Kendall's coefficient of concordance W with the correction for ties, the "
        "chi-square statistic m·(n−1)·W on n−1 degrees of freedom and its p-value, each item's "
        "mean rank and rank sum, and the item order. FILE_OR_STUDY is a CSV (a header row "
        "naming the items, one row of ranks per rater, 1 = best, ties as mid-ranks such as "
        "1,2.5,2.5,4; an optional first column 'rater') or a study directory.",
        epilog="example: reliefkit survey stats rankings.csv --json",
    )
    stats.add_argument("source", metavar="FILE_OR_STUDY", type=Path)
    stats.add_argument("--json", action="store_true", help="print JSON instead of a table")
    stats.set_defaults(func=run_stats)

    create = commands.add_parser(
        "create",
        help="render the image sets of a new study (methods × materials × views)",
        description="Render one set per material and view, each showing the same scene once "
        "per method, and write a new study directory (study.json + images), all at once.",
        epilog="example: reliefkit survey create --methods iterative parallax pom "
        "--materials bricks my_height.png --views 60/0 75/45 -o study",
    )
    create.add_argument("--methods", nargs="+", required=True, metavar="METHOD",
                        help="the methods to compare (at least 2; comma- or space-separated)")
    create.add_argument("--materials", nargs="+", required=True, metavar="MATERIAL",
                        help="built-in materials (reliefkit materials) or your own height maps "
                        "(image or .npy files, or folders of maps), one set per material and "
                        "view")
    create.add_argument("--views", nargs="+", default=["60/0"], metavar="THETA/PHI",
                        help="view directions, polar/azimuth angles in degrees "
                        "(default: 60/0)")
    create.add_argument("-o", "--output", required=True, type=Path, metavar="STUDY",
                        help="the new study directory (must not exist)")
    create.add_argument("--size", type=int, default=256,
                        help="image width and height in pixels (default: 256)")
    create.add_argument("--title", default=None, help="the page title")
    create.set_defaults(func=run_create)

    serve = commands.add_parser(
        "serve",
        help="serve a study's blind ranking page, on this machine or a lab network",
        description="Serve the study's ranking page and store each submitted ranking in "
        "STUDY/responses.sqlite as it arrives. Bound to 127.0.0.1 unless --host says otherwise; "
        "on any other address every request must carry the study's access token, which the "
        "printed link includes (give participants that link).",
        epilog="examples: reliefkit survey serve study --port 8000; "
        "reliefkit survey serve study --host 0.0.0.0 --port 8000 (a lab network)",
    )
    serve.add_argument("study", metavar="STUDY", type=Path)
    serve.add_argument("--host", default="127.0.0.1",
                       help="address to bind (default: 127.0.0.1, this machine only; "
                       "0.0.0.0: every network interface)")
    serve.add_argument("--port", type=int, default=0,
                       help="port (default: 0, a free one; the URL is printed)")
    serve.add_argument("--token", default=None,
                       help="the access token the link carries, 8-128 characters of "
                       "A-Z a-z 0-9 _ - (default: none on 127.0.0.1; on another address one "
                       "kept with the study's responses, the same at every restart)")
    serve.add_argument("--verbose", action="store_true", help="log every request on stderr")
    serve.set_defaults(func=run_serve)


def _names(values: list[str]) -> list[str]:
    return [name for value in values for name in value.split(",") if name]


def run_stats(args: argparse.Namespace) -> int:
    from ..survey import read_rankings_csv, study_results
    from ..survey.stats import kendall_w, summary, to_table

    source: Path = args.source
    if not source.exists():
        raise CLIError(f"{source}: no such file or study directory")
    if source.is_dir():
        results = study_results(source)
        if args.json:
            print(json.dumps(results.to_dict(), indent=2))
            return 0
        console = Console()
        console.print(to_table(results.overall, title=(
            f"{results.study.title or source.name}: {results.overall.raters} rankings from "
            f"{results.participants} participant(s)")))
        console.print(summary(results.overall), highlight=False)
        for set_id, result in results.per_set.items():
            scene = ", ".join(f"{k}={v}" for k, v in results.study.set(set_id).meta.items())
            if result is None:
                console.print(f"{set_id} ({scene}): fewer than 2 rankings")
            else:
                console.print(f"{set_id} ({scene}): W = {result.w:.4f}, p = "
                              f"{result.p_value:.4g}, m = {result.raters}, order: "
                              f"{' > '.join(result.order)}")
        return 0
    items, ranks = read_rankings_csv(source)
    result = kendall_w(ranks, items)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        console = Console()
        console.print(to_table(result, title=f"Kendall's W: {source.name}"))
        console.print(summary(result), highlight=False)
    return 0


def run_create(args: argparse.Namespace) -> int:
    from ..survey.create import create_study, parse_view

    views = [parse_view(view) for view in _names(args.views)]
    study = create_study(args.output, methods=_names(args.methods),
                         materials=_names(args.materials), views=views, size=args.size,
                         title=args.title)
    print(f"wrote {study.path}: {len(study.sets)} sets of {len(study.items)} images; "
          f"serve it with: reliefkit survey serve {args.output}")
    return 0


def run_serve(args: argparse.Namespace) -> int:
    from ..survey.server import SurveyServer

    if not 0 <= args.port <= 65535:
        raise CLIError(f"--port must be in 0 … 65535, got {args.port}")
    server = SurveyServer(args.study, host=args.host, port=args.port, token=args.token,
                          verbose=args.verbose)
    # a service manager's SIGTERM stops as gently as Ctrl-C: answers in flight are finished
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        server.start()  # listening before the link is printed: a client may use it at once
        print(f"serving {server.study.path} at {server.url} ({server.store.count()} responses "
              "stored so far); Ctrl-C stops", flush=True)
        server.serve_forever()
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        server.stop()
        signal.signal(signal.SIGTERM, previous)
    return 0


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt
