"""Instructions a GL frame costs on llvmpipe, counted by valgrind: per-frame cost without noise.

``bench_gl.py`` times frames, and on a shared machine its medians move by several per cent
between runs. On a software rasterizer the frame is code the CPU runs, so its cost can also be
counted: each pass is drawn in a child process under valgrind's callgrind (``LP_NUM_THREADS=0``:
llvmpipe rasterises in the drawing thread), with instrumentation switched on by
``callgrind_control`` for ``--frames`` draws only, after a first draw that compiles the shader.
The count repeats to within about 0.5 % and reads what the shader runs, whatever the machine's
load; it weighs a texture read like any other instruction, so it complements the timed ratio,
not replaces it (DESIGN §4's target is the frame time).

Rows: each method's scene pass at its defaults, and the same pass with the trace replaced by
one that makes no fetch (``no trace``): a row's "trace" column is its count over that pass's,
the part of the frame the method's trace costs.

    .venv/bin/python benchmarks/bench_gl_instructions.py --size 960x540 --view 70 \
        --method iterative_robust --method pom   # bricks: a minute or so a pass, one a core

Needs ``valgrind`` (which has ``callgrind_control``) and Mesa's llvmpipe.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

NO_TRACE = "no trace"


def child(spec: dict) -> int:
    """Draw one pass under valgrind: a compiling draw, "ready", the counted draws, "done".

    Each word waits for a line on stdin before going on, so the count, switched on after "ready"
    and off after "done", holds the draws and nothing the child does after them.
    """
    import numpy as np

    from bench_gl import FETCH_ONLY_GLUE  # the timed benchmark's baseline, beside this file
    from reliefkit import methods as registry
    from reliefkit.materials.builtin import builtin
    from reliefkit.render.gl_render import ScenePass
    from reliefkit.scene import generate_rays, make_scene

    width, height = spec["size"]
    scene = make_scene(spec["view"], 30, width=width, height=height)
    rays = generate_rays(scene)
    mat = builtin(spec["material"], size=spec["texture_size"])
    options = {"scale": mat.default_scale, "reference": "bottom", "rays": rays}
    if spec["pass"] == NO_TRACE:
        zero = np.zeros((height, width, 1), np.float32)
        scene_pass = ScenePass(scene, mat, "pom", registry.get("pom").resolve({}),
                               shader="bench/fetch_only", trace_glue=FETCH_ONLY_GLUE,
                               extra_textures={"rk_fetch_budget": zero}, **options)
    else:
        name = spec["pass"]
        scene_pass = ScenePass(scene, mat, name, registry.get(name).resolve({}), **options)
    with scene_pass:
        scene_pass.draw()
        scene_pass.ctx.finish()
        print("ready", flush=True)
        sys.stdin.readline()
        for _ in range(spec["frames"]):
            scene_pass.draw()
            scene_pass.ctx.finish()
        print("done", flush=True)
        sys.stdin.readline()  # idle until the count is off: what follows is not the frame's
        frame = scene_pass.read()
        covered = frame.extra[..., 3] > 0.5
        fetches = frame.hit[..., 1][covered]
        print(json.dumps({"mean_fetches": float(fetches.mean()) if fetches.size else 0.0}),
              flush=True)
        sys.stdin.readline()
    return 0


def count(spec: dict) -> dict:
    """Instructions per frame of one pass (a child under callgrind) and its mean fetches."""
    env = dict(os.environ, LP_NUM_THREADS="0")
    command = ["valgrind", "--tool=callgrind", "--instr-atstart=no",
               "--callgrind-out-file=/dev/null", sys.executable, os.path.abspath(__file__),
               "--child", json.dumps(spec)]
    proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)

    def expect(word: str) -> str:
        # the next line that is ``word`` (any line where ``word`` is empty); what a library
        # prints before it is passed over
        while line := proc.stdout.readline():
            if not word or line.strip() == word:
                return line
        proc.kill()
        _, err = proc.communicate()
        tail = err.strip().splitlines()[-1] if err.strip() else "no output"
        raise RuntimeError(f"the pass {spec['pass']!r} stopped before {word or 'its fetches'!r}:"
                           f" {tail}")

    def control(switch: str) -> None:
        # vgdb, which callgrind_control talks through, now and then misses a first try
        for attempt in range(5):
            done = subprocess.run(["callgrind_control", "-i", switch, str(proc.pid)],
                                  capture_output=True, text=True)
            if done.returncode == 0 and "OK" in done.stdout:
                return
            time.sleep(0.2 * (attempt + 1))
        proc.kill()
        message = (done.stderr or done.stdout).strip().splitlines()
        raise RuntimeError(f"callgrind_control could not switch instrumentation {switch} for "
                           f"the pass {spec['pass']!r}: {message[-1] if message else 'no reply'}")

    try:
        expect("ready")
        control("on")
        proc.stdin.write("go\n")
        proc.stdin.flush()
        expect("done")
        control("off")
        proc.stdin.write("go\n")  # on to the fetches
        proc.stdin.flush()
        stats = json.loads(expect(""))
        proc.stdin.write("go\n")  # and to the end
        proc.stdin.flush()
        _, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    found = re.findall(r"Collected : (\d+)", err)
    if proc.returncode != 0 or not found:
        raise RuntimeError(f"valgrind failed on the pass {spec['pass']!r} "
                           f"(exit {proc.returncode})")
    return {"pass": spec["pass"], "instructions": int(found[-1]) / spec["frames"], **stats}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--size", default="960x540", help="WxH (default 960x540)")
    parser.add_argument("--method", action="append",
                        help="methods to count (repeatable; default iterative_robust and pom)")
    parser.add_argument("--versus", default="pom",
                        help="the method the ratios are taken to (default pom)")
    parser.add_argument("--material", default="bricks")
    parser.add_argument("--texture-size", type=int, default=512)
    parser.add_argument("--view", type=float, default=70.0)
    parser.add_argument("--frames", type=int, default=2, help="counted draws a pass (default 2)")
    parser.add_argument("--json", help="also write the rows as JSON here")
    args = parser.parse_args(argv)
    if args.child:
        return child(json.loads(args.child))

    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from reliefkit._atomic import write_text
    from reliefkit.materials.builtin import is_builtin
    from reliefkit.render import gl_context
    from reliefkit.render.gl import shader_methods

    try:
        width, height = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        parser.error(f"--size must be WxH, got {args.size!r}")
    if width < 1 or height < 1 or args.frames < 1 or args.texture_size < 2:
        parser.error("--size, --frames and --texture-size must be positive")
    if args.json and not os.path.isdir(os.path.dirname(os.path.abspath(args.json))):
        parser.error(f"--json: no directory for {args.json!r}")
    methods = args.method or ["iterative_robust", args.versus]
    known = shader_methods()
    for name in [*methods, args.versus]:
        if name not in known:
            parser.error(f"no shader for the method {name!r} (valid: {', '.join(known)})")
    if not is_builtin(args.material):
        parser.error(f"unknown material {args.material!r}")
    for tool in ("valgrind", "callgrind_control"):
        if shutil.which(tool) is None:
            parser.error(f"{tool} is not installed (apt-get install valgrind)")
    renderer = gl_context.renderer_name()
    if "llvmpipe" not in renderer.lower():
        parser.error(f"instructions are counted on llvmpipe; the GL renderer is {renderer!r}")
    passes = list(dict.fromkeys([*methods, args.versus, NO_TRACE]))
    specs = [{"pass": name, "size": [width, height], "view": args.view,
              "material": args.material, "texture_size": args.texture_size,
              "frames": args.frames} for name in passes]
    # one child a core: the counts do not depend on what runs beside them
    with Progress(transient=True) as progress, \
            ThreadPoolExecutor(max_workers=min(len(specs), os.cpu_count() or 1)) as pool:
        task = progress.add_task(f"counting {len(specs)} passes under valgrind",
                                 total=len(specs))
        futures = [pool.submit(count, spec) for spec in specs]
        for future in futures:
            future.add_done_callback(lambda _: progress.advance(task))
        try:
            rows = [future.result() for future in futures]
        except RuntimeError as error:
            print(f"bench_gl_instructions: {error}", file=sys.stderr)
            return 2
    by_name = {row["pass"]: row for row in rows}
    base = by_name[NO_TRACE]["instructions"]
    versus = by_name[args.versus]["instructions"]
    trace_versus = versus - base
    for row in rows:
        row["trace_instructions"] = row["instructions"] - base
        row["ratio"] = row["instructions"] / versus
        row["trace_ratio"] = row["trace_instructions"] / trace_versus if trace_versus > 0 else None
    table = Table(title=f"GL frame, instructions (valgrind), {width}x{height}, {args.material} "
                        f"{args.texture_size}², θ = {args.view:g}°, {renderer}")
    for column in ("pass", "M instr/frame", "trace M", f"ratio to {args.versus}",
                   "trace ratio", "mean fetches"):
        table.add_column(column, justify="left" if column == "pass" else "right")
    for row in rows:
        trace_ratio = "" if row["trace_ratio"] is None else f"{row['trace_ratio']:.2f}"
        table.add_row(row["pass"], f"{row['instructions'] / 1e6:.1f}",
                      f"{row['trace_instructions'] / 1e6:.1f}", f"{row['ratio']:.3f}",
                      trace_ratio, f"{row['mean_fetches']:.2f}")
    Console(width=120).print(table)
    if args.json:
        write_text(args.json, json.dumps({"renderer": renderer, "size": [width, height],
                                          "view": args.view, "material": args.material,
                                          "frames": args.frames, "rows": rows},
                                         indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
