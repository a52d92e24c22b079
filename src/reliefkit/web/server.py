"""The local server behind ``reliefkit web``: the page, three.js from npm, the modules, the bakes.

Routes (GET unless said): ``/`` the page; ``/static/…`` its files; ``/node_modules/<pkg>/…``
three.js and the PNG decoder, from the repository's ``node_modules`` (``npm ci``);
``/module/<method>.js`` the method's three.js module (``export-shader --target threejs``);
``/api/methods`` the methods and their parameters; ``/bakes/<id>/…`` a baked folder;
``POST /api/bake?scale=S`` a height-map file in the body, baked through
:func:`reliefkit.bake.bake`, answered with the new bake's id and URL. It listens on 127.0.0.1
only; a bad upload is a 400 with a one-line ``error``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import threading
from functools import cache
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, unquote, urlparse

from .. import methods as registry
from ..bake import bake, shader_methods
from ..materials.io import read_image

#: npm packages the page loads (the import map of index.html names the same)
PACKAGES = ("three", "fast-png", "fflate", "iobuffer")
#: the largest upload accepted, in bytes
MAX_UPLOAD = 64 * 1024 * 1024
#: upload suffixes the server keeps (the reader decides by content, the suffix names the file)
_SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".webp", ".bmp", ".npy")
_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".mjs": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8",
          ".json": "application/json", ".png": "image/png", ".exr": "image/x-exr",
          ".map": "application/json"}


def node_modules() -> Path:
    """The ``node_modules`` folder with three.js: ``$RELIEFKIT_NODE_MODULES`` or the repository's.

    Raises
    ------
    OSError
        When three.js is not installed (``make setup`` runs ``npm ci``).
    """
    given = os.environ.get("RELIEFKIT_NODE_MODULES")
    candidates = [Path(given)] if given else [
        parent / "node_modules" for parent in Path(__file__).resolve().parents]
    for folder in candidates:
        if (folder / "three" / "package.json").is_file():
            return folder
    raise OSError("three.js is not installed: run `make setup` (npm ci) in the reliefkit "
                  "repository, or set RELIEFKIT_NODE_MODULES to a node_modules folder")


@cache
def _module(method: str) -> bytes:
    from ..shaders.export import export

    return export(method, "threejs").encode("utf-8")


def methods_info() -> list[dict[str, Any]]:
    """The page's method list: name, kind, summary and parameters of each shader method."""
    out = []
    for name in shader_methods():
        spec = registry.get(name)
        out.append({"name": name, "kind": spec.kind, "summary": spec.summary,
                    "params": [{"name": p.name, "default": p.default, "type": p.type.__name__,
                                "minimum": p.minimum, "maximum": p.maximum, "doc": p.doc}
                               for p in spec.params]})
    return out


class ReliefServer(ThreadingHTTPServer):
    """``reliefkit web``'s server: bakes ``source`` at start, then serves the page.

    Parameters
    ----------
    source : HeightField, Material, str or os.PathLike
        What the page shows first (a built-in material, a height map, a folder of maps).
    port : int
        0 picks a free port (printed by the command).
    scale : float, optional
        Relief depth of the first bake (default: the material's).
    methods : list of str, optional
        Methods baked for (default: every method with a shader).
    """

    daemon_threads = True

    def __init__(self, source: Any, *, port: int = 0, scale: float | None = None,
                 methods: list[str] | None = None) -> None:
        self.modules_dir = node_modules()
        self.methods = methods or shader_methods()
        self.workdir = Path(tempfile.mkdtemp(prefix="reliefkit-web-"))
        self.lock = threading.Lock()
        self.bakes: dict[str, dict[str, Any]] = {}
        self.thread: threading.Thread | None = None
        try:
            self.first = self.bake(source, scale, label=str(getattr(source, "name", source)))
            super().__init__(("127.0.0.1", port), _Handler)
        except BaseException:
            shutil.rmtree(self.workdir, ignore_errors=True)
            raise

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server_address[1]}/"

    def bake(self, source: Any, scale: float | None, *, label: str) -> dict[str, Any]:
        """Bake ``source`` into a new folder; its id, URL, source name and scale."""
        with self.lock:
            key = str(len(self.bakes))
            out = bake(source, self.workdir / key, methods=self.methods, scale=scale)
            sidecar = json.loads((out / "reliefkit-bake.json").read_text("utf-8"))
            info = {"id": key, "url": f"/bakes/{key}/", "source": label,
                    "scale": sidecar["scale"], "size": sidecar["size"]}
            self.bakes[key] = info
            return info

    def start(self) -> ReliefServer:
        self.thread = threading.Thread(target=self.serve_forever, daemon=True)
        self.thread.start()
        return self

    def close(self) -> None:
        """Close the socket and remove the bakes."""
        self.server_close()
        shutil.rmtree(self.workdir, ignore_errors=True)

    def stop(self) -> None:
        """Stop a server started with :meth:`start`, then :meth:`close` it."""
        self.shutdown()
        self.close()


