"""Simulated raters against a running ``reliefkit survey serve``: latency, and a restart.

Each rater is a browser of its own (its own cookie jar and up to six keep-alive connections): it
loads the page, its script and style sheet and ``/api/study``, then for every set fetches the
set's images at once, looks at them for a while (``think``) and posts a ranking, and at the end
reads ``/api/study`` again. By default all raters start at the same instant and never pause:
harsher than people are, who open a link within seconds of each other and take many seconds
per set.

A request that fails without an answer (the server was killed under it, or is restarting) is
sent again 0.2 s later, as a browser retries or a participant presses Submit again; a ranking
sent again is answered 409 when the first one had been stored (the page moves on either way).
Run as a script for the figures::

    python tests/survey/survey_load.py --raters 40 --arrive 1 --think 0.05 0.25
    python tests/survey/survey_load.py --raters 40          # all at once, no pauses
"""

from __future__ import annotations

import argparse
import asyncio
import json
import random
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path

import aiohttp
import numpy as np


@dataclass
class LoadRun:
    """What the raters saw."""

    #: seconds from sending to the whole answer, per answered request
    latencies: list[float] = field(default_factory=list)
    #: the same, by kind of request: page, image, study, ranking
    by_kind: dict[str, list[float]] = field(default_factory=dict)
    statuses: Counter = field(default_factory=Counter)
    #: (participant, set) → (the status of the ranking's answer, 201 or 409; how many of its
    #: tries before it failed without an answer)
    answers: dict[tuple[str, str], tuple[int, int]] = field(default_factory=dict)
    #: requests sent again after a failure without an answer
    retries: int = 0
    #: failures without an answer of requests sent after the restart had finished
    failures_after_restart: int = 0
    #: rankings answered when the restart began (None: no restart)
    restarted_after: int | None = None
    wall: float = 0.0

    def percentile(self, q: float) -> float:
        return float(np.percentile(self.latencies, q)) if self.latencies else float("nan")

    def summary(self) -> str:
        ms = [1e3 * self.percentile(q) for q in (50, 95, 99, 100)]
        return (f"{len(self.latencies)} requests in {self.wall:.2f} s: p50 {ms[0]:.1f} ms, "
                f"p95 {ms[1]:.1f} ms, p99 {ms[2]:.1f} ms, max {ms[3]:.1f} ms; statuses "
                f"{dict(sorted(self.statuses.items()))}; {self.retries} retried, "
                f"{self.failures_after_restart} failed after the restart")

    def by_kind_summary(self) -> str:
        return "; ".join(f"{kind} p50 {1e3 * np.percentile(values, 50):.1f} / p95 "
                         f"{1e3 * np.percentile(values, 95):.1f} ms"
                         for kind, values in sorted(self.by_kind.items()))


def _kind(method: str, path: str) -> str:
    if method == "POST":
        return "ranking"
    return "image" if path.startswith("/img/") else "study" if path == "/api/study" else "page"


class _Rater:
    def __init__(self, base: str, run: LoadRun, clock: dict[str, float],
                 think: tuple[float, float]):
        self.base = base.rstrip("/")
        self.think = think
        self.run = run
        self.clock = clock

    async def request(self, session: aiohttp.ClientSession, method: str, path: str,
                      **kwargs) -> tuple[int, bytes, int]:
        failed = 0
        while True:
            sent = time.perf_counter()
            try:
                async with session.request(method, self.base + path, **kwargs) as response:
                    body = await response.read()
                    elapsed = time.perf_counter() - sent
                    self.run.latencies.append(elapsed)
                    self.run.by_kind.setdefault(_kind(method, path), []).append(elapsed)
                    self.run.statuses[response.status] += 1
                    return response.status, body, failed
            except (TimeoutError, aiohttp.ClientConnectionError):
                if sent > self.clock.get("restarted", float("inf")):
                    self.run.failures_after_restart += 1
                self.run.retries += 1
                failed += 1
                await asyncio.sleep(0.2)

    async def __call__(self, posted: Callable[[], Awaitable[None]], arrive: float) -> None:
        await asyncio.sleep(random.uniform(0.0, arrive))
        connector = aiohttp.TCPConnector(limit=6)
        # unsafe: keep cookies set by an IP address (127.0.0.1), as a browser does
        jar = aiohttp.CookieJar(unsafe=True)
        timeout = aiohttp.ClientTimeout(total=30)
        async with aiohttp.ClientSession(connector=connector, cookie_jar=jar,
                                         timeout=timeout) as session:
            for path in ("/", "/app.js", "/style.css"):
                await self.request(session, "GET", path)
            status, body, _ = await self.request(session, "GET", "/api/study")
            assert status == 200, body
            state = json.loads(body)
            for study_set in state["sets"]:
                await asyncio.gather(*(self.request(session, "GET", image["url"])
                                       for image in study_set["images"]))
                await asyncio.sleep(random.uniform(*self.think))
                ranks = {image["id"]: k + 1 for k, image in enumerate(
                    random.sample(study_set["images"], len(study_set["images"])))}
                status, body, failed = await self.request(
                    session, "POST", "/api/responses", json={"set": study_set["id"],
                                                             "ranks": ranks})
                assert status in (201, 409), (status, body)
                self.run.answers[(state["participant"], study_set["id"])] = (status, failed)
                await posted()
            status, body, _ = await self.request(session, "GET", "/api/study")
            assert status == 200 and all(s["done"] for s in json.loads(body)["sets"]), body


