"""GL frame time per method, and its ratio to a fetch-only shader making the same fetches.

For every method with a shader: the scene pass (the method's trace, Blinn shading, gl_FragDepth,
the AOV targets) is timed at the given resolution, then the same pass with the method replaced
by ``shaders/bench/fetch_only.glsl``, which makes at every pixel exactly the fetches the method
made there (read from the method's own fetch AOV) and nothing else. The ratio is the cost of
the method's arithmetic and control flow over its memory traffic (target ≤ 1.3).

    .venv/bin/python benchmarks/bench_gl.py                  # 1920x1080
    .venv/bin/python benchmarks/bench_gl.py --size 480x270   # a quick run
    .venv/bin/python benchmarks/bench_gl.py --size 960x540 --view 70 --versus pom \
        --method iterative_robust                             # DESIGN §4's frame-time target

``--versus M`` also times method M's scene pass at its defaults on the same frame, interleaved
with each method's own in ``--rounds`` rounds (A, B, A, B, …), and prints the median over the
rounds of the ratio of the two frame times, with its quartiles: DESIGN §4 asks ≤ 1.2 of
``pom``'s for ``iterative_robust``. A round's two draws follow each other, so a change of the
machine's load weighs on both; the ratio of the best draws of a few rounds moved by more than
the differences it was meant to show. ``--control`` adds a second pass of M itself to every
round: its ratio to M is what the machine's noise alone reads (1.0 ideally).
"""

from __future__ import annotations

import argparse
import json
import time
from contextlib import ExitStack

import numpy as np
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from reliefkit import methods as registry
from reliefkit._atomic import write_text
from reliefkit.materials.builtin import builtin
from reliefkit.render import gl_context
from reliefkit.render.gl import shader_methods
from reliefkit.render.gl_render import ScenePass
from reliefkit.scene import generate_rays, make_scene

FETCH_ONLY_GLUE = "#define RK_TRACE(ray) rk_fetch_only(ray)\n"


def time_passes(passes: list[ScenePass], repeat: int, clock) -> list[float]:
    """Best time of ``repeat`` finished draws of each pass, the passes interleaved (A, B, A, B,
    ...) after one warm-up draw each, so that a change of the machine's load during the run
    weighs on both alike. ``clock`` is ``time.perf_counter`` (wall) or ``time.process_time``
    (CPU seconds of all the process's threads: on llvmpipe, which rasterises in this process,
    the work a frame costs whatever else the machine runs)."""
    ctx = passes[0].ctx
    for scene_pass in passes:
        scene_pass.draw()
        ctx.finish()
    best = [np.inf] * len(passes)
    for _ in range(repeat):
        for index, scene_pass in enumerate(passes):
            start = clock()
            scene_pass.draw()
            ctx.finish()
            best[index] = min(best[index], clock() - start)
    return best


def ratio_rounds(passes: list[ScenePass], rounds: int, clock) -> np.ndarray:
    """Frame times of each pass in ``rounds`` rounds (one draw each, the passes in turn), as
    an array of shape (rounds, passes)."""
    return np.array([time_passes(passes, 1, clock) for _ in range(rounds)])


