"""The survey's web server: the ranking page, the study's images and a small JSON API.

Built on aiohttp: HTTP/1.1 with keep-alive, a listen backlog of :data:`BACKLOG`, request
bodies capped at :data:`MAX_BODY`, header lines at 8 KiB. What it serves is an allow-list fixed
at start: the three page files (package data) and the study's images under ``/img/<id>.png``.
No URL is ever turned into a file-system path, so nothing outside the study can be read.
The database is used from a small pool of worker threads, so the event loop never waits on a
disk write.

API
---
``GET /api/study``
    The participant's view of the study: title, question, and the sets in this participant's
    order, each with its images in this participant's order (ids and URLs only: no method
    names) and whether it is answered. Issues a signed participant id in a cookie when the
    request has none, so that a reload resumes where the participant stopped; nothing is
    written until the participant's first answer.
``POST /api/responses``
    ``{"set": SET_ID, "ranks": {IMAGE_ID: RANK, …}}``: the ranks of every image of the set, a
    permutation of 1 … n (1 = most realistic). 201 when stored; 403 no participant or a foreign
    origin (checked before the body is read), 411/413/415 for a missing length, an oversized
    body or a non-JSON type, 408 for a body that comes too slowly, 400 malformed (nested deeper
    than :data:`~reliefkit.survey.guard.MAX_DEPTH` levels included) or not a ranking of that
    set, 409 already answered. Nothing is stored unless it is 201.

Served to a network (any address but loopback), every request must carry the study's access
token: ``?token=`` in the URL the server prints, then a cookie the first such request sets.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import functools
import hashlib
import logging
import os
import random
import re
import socket
import sys
import threading
from collections.abc import Awaitable, Callable
from http import HTTPStatus
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar
from urllib.parse import quote

from aiohttp import web

from .guard import (
    ParticipantIds,
    decode_json,
    is_loopback_host,
    same_server,
    token_from_secret,
    token_matches,
)
from .store import Answer, DuplicateResponse, ResponseStore
from .study import Study, load_study

__all__ = ["BACKLOG", "MAX_BODY", "SurveyServer"]

#: the largest request body accepted (a ranking of a few dozen images fits many times over)
MAX_BODY = 16 * 1024
#: pending connections the kernel queues before the server accepts them (40 browsers opening
#: six connections each at once, after a restart, fit)
BACKLOG = 1024
#: seconds an idle keep-alive connection is kept open
KEEPALIVE = 30.0

_T = TypeVar("_T")
_TOKEN = re.compile(r"^[A-Za-z0-9_-]{8,128}$")

_WEB_FILES = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/app.js": ("app.js", "text/javascript; charset=utf-8"),
    "/style.css": ("style.css", "text/css; charset=utf-8"),
}

_SECURITY_HEADERS = {
    "Content-Security-Policy": ("default-src 'none'; script-src 'self'; style-src 'self'; "
                                "img-src 'self'; connect-src 'self'; base-uri 'none'; "
                                "form-action 'none'; frame-ancestors 'none'"),
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "X-Frame-Options": "DENY",
    "Cross-Origin-Resource-Policy": "same-origin",
}


class _HTTPError(Exception):
    def __init__(self, status: HTTPStatus, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


def _shuffled(seq: list, *key: str) -> list:
    # a participant's own stable order: a reload shows the same arrangement
    seed = int.from_bytes(hashlib.sha256(":".join(key).encode()).digest()[:8], "big")
    out = list(seq)
    random.Random(seed).shuffle(out)
    return out


def _json_error(status: int, message: str) -> web.Response:
    return web.json_response({"error": message}, status=status,
                             headers={"Cache-Control": "no-store"})


async def _security_headers(request: web.Request, response: web.StreamResponse) -> None:
    for name, value in _SECURITY_HEADERS.items():
        response.headers.setdefault(name, value)
    response.headers.setdefault("Cache-Control", "no-store")


class _GroupCommit:
    """Answers that arrive while a batch is being written go into the next batch together.

    A burst of rankings (a class submitting at once) then costs a few transactions, each one
    disk sync, instead of one each; every answer is still on disk before its 201.
    """

    def __init__(self, write: Callable[[list[Answer]], Awaitable[list[int | ValueError]]]):
        self._write = write
        self._pending: list[tuple[Answer, asyncio.Future]] = []
        self._flushing: asyncio.Task | None = None

    async def add(self, answer: Answer) -> int:
        future = asyncio.get_running_loop().create_future()
        self._pending.append((answer, future))
        if self._flushing is None:
            self._flushing = asyncio.ensure_future(self._flush())
        return await future

    async def _flush(self) -> None:
        try:
            while self._pending:
                batch, self._pending = self._pending, []
                try:
                    outcomes = await self._write([answer for answer, _ in batch])
                except Exception as error:  # the transaction failed: none of them is stored
                    outcomes = [error] * len(batch)
                for (_, future), outcome in zip(batch, outcomes, strict=True):
                    if future.done():  # its request was cancelled
                        continue
                    if isinstance(outcome, Exception):
                        future.set_exception(outcome)
                    else:
                        future.set_result(outcome)
        finally:
            self._flushing = None


class SurveyServer:
    """Serve one study's ranking page on ``host:port`` (port 0: a free one).

    The port is bound when the server is made; :meth:`start` serves in a background thread,
    :meth:`serve_forever` in the calling one.

    Parameters
    ----------
    study : path-like or Study
        The study directory (made by ``reliefkit survey create`` or :func:`write_study`).
    host : str
        The address to bind; the default keeps the survey on this machine. Any other address
        serves the network and requires the access token.
    port : int
        0 picks a free port; see :attr:`url`.
    token : str, optional
        The access token every request must carry (8–128 characters of ``A–Z a–z 0–9 _ -``).
        Default: none on a loopback address; on any other, one kept in the study's responses
        database, so the printed link stays valid across restarts.
    verbose : bool
        Log each request on stderr.
    request_timeout : float
        Seconds a client may take to send a request body before it is refused (408).
    backlog : int
        The listen backlog.

    Examples
    --------
    >>> server = SurveyServer("study")  # doctest: +SKIP
    >>> server.start(); print(server.url); server.stop()  # doctest: +SKIP
    """

    def __init__(self, study: str | os.PathLike[str] | Study, host: str = "127.0.0.1",
                 port: int = 0, *, token: str | None = None, verbose: bool = False,
                 request_timeout: float = 15.0, backlog: int = BACKLOG):
        self.study = study if isinstance(study, Study) else load_study(study)
        if token is not None and _TOKEN.fullmatch(token) is None:
            raise ValueError("an access token is 8 to 128 characters among A-Z a-z 0-9 _ -")
        self.request_timeout = float(request_timeout)
        self.verbose = verbose
        self.store = ResponseStore(self.study.responses_path, self.study.uid)
        self.cookie_name = f"rk_{self.study.uid}"
        self.access_cookie = f"rk_{self.study.uid}_access"
        self._ids = ParticipantIds(self.store.secret("participants"), self.study.uid)
        root = self.study.path
        self._images: dict[str, Path] = {}
        for image_id, path in self.study.image_files().items():
            resolved = path.resolve()
            if not resolved.is_relative_to(root):
                raise ValueError(f"{path} lies outside the study directory")
            self._images[f"/img/{image_id}.png"] = resolved
        self._web = {name: resources.files(__package__).joinpath("web", name).read_bytes()
                     for name, _ in _WEB_FILES.values()}
        self.loopback = is_loopback_host(host)
        if token is None and not self.loopback:
            token = token_from_secret(self.store.secret("access"))
        #: the token every request must carry; None: none needed
        self.access_token = token
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        # SO_REUSEADDR (set by create_server): a restart rebinds while old sockets linger
        self._socket = socket.create_server((host, port), family=family, backlog=backlog)
        self._backlog = backlog
        self.server_address: tuple[str, int] = self._socket.getsockname()[:2]
        bound_port = self.server_address[1]
        names = ["127.0.0.1", "localhost", "[::1]"]
        #: Host headers accepted; None (bound beyond loopback): any, the token guards it
        self.allowed_hosts = ({f"{name}:{bound_port}" for name in names} if self.loopback
                              else None)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._stopped = threading.Event()
        self._pool = concurrent.futures.ThreadPoolExecutor(
            max_workers=8, thread_name_prefix="reliefkit-survey-db")
        self._answers = _GroupCommit(self._write_answers)

    # -- addresses -----------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The link to give participants (with ``?token=`` when one is required)."""
        host, port = self.server_address
        if host in ("0.0.0.0", "::"):
            host = socket.gethostname()  # every address of this machine: name one of them
        elif ":" in host:
            host = f"[{host}]"
        link = f"http://{host}:{port}/"
        return link if self.access_token is None else f"{link}?token={quote(self.access_token)}"

    def web_file(self, name: str) -> bytes:
        return self._web[name]

    def image_bytes(self, route: str) -> bytes:
        path = self._images[route]
        # checked again at read time: a file swapped for a symlink after start is refused
        if not path.resolve().is_relative_to(self.study.path):
            raise _HTTPError(HTTPStatus.NOT_FOUND, "not found")
        try:
            return path.read_bytes()
        except OSError:
            raise _HTTPError(HTTPStatus.NOT_FOUND, "not found") from None

    # -- the application -------------------------------------------------------------------------
    async def _blocking(self, function: Callable[..., _T], *args: Any, **kwargs: Any) -> _T:
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(self._pool, functools.partial(function, *args,
                                                                        **kwargs))

    def _application(self) -> web.Application:
        @web.middleware
        async def guard(request: web.Request, handler: Callable) -> web.StreamResponse:
            granted = False
            try:
                host = request.headers.get("Host", "").lower()
                if self.allowed_hosts is not None and host not in self.allowed_hosts:
                    # a DNS-rebinding page reaches 127.0.0.1 under a foreign host name
                    raise _HTTPError(HTTPStatus.FORBIDDEN, "unexpected Host header")
                if self.access_token is not None:
                    granted = token_matches(request.query.get("token"), self.access_token)
                    if not (granted or token_matches(request.cookies.get(self.access_cookie),
                                                     self.access_token)):
                        raise _HTTPError(HTTPStatus.FORBIDDEN, "open the survey with the link "
                                         "that carries its access token")
                response = await handler(request)
            except _HTTPError as error:
                response = _json_error(error.status, error.message)
            except web.HTTPException as error:  # the router's 404 and 405
                response = _json_error(error.status, error.reason.lower())
                if "Allow" in error.headers:
                    response.headers["Allow"] = error.headers["Allow"]
            except Exception as error:  # a database or disk fault: answer 500, keep serving
                print(f"reliefkit survey: internal error: {type(error).__name__}: {error}",
                      file=sys.stderr, flush=True)
                response = _json_error(HTTPStatus.INTERNAL_SERVER_ERROR,
                                       "internal error; try again")
            if granted:
                response.set_cookie(self.access_cookie, self.access_token, path="/",
                                    httponly=True, samesite="Strict", max_age=31536000)
            return response

        app = web.Application(client_max_size=MAX_BODY, middlewares=[guard])
        app.on_response_prepare.append(_security_headers)
        for route in _WEB_FILES:
            app.router.add_get(route, self._page)
        app.router.add_get("/favicon.ico", self._favicon)
        app.router.add_get("/api/study", self._study_state)
        app.router.add_get("/img/{name}", self._image)
        app.router.add_post("/api/responses", self._submit)
        return app

    async def _page(self, request: web.Request) -> web.Response:
        name, content_type = _WEB_FILES[request.path]
        return web.Response(body=self.web_file(name), headers={"Content-Type": content_type})

    async def _favicon(self, request: web.Request) -> web.Response:
        return web.Response(status=HTTPStatus.NO_CONTENT)

    async def _image(self, request: web.Request) -> web.Response:
        if request.path not in self._images:
            raise _HTTPError(HTTPStatus.NOT_FOUND, "not found")
        body = self.image_bytes(request.path)
        return web.Response(body=body, headers={"Content-Type": "image/png",
                                                "Cache-Control": "private, max-age=3600"})

    async def _write_answers(self, answers: list[Answer]) -> list[int | ValueError]:
        return await self._blocking(self.store.add_many, answers, register=True)

    async def _participant(self, request: web.Request) -> str | None:
        cookie = request.cookies.get(self.cookie_name)
        participant = self._ids.verify(cookie)
        if participant is None and (legacy := ParticipantIds.unsigned(cookie)) is not None:
            # an id from before ids were signed was stored when it was issued
            if await self._blocking(self.store.has_participant, legacy):
                participant = legacy
        return participant

    async def _study_state(self, request: web.Request) -> web.Response:
        study = self.study
        participant = await self._participant(request)
        cookie = None
        if participant is None:
            participant, cookie = self._ids.issue()
            answered: set[str] = set()
        else:
            answered = await self._blocking(self.store.answered, participant)
        sets = []
        for study_set in _shuffled(list(study.sets), study.uid, participant):
            images = _shuffled(list(study_set.images), study.uid, participant, study_set.id)
            sets.append({
                "id": study_set.id,
                "done": study_set.id in answered,
                "images": [{"id": image.id, "url": f"/img/{image.id}.png"} for image in images],
            })
        response = web.json_response({
            "title": study.title,
            "question": study.question,
            "participant": participant,
            "sets": sets,
            "answered": len(answered),
        })
        if cookie is not None:
            response.set_cookie(self.cookie_name, cookie, path="/", httponly=True,
                                samesite="Strict", max_age=31536000)
        return response

    async def _submit(self, request: web.Request) -> web.Response:
        # the page posts from its own origin; another site's page does not
        origin = request.headers.get("Origin")
        if origin is not None and not same_server(origin, request.headers.get("Host", ""),
                                                  self.server_address[1]):
            raise _HTTPError(HTTPStatus.FORBIDDEN, "cross-origin submissions are refused")
        # who is asking is known from the headers: a stranger's body is never read
        participant = await self._participant(request)
        if participant is None:
            raise _HTTPError(HTTPStatus.FORBIDDEN, "no participant: reload the page")
        body = await self._read_body(request)
        try:
            submission = decode_json(body)
        except ValueError as error:
            raise _HTTPError(HTTPStatus.BAD_REQUEST, str(error)) from None
        set_id, ranks, shown = self._validate(submission, participant)
        try:
            answered = await self._answers.add(Answer(participant, set_id, ranks, shown))
        except DuplicateResponse as error:
            raise _HTTPError(HTTPStatus.CONFLICT, str(error)) from None
        return web.json_response({
            "stored": True,
            "set": set_id,
            "remaining": len(self.study.sets) - answered,
        }, status=HTTPStatus.CREATED)

    async def _read_body(self, request: web.Request) -> bytes:
        content_type = request.headers.get("Content-Type", "")
        if content_type.split(";")[0].strip().lower() != "application/json":
            raise _HTTPError(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "the body must be application/json")
        if "Transfer-Encoding" in request.headers:
            raise _HTTPError(HTTPStatus.LENGTH_REQUIRED, "send the body with a Content-Length")
        length = request.content_length
        if length is None:
            raise _HTTPError(HTTPStatus.LENGTH_REQUIRED, "Content-Length is required")
        if length > MAX_BODY:
            raise _HTTPError(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                             f"the body is over {MAX_BODY} bytes")
        try:
            async with asyncio.timeout(self.request_timeout):
                body = await request.read()
        except TimeoutError:
            raise _HTTPError(HTTPStatus.REQUEST_TIMEOUT, "the body came too slowly") from None
        except ConnectionError:  # the client went away mid-body: no one to answer
            raise _HTTPError(HTTPStatus.BAD_REQUEST, "the body was cut short") from None
        if len(body) != length:
            raise _HTTPError(HTTPStatus.BAD_REQUEST, "the body is shorter than its Content-Length")
        return body

    def _validate(self, submission: Any,
                  participant: str) -> tuple[str, dict[str, float], list[str]]:
        bad = HTTPStatus.BAD_REQUEST
        if not isinstance(submission, dict) or set(submission) != {"set", "ranks"}:
            raise _HTTPError(bad, 'the body must be {"set": ..., "ranks": {...}}')
        set_id, ranks = submission["set"], submission["ranks"]
        study_set = self.study.set(set_id) if isinstance(set_id, str) else None
        if study_set is None:
            raise _HTTPError(bad, "unknown set")
        if not isinstance(ranks, dict):
            raise _HTTPError(bad, "ranks must be an object: image id → rank")
        ids = {image.id for image in study_set.images}
        if set(ranks) != ids:
            raise _HTTPError(bad, f"ranks must give exactly the {len(ids)} images of this set")
        n = len(ids)
        values = list(ranks.values())
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            raise _HTTPError(bad, "ranks must be whole numbers")
        if not all(1 <= v <= n for v in values):
            raise _HTTPError(bad, f"ranks must lie in 1 … {n}")
        if len(set(values)) != n:
            raise _HTTPError(bad, "each rank must be given once")
        by_item = {study_set.image(image_id).item: float(rank) for image_id, rank in ranks.items()}
        shown = [image.item for image in _shuffled(list(study_set.images), self.study.uid,
                                                   participant, study_set.id)]
        return study_set.id, by_item, shown

    # -- running -------------------------------------------------------------------------------
    def _run(self, ready: threading.Event, failure: list[BaseException]) -> None:
        loop = self._loop
        assert loop is not None
        asyncio.set_event_loop(loop)
        access_log = None
        if self.verbose:
            access_log = logging.getLogger("reliefkit.survey.access")
            access_log.setLevel(logging.INFO)
            if not access_log.handlers:
                access_log.addHandler(logging.StreamHandler(sys.stderr))
        runner = web.AppRunner(self._application(), handle_signals=False,
                               access_log=access_log, keepalive_timeout=KEEPALIVE,
                               lingering_time=self.request_timeout, shutdown_timeout=5.0)
        try:
            loop.run_until_complete(runner.setup())
            site = web.SockSite(runner, self._socket, backlog=self._backlog)
            loop.run_until_complete(site.start())
        except BaseException as error:
            failure.append(error)
            ready.set()
            loop.close()
            return
        ready.set()
        try:
            loop.run_forever()
        finally:
            # stop listening, let requests in flight finish, close idle keep-alive connections
            loop.run_until_complete(runner.cleanup())
            loop.run_until_complete(loop.shutdown_asyncgens())
            loop.close()
            self._stopped.set()

    def start(self) -> SurveyServer:
        """Serve in a background thread (for tests and notebooks); :meth:`stop` ends it."""
        if self._thread is not None:
            raise RuntimeError("the server is already running")
        self._loop = asyncio.new_event_loop()
        ready, failure = threading.Event(), []
        self._thread = threading.Thread(target=self._run, args=(ready, failure),
                                        name="reliefkit-survey", daemon=True)
        self._thread.start()
        ready.wait()
        if failure:
            self._thread.join()
            self._thread = None
            raise failure[0]
        return self

    def serve_forever(self) -> None:
        """Serve until :meth:`stop` is called from another thread, or Ctrl-C
        (``KeyboardInterrupt`` reaches the caller, who calls :meth:`stop`)."""
        if self._thread is None:
            self.start()
        # a timed wait keeps the main thread able to take a signal
        while not self._stopped.wait(0.2):
            pass

    def stop(self) -> None:
        """Stop serving (requests in flight finish first) and release the port."""
        if self._thread is not None and self._loop is not None:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join()
            self._thread = None
        self._pool.shutdown(wait=True)
        self.store.close()
        self._socket.close()

    def __enter__(self) -> SurveyServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
