"""A small study of generated images, and HTTP helpers, for the store, server, CLI and browser
tests."""

from __future__ import annotations

import json
import urllib.error
import urllib.request
from email.message import Message

import numpy as np

from reliefkit.survey.study import Study, write_study

ITEMS = ("iterative", "parallax", "pom")


def make_study(path, *, sets: int = 2, items=ITEMS, size: int = 24) -> Study:
    rng = np.random.default_rng(7)
    images = [({item: rng.random((size, size, 3)) for item in items},
               {"material": f"noise{k}", "view": "60/0"}) for k in range(sets)]
    return write_study(path, images, title="Test study")


def base_url(server) -> str:
    """``http://HOST:PORT`` of a running server, over loopback when it is bound to every
    address (without the access token its printed link may carry)."""
    host, port = server.server_address
    host = {"0.0.0.0": "127.0.0.1", "::": "[::1]"}.get(host, host)
    return f"http://{host}:{port}"


def request(server, method: str, path: str, body: bytes | None = None,
            headers: dict | None = None) -> tuple[int, Message, bytes]:
    """One request (its own connection); errors are answers too: (status, headers, body)."""
    sent = urllib.request.Request(base_url(server) + path, data=body, method=method,
                                  headers=headers or {})
    try:
        with urllib.request.urlopen(sent, timeout=10) as response:
            return response.status, response.headers, response.read()
    except urllib.error.HTTPError as error:
        with error:
            return error.code, error.headers, error.read()


def join(server, **headers) -> tuple[str, dict]:
    """A new participant: their cookie (``name=value``) and their view of the study."""
    status, reply, body = request(server, "GET", "/api/study", headers=headers)
    assert status == 200, body
    cookies = [c.split(";")[0] for c in reply.get_all("Set-Cookie", [])
               if not c.split("=")[0].endswith("_access")]
    [cookie] = cookies
    return cookie, json.loads(body)


def submit(server, cookie: str, payload, **headers) -> tuple[int, dict]:
    """POST a ranking (a payload to encode, or raw bytes) as ``cookie``."""
    body = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
    status, _, raw = request(server, "POST", "/api/responses", body, {
        "Content-Type": "application/json", "Cookie": cookie, **headers})
    return status, json.loads(raw)


def ranks_of(study_set: dict) -> dict[str, int]:
    """A valid ranking of a set as the API shows it: its images in the order shown."""
    return {image["id"]: i + 1 for i, image in enumerate(study_set["images"])}
