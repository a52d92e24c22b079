"""The survey's web application: its routes, the participant's view, and submissions.

What it serves is an allow-list fixed at start: the three page files (package data) and the
study's images under ``/img/<id>.png``. No URL is ever turned into a file-system path, so
nothing outside the study can be read. The database is used from a small pool of worker
threads, so the event loop never waits on a disk write; answers that arrive together are stored
together (one transaction, one disk sync), each still on disk before its 201.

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

With an access token, every request must carry it: ``?token=`` in the link, then a cookie the
first such request sets.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import functools
import hashlib
import random
import sys
from collections.abc import Awaitable, Callable, Collection
from http import HTTPStatus
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

from aiohttp import web

from .guard import ParticipantIds, decode_json, same_server, token_matches
from .store import Answer, DuplicateResponse, ResponseStore
from .study import Study

__all__ = ["MAX_BODY", "SurveyApp"]

#: the largest request body accepted (a ranking of a few dozen images fits many times over)
MAX_BODY = 16 * 1024
_T = TypeVar("_T")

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


class SurveyApp:
    """The request handlers of one study, for an aiohttp server (see :class:`SurveyServer`).

    Parameters
    ----------
    study : Study
        The study served.
    store : ResponseStore
        Its responses.
    port : int
        The port the server is bound to (an ``Origin`` must name it).
    allowed_hosts : collection of str, optional
        The ``Host`` headers accepted (``name:port``); ``None``: any.
    access_token : str, optional
        The token every request must carry; ``None``: none needed.
    request_timeout : float
        Seconds a client may take to send a request body before it is refused (408).
    """

    def __init__(self, study: Study, store: ResponseStore, *, port: int,
                 allowed_hosts: Collection[str] | None = None, access_token: str | None = None,
                 request_timeout: float = 15.0):
        self.study = study
        self.store = store
        self.port = port
        self.allowed_hosts = None if allowed_hosts is None else frozenset(allowed_hosts)
        self.access_token = access_token
        self.request_timeout = float(request_timeout)
        self.cookie_name = f"rk_{study.uid}"
        self.access_cookie = f"rk_{study.uid}_access"
        self._ids = ParticipantIds(store.secret("participants"), study.uid)
        root = study.path
        self._images: dict[str, Path] = {}
        for image_id, path in study.image_files().items():
            resolved = path.resolve()
            if not resolved.is_relative_to(root):
                raise ValueError(f"{path} lies outside the study directory")
            self._images[f"/img/{image_id}.png"] = resolved
        self._web = {name: resources.files(__package__).joinpath("web", name).read_bytes()
                     for name, _ in _WEB_FILES.values()}
        self._pool = concurrent.futures.ThreadPoolExecutor(
            max_workers=8, thread_name_prefix="reliefkit-survey-db")
        self._answers = _GroupCommit(self._write_answers)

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

    def close(self) -> None:
        """Wait for the worker threads, then close the database connections."""
        self._pool.shutdown(wait=True)
        self.store.close()

    async def _blocking(self, function: Callable[..., _T], *args: Any, **kwargs: Any) -> _T:
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(self._pool, functools.partial(function, *args,
                                                                        **kwargs))

    def application(self) -> web.Application:
        """The aiohttp application: routes, the Host and token checks, strict headers."""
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
        # off the event loop: a study on a network disk must not stall the other requests
        body = await self._blocking(self.image_bytes, request.path)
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
                                                  self.port):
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