async def simulate(base: str, raters: int, *, arrive: float = 0.0,
                   think: tuple[float, float] = (0.0, 0.0),
                   restart: Callable[[], Awaitable[None]] | None = None,
                   restart_after: int = 0) -> LoadRun:
    """Run ``raters`` simulated raters against ``base``.

    Parameters
    ----------
    arrive : float
        Raters open the page at random times in the first ``arrive`` seconds (0: all at once).
    think : (low, high)
        Each rater looks at a set's images for a random time in [low, high] seconds before it
        posts its ranking (people take many seconds; 0 is the harshest case).
    restart : async callable, optional
        Awaited once when ``restart_after`` rankings have been answered, while the raters carry
        on (it kills and restarts the server).
    """
    run, clock = LoadRun(), {}
    restarting: list[asyncio.Task] = []

    async def posted() -> None:
        if restart is not None and not restarting and len(run.answers) >= restart_after:

            run.restarted_after = len(run.answers)

            async def restart_and_note() -> None:
                await restart()
                clock["restarted"] = time.perf_counter()

            restarting.append(asyncio.create_task(restart_and_note()))

    started = time.perf_counter()
    await asyncio.gather(*(_Rater(base, run, clock, think)(posted, arrive) for _ in range(raters)))
    for task in restarting:
        await task
    run.wall = time.perf_counter() - started
    return run


class ServeProcess:
    """``reliefkit survey serve STUDY`` in a process of its own, on a fixed port once known."""

    def __init__(self, study: Path, port: int = 0):
        self.study, self.port = study, port
        self.process: subprocess.Popen | None = None

    def start(self) -> str:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "reliefkit", "survey", "serve", str(self.study),
             "--port", str(self.port)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        if "serving" not in line:
            raise RuntimeError(f"the server did not start: {line}{self.process.stderr.read()}")
        url = line.split(" at ")[1].split()[0]
        self.port = int(url.rsplit(":", 1)[1].strip("/"))
        return url

    def kill(self) -> None:
        """``kill -9``: no chance to finish anything."""
        assert self.process is not None
        self.process.kill()
        self.process.wait()
        self._close_pipes()

    def stop(self) -> int:
        assert self.process is not None
        if self.process.poll() is None:
            self.process.terminate()
        code = self.process.wait(timeout=60)
        self._close_pipes()
        return code

    def _close_pipes(self) -> None:
        assert self.process is not None
        for pipe in (self.process.stdout, self.process.stderr):
            if pipe is not None:
                pipe.close()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--raters", type=int, default=40)
    parser.add_argument("--sets", type=int, default=4)
    parser.add_argument("--repeat", type=int, default=3, help="runs, each on a fresh study")
    parser.add_argument("--arrive", type=float, default=0.0, metavar="SECONDS",
                        help="raters open the page within this many seconds (default: 0, all "
                        "at once)")
    parser.add_argument("--think", type=float, nargs=2, default=(0.0, 0.0), metavar=("LOW", "HIGH"),
                        help="seconds a rater looks at a set before ranking it (default: 0 0)")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).parent))
    from survey_fixtures import make_study

    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as folder:
            study = make_study(Path(folder) / "study", sets=args.sets, size=64)
            server = ServeProcess(study.path)
            url = server.start()
            try:
                run = asyncio.run(simulate(url, args.raters, arrive=args.arrive,
                                           think=tuple(args.think)))
            finally:
                server.stop()
            print(f"{args.raters} raters × {args.sets} sets, arriving within {args.arrive:g} s, "
                  f"thinking {args.think[0]:g}–{args.think[1]:g} s: {run.summary()}")
            print(f"  by kind: {run.by_kind_summary()}")


if __name__ == "__main__":
    main()