def bench(size: tuple[int, int], names: list[str], *, material: str, texture_size: int,
          view: float, repeat: int, clock=time.perf_counter,
          versus: str | None = None, rounds: int = 15, control: bool = False) -> list[dict]:
    width, height = size
    scene = make_scene(view, 30, width=width, height=height)
    rays = generate_rays(scene)
    mat = builtin(material, size=texture_size)
    rows = []
    with Progress(transient=True) as progress:
        task = progress.add_task("benchmarking", total=len(names))
        for name in names:
            progress.update(task, description=f"benchmarking {name}")
            resolved = registry.get(name).resolve({})
            options = {"scale": mat.default_scale, "reference": "bottom", "rays": rays}
            with ScenePass(scene, mat, name, resolved, **options) as method_pass:
                method_pass.draw()
                frame = method_pass.read()
                covered = frame.extra[..., 3] > 0.5
                fetches = frame.hit[..., 1]
                budget = np.ascontiguousarray(fetches[::-1, :, None])  # GL rows bottom-up
                with ScenePass(scene, mat, name, resolved, shader="bench/fetch_only",
                               trace_glue=FETCH_ONLY_GLUE,
                               extra_textures={"rk_fetch_budget": budget},
                               **options) as baseline:
                    seconds, base_seconds = time_passes([method_pass, baseline], repeat,
                                                               clock)
                    base_frame = baseline.read()
                versus_row = {}
                if versus is not None:
                    other = registry.get(versus).resolve({})
                    with ExitStack() as stack:
                        peers = [stack.enter_context(ScenePass(scene, mat, versus, other,
                                                               **options))
                                 for _ in range(2 if control else 1)]
                        times = ratio_rounds([method_pass, *peers], rounds, clock)
                    ratios = times[:, 0] / times[:, 1]
                    versus_row = {
                        "versus": versus, "versus_ms": 1000 * float(np.median(times[:, 1])),
                        "ms_again": 1000 * float(np.median(times[:, 0])), "rounds": rounds,
                        "versus_ratio": float(np.median(ratios)),
                        "versus_quartiles": [float(q) for q in np.percentile(ratios, [25, 75])]}
                    if control:
                        versus_row["control_ratio"] = float(np.median(times[:, 2] / times[:, 1]))
            same = np.array_equal(base_frame.hit[..., 1][covered], fetches[covered])
            rows.append({
                "method": name, "ms": 1000 * seconds, "fetch_only_ms": 1000 * base_seconds,
                "ratio": seconds / base_seconds,
                "mean_fetches": float(fetches[covered].mean()) if covered.any() else 0.0,
                "baseline_fetches_match": bool(same),
                **versus_row,
            })
            progress.advance(task)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="1920x1080", help="WxH (default 1920x1080)")
    parser.add_argument("--method", action="append", help="only these methods (repeatable)")
    parser.add_argument("--material", default="bricks")
    parser.add_argument("--texture-size", type=int, default=512)
    parser.add_argument("--view", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=3, help="timed draws per pass (best)")
    parser.add_argument("--clock", choices=("auto", "wall", "cpu"), default="auto",
                        help="wall time, or CPU time of the process (auto: cpu on a software "
                        "renderer, whose threads are this process's, wall otherwise)")
    parser.add_argument("--versus", help="also time this method's pass on the same frame, "
                        "interleaved, and print the median ratio of frame times")
    parser.add_argument("--rounds", type=int, default=15,
                        help="interleaved rounds against --versus (default 15)")
    parser.add_argument("--control", action="store_true",
                        help="with --versus: also time a second pass of that method, whose "
                        "ratio to it is the machine's noise")
    parser.add_argument("--json", help="also write the rows as JSON here")
    args = parser.parse_args(argv)
    try:
        width, height = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        parser.error(f"--size must be WxH, got {args.size!r}")
    if width < 1 or height < 1:
        parser.error(f"--size must be positive, got {args.size!r}")
    if args.rounds < 1 or args.repeat < 1:
        parser.error("--rounds and --repeat must be at least 1")
    if args.control and args.versus is None:
        parser.error("--control needs --versus")
    names = args.method or shader_methods()
    renderer = gl_context.renderer_name()
    clock_name = args.clock
    if clock_name == "auto":
        software = any(word in renderer.lower() for word in ("llvmpipe", "softpipe", "swrast"))
        clock_name = "cpu" if software else "wall"
    clock = time.process_time if clock_name == "cpu" else time.perf_counter
    rows = bench((width, height), names, material=args.material,
                 texture_size=args.texture_size, view=args.view, repeat=args.repeat,
                 clock=clock, versus=args.versus, rounds=args.rounds,
                 control=args.control)
    table = Table(title=f"GL frame time ({clock_name} clock), {width}x{height}, "
                        f"{args.material} {args.texture_size}², θ = {args.view:g}°, {renderer}")
    for column in ("method", "ms/frame", "fetch-only ms", "ratio", "mean fetches",
                   "same fetches"):
        table.add_column(column, justify="left" if column == "method" else "right")
    for row in rows:
        table.add_row(row["method"], f"{row['ms']:.1f}", f"{row['fetch_only_ms']:.1f}",
                      f"{row['ratio']:.2f}", f"{row['mean_fetches']:.2f}",
                      "yes" if row["baseline_fetches_match"] else "NO")
    Console(width=120).print(table)
    for row in rows:
        if "versus" in row:
            low, high = row["versus_quartiles"]
            line = (f"{row['method']}: {row['ms_again']:.1f} ms/frame vs {row['versus']} "
                    f"{row['versus_ms']:.1f} ms/frame in the same run (medians of "
                    f"{row['rounds']} rounds): ratio {row['versus_ratio']:.2f} "
                    f"(quartiles {low:.2f}–{high:.2f})")
            if "control_ratio" in row:
                line += f"; {row['versus']} against itself: {row['control_ratio']:.2f}"
            print(line)
    if args.json:
        write_text(args.json, json.dumps({"renderer": renderer, "clock": clock_name,
                                          "size": [width, height], "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
