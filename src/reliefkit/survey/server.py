"""The survey's web server: one study's ranking page on this machine or a lab network.

Built on aiohttp: HTTP/1.1 with keep-alive, a listen backlog of :data:`BACKLOG`, request
bodies capped at :data:`~reliefkit.survey.app.MAX_BODY`, header lines at 8 KiB, idle
connections closed after :data:`KEEPALIVE` seconds. The routes and the API are in
:mod:`.app`. Bound to a loopback address, only loopback ``Host`` names are answered (a
DNS-rebinding page is refused); bound to any other address, every request must carry the
study's access token: ``?token=`` in the link :attr:`SurveyServer.url` prints, then a cookie.
"""

from __future__ import annotations

import asyncio
import logging
import os
import re
import signal
import socket
import sys
import threading
from urllib.parse import quote

from aiohttp import web

from .app import MAX_BODY, SurveyApp
from .guard import is_loopback_host, token_from_secret
from .store import ResponseStore
from .study import Study, load_study

__all__ = ["BACKLOG", "KEEPALIVE", "MAX_BODY", "SurveyServer"]

#: pending connections the kernel queues before the server accepts them (40 browsers opening
#: six connections each at once, after a restart, fit)
BACKLOG = 1024
#: seconds an idle keep-alive connection is kept open
KEEPALIVE = 30.0

_TOKEN = re.compile(r"^[A-Za-z0-9_-]{8,128}$")


class _OneLine(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        text = f"reliefkit survey: {record.getMessage()}"
        if record.exc_info and record.exc_info[1] is not None:
            error = record.exc_info[1]
            detail = str(getattr(error, "message", "") or error).strip().splitlines()
            text += f": {type(error).__name__}: {detail[0][:120] if detail else ''}"
        return text


def _log_protocol_errors(*, verbose: bool) -> None:
    # aiohttp answers a malformed request 400 and logs it with a traceback: that is the
    # client's fault, shown only with --verbose and in one line
    logger = logging.getLogger("aiohttp.server")
    logger.propagate = False
    logger.setLevel(logging.INFO if verbose else logging.CRITICAL)
    if not any(isinstance(h.formatter, _OneLine) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(_OneLine())
        logger.addHandler(handler)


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
    A study folder served on a free local port (as ``reliefkit survey serve`` does)::

        server = SurveyServer("study")
        server.start()
        print(server.url)
        server.stop()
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
        self.loopback = is_loopback_host(host)
        if token is None and not self.loopback:
            token = token_from_secret(self.store.secret("access"))
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        try:
            # SO_REUSEADDR (set by create_server): a restart rebinds while old sockets linger
            self._socket = socket.create_server((host, port), family=family, backlog=backlog)
        except OSError as error:
            raise OSError(f"cannot serve on {host}:{port}: {error.strerror or error}") from None
        self._backlog = backlog
        self.server_address: tuple[str, int] = self._socket.getsockname()[:2]
        bound_port = self.server_address[1]
        names = ["127.0.0.1", "localhost", "[::1]"]
        try:
            #: the request handlers; beyond loopback any Host is answered: the token guards
            self.app = SurveyApp(
                self.study, self.store, port=bound_port, access_token=token,
                allowed_hosts=({f"{name}:{bound_port}" for name in names} if self.loopback
                               else None),
                request_timeout=self.request_timeout)
        except BaseException:
            self._socket.close()
            raise
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._stopped = threading.Event()

    @property
    def access_token(self) -> str | None:
        """The token every request must carry; ``None``: none needed."""
        return self.app.access_token

    @property
    def allowed_hosts(self) -> frozenset[str] | None:
        """``Host`` headers answered; ``None`` (bound beyond loopback): any."""
        return self.app.allowed_hosts

    @property
    def cookie_name(self) -> str:
        """The participant cookie's name."""
        return self.app.cookie_name

    @property
    def access_cookie(self) -> str:
        """The access-token cookie's name."""
        return self.app.access_cookie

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

    # -- running -------------------------------------------------------------------------------
    def _run(self, ready: threading.Event, failure: list[BaseException]) -> None:
        loop = self._loop
        assert loop is not None
        asyncio.set_event_loop(loop)
        _log_protocol_errors(verbose=self.verbose)
        access_log = None
        if self.verbose:
            access_log = logging.getLogger("reliefkit.survey.access")
            access_log.setLevel(logging.INFO)
            if not access_log.handlers:
                access_log.addHandler(logging.StreamHandler(sys.stderr))
        runner = web.AppRunner(self.app.application(), handle_signals=False,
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
        # no Ctrl-C while the loop is half made (a half-made loop fails again when collected);
        # the serving thread inherits the mask, so signals keep going to the main thread
        masked = {signal.SIGINT, signal.SIGTERM}
        old = signal.pthread_sigmask(signal.SIG_BLOCK, masked)
        try:
            self._loop = asyncio.new_event_loop()
            ready, failure = threading.Event(), []
            self._thread = threading.Thread(target=self._run, args=(ready, failure),
                                            name="reliefkit-survey", daemon=True)
            self._thread.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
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
        self.app.close()
        self._socket.close()

    def __enter__(self) -> SurveyServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