@cache
def _static_root() -> Path:
    return Path(str(resources.files(__package__).joinpath("static")))


class _Handler(BaseHTTPRequestHandler):
    server: ReliefServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:
        pass  # a page load is dozens of requests: keep the terminal for the URL and errors

    def _send(self, status: int, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, value: Any, status: int = HTTPStatus.OK) -> None:
        self._send(status, json.dumps(value).encode("utf-8"), "application/json")

    def _error(self, status: int, message: str) -> None:
        self._json({"error": message}, status)

    def _file(self, root: Path, relative: str) -> None:
        path = (root / relative).resolve()
        if not path.is_relative_to(root.resolve()) or not path.is_file():
            self._error(HTTPStatus.NOT_FOUND, f"no such file: {relative}")
            return
        self._send(HTTPStatus.OK, path.read_bytes(),
                   _TYPES.get(path.suffix.lower(), "application/octet-stream"))

    def do_GET(self) -> None:
        path = unquote(urlparse(self.path).path)
        if path in ("/", "/index.html"):
            self._file(_static_root(), "index.html")
        elif path.startswith("/static/"):
            self._file(_static_root(), path[len("/static/"):])
        elif path.startswith("/node_modules/"):
            package = path.split("/")[2]
            if package not in PACKAGES:
                self._error(HTTPStatus.NOT_FOUND, f"package {package!r} is not served")
                return
            self._file(self.server.modules_dir, path[len("/node_modules/"):])
        elif path.startswith("/module/") and path.endswith(".js"):
            method = path[len("/module/"):-len(".js")]
            if method not in self.server.methods:
                self._error(HTTPStatus.NOT_FOUND, f"no module for method {method!r}")
                return
            self._send(HTTPStatus.OK, _module(method), _TYPES[".js"])
        elif path == "/api/methods":
            self._json({"methods": [m for m in methods_info()
                                    if m["name"] in self.server.methods],
                        "first": self.server.first})
        elif path.startswith("/bakes/"):
            parts = path.split("/", 3)
            if len(parts) < 4 or parts[2] not in self.server.bakes:
                self._error(HTTPStatus.NOT_FOUND, f"no such bake: {path}")
                return
            self._file(self.server.workdir / parts[2], parts[3])
        else:
            self._error(HTTPStatus.NOT_FOUND, f"no such page: {path}")

    def do_POST(self) -> None:
        url = urlparse(self.path)
        if url.path != "/api/bake":
            self._error(HTTPStatus.NOT_FOUND, f"no such endpoint: {url.path}")
            return
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        if length <= 0:
            self._error(HTTPStatus.BAD_REQUEST, "the upload is empty")
            return
        if length > MAX_UPLOAD:
            self._error(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                        f"the upload is {length} bytes, over the limit of {MAX_UPLOAD}")
            return
        body = self.rfile.read(length)
        query = parse_qs(url.query)
        name = Path(self.headers.get("X-Filename", "upload.png")).name or "upload.png"
        suffix = Path(name).suffix.lower()
        with tempfile.TemporaryDirectory(dir=self.server.workdir) as folder:
            upload = Path(folder) / (Path(name).stem + (suffix if suffix in _SUFFIXES
                                                        else ".png"))
            try:
                scale = float(query["scale"][0]) if "scale" in query else None
                upload.write_bytes(body)
                read_image(upload)  # a clear error for a file that is not an image
                info = self.server.bake(upload, scale, label=name)
            except (ValueError, OSError) as error:
                # the message names the upload as the user knows it, not the server's copy
                text = (str(error).splitlines() or [type(error).__name__])[0]
                self._error(HTTPStatus.BAD_REQUEST, text.replace(str(upload), name))
                return
        self._json(info)
