"""What a request must show before the survey server acts on it.

- :func:`decode_json` — a submission body: UTF-8, nested no deeper than a bound, no repeated
  keys, no ``NaN``; its nesting is measured before :mod:`json` recurses into it.
- :func:`same_server` — an ``Origin`` that names this server, under the ``Host`` the request
  used or under another loopback alias of the port being served.
- :class:`ParticipantIds` — participant ids signed with the study's key, so the server issues
  one without writing to the database and recognises it later without reading from it.
- :func:`token_matches`, :func:`token_from_secret` — the access token of a study served to a
  network.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import ipaddress
import json
import re
import secrets
from typing import Any
from urllib.parse import urlsplit

__all__ = ["MAX_DEPTH", "ParticipantIds", "decode_json", "is_loopback_host", "same_server",
           "token_from_secret", "token_matches"]

#: the deepest nesting a submission may have: {"set": …, "ranks": {…}} is 2 levels
MAX_DEPTH = 4

# a JSON string, escapes included; what remains outside strings holds the brackets
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_BRACKET = re.compile(r"[\[\]{}]")
_ID = re.compile(r"^[A-Za-z0-9_-]{16,64}$")


def decode_json(body: bytes, *, max_depth: int = MAX_DEPTH) -> Any:
    """Decode a request body, refusing what :func:`json.loads` would accept too generously.

    Parameters
    ----------
    body : bytes
        The raw body.
    max_depth : int
        The deepest nesting of arrays and objects accepted (a bare value is depth 0).

    Returns
    -------
    object
        The decoded value.

    Raises
    ------
    ValueError
        Not UTF-8, nested deeper than ``max_depth`` (checked before decoding: the standard
        decoder recurses once per level), not JSON, a ``NaN``/``Infinity`` constant, or an
        object whose keys repeat (a later rank would silently replace an earlier one).
    """
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError("the body is not UTF-8 text") from None
    depth = 0
    for bracket in _BRACKET.finditer(_STRING.sub('""', text)):
        depth += 1 if bracket.group() in "[{" else -1
        if depth > max_depth:
            raise ValueError(f"the body is nested deeper than {max_depth} levels")
    try:
        return json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError:
        raise ValueError("the body is not valid JSON") from None


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [key for key, _ in pairs]
    if len(set(keys)) != len(keys):
        raise ValueError("a key repeats in the body")
    return dict(pairs)


def is_loopback_host(host: str) -> bool:
    """Whether a host name or address (IPv6 with or without brackets) is this machine only."""
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def _authority(text: str) -> tuple[str, int | None] | None:
    try:
        parts = urlsplit(text)
        return (parts.hostname or "").lower(), parts.port
    except ValueError:  # a port that is not a number
        return None


def same_server(origin: str, host: str, port: int) -> bool:
    """Whether an ``Origin`` header names the server that received the request.

    Parameters
    ----------
    origin : str
        The ``Origin`` header (``http://name:port``).
    host : str
        The request's ``Host`` header.
    port : int
        The port the server is bound to.

    Returns
    -------
    bool
        True when the origin is ``http://`` + the Host, or when both are loopback aliases
        (``localhost``, ``127.0.0.1``, ``[::1]`` …) of ``port``: the same server reached under
        another of this machine's names. A foreign or ``null`` origin is False.
    """
    if not origin.lower().startswith("http://"):
        return False
    seen, asked = _authority(origin), _authority(f"//{host}")
    if seen is None or asked is None or not seen[0]:
        return False
    if seen == asked:
        return True
    return (seen[1] == asked[1] == port and is_loopback_host(seen[0])
            and is_loopback_host(asked[0]))


def token_matches(given: str | None, token: str) -> bool:
    """Constant-time comparison of a presented access token with the study's."""
    return given is not None and hmac.compare_digest(given.encode(), token.encode())


def token_from_secret(secret: bytes) -> str:
    """A URL-safe access token (20 characters, 120 bits) made from a stored random secret."""
    return _b64(secret[:15])


def _b64(digest: bytes) -> str:
    return base64.urlsafe_b64encode(digest).rstrip(b"=").decode("ascii")


class ParticipantIds:
    """Participant ids that carry the server's signature: ``ID.SIGNATURE`` in the cookie.

    Issuing one touches no database, so a page view, a reload loop or a crawler adds no row;
    the participant is recorded with their first answer. A forged or altered cookie fails
    the HMAC-SHA256 check (RFC 2104) and is not a participant.

    Parameters
    ----------
    key : bytes
        The study's secret (kept in its responses database, so ids survive a restart).
    study_uid : str
        Binds the signatures to one study.
    """

    def __init__(self, key: bytes, study_uid: str):
        self._key = bytes(key)
        self._context = study_uid.encode()

    def _sign(self, participant: str) -> str:
        mac = hmac.new(self._key, self._context + b":" + participant.encode(), hashlib.sha256)
        return _b64(mac.digest()[:18])

    def issue(self) -> tuple[str, str]:
        """A new ``(participant id, cookie value)``."""
        participant = secrets.token_urlsafe(18)
        return participant, f"{participant}.{self._sign(participant)}"

    def verify(self, cookie: str | None) -> str | None:
        """The participant id a signed cookie value carries, or ``None``."""
        participant, dot, signature = (cookie or "").partition(".")
        if not dot or _ID.fullmatch(participant) is None:
            return None
        if not hmac.compare_digest(signature.encode(), self._sign(participant).encode()):
            return None
        return participant

    @staticmethod
    def unsigned(cookie: str | None) -> str | None:
        """A cookie value shaped like an id issued before ids were signed (stored when issued,
        so it is checked against the database), or ``None``."""
        if cookie and "." not in cookie and _ID.fullmatch(cookie) is not None:
            return cookie
        return None
