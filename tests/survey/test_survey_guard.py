"""The request checks: bounded JSON, same-server origins, signed participant ids."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reliefkit.survey.guard import (
    MAX_DEPTH,
    ParticipantIds,
    decode_json,
    is_loopback_host,
    same_server,
    token_from_secret,
    token_matches,
)


def _depth(value) -> int:
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    return 0


# strings full of brackets, quotes and backslashes: none of them may count as nesting
_text = st.text(alphabet='[]{}"\\ab:,é', max_size=8)
_json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | _text,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(_text, inner, max_size=3),
    max_leaves=12,
)


@given(_json_values)
def test_decodes_within_the_bound_and_refuses_beyond(value) -> None:
    body = json.dumps(value, ensure_ascii=False).encode()
    if _depth(value) <= MAX_DEPTH:
        assert decode_json(body) == value
    else:
        with pytest.raises(ValueError, match="nested deeper"):
            decode_json(body)


@pytest.mark.parametrize("body", [
    "[" * 6000 + "]" * 6000,
    '{"a": ' * 2000 + "1" + "}" * 2000,
    '{"set": "s", "ranks": ' + "[" * 100_000,  # unclosed: refused before decoding, too
    "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1),
])
def test_deep_nesting_is_refused_before_decoding(body: str) -> None:
    with pytest.raises(ValueError, match=f"nested deeper than {MAX_DEPTH}"):
        decode_json(body.encode())


@pytest.mark.parametrize(("body", "message"), [
    (b"\xff\xfe{}", "UTF-8"),
    (b"{not json", "not valid JSON"),
    (b"", "not valid JSON"),
    (b'{"a": NaN}', "NaN is not JSON"),
    (b'{"a": -Infinity}', "Infinity is not JSON"),
    (b'{"a": 1, "a": 2}', "repeats"),
])
def test_malformed_bodies_are_value_errors(body: bytes, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        decode_json(body)


def test_depth_counts_only_brackets_outside_strings() -> None:
    assert decode_json(b'{"a": "[[[[[[{{{{", "b": "\\"[[[[[["}') == {"a": "[[[[[[{{{{",
                                                                     "b": '"[[[[[['}
    assert decode_json(b'[[["]]]"]]]') == [[["]]]"]]]


@pytest.mark.parametrize(("origin", "host", "expected"), [
    ("http://127.0.0.1:8000", "127.0.0.1:8000", True),
    ("http://localhost:8000", "127.0.0.1:8000", True),
    ("http://127.0.0.1:8000", "localhost:8000", True),
    ("http://[::1]:8000", "127.0.0.1:8000", True),
    ("http://LOCALHOST:8000", "127.0.0.1:8000", True),
    ("http://127.0.0.2:8000", "localhost:8000", True),  # all of 127/8 is this machine
    ("http://192.168.1.20:8000", "192.168.1.20:8000", True),
    ("http://localhost:8001", "127.0.0.1:8000", False),  # another port: another server
    ("http://localhost", "127.0.0.1:8000", False),
    ("https://127.0.0.1:8000", "127.0.0.1:8000", False),
    ("http://evil.example", "127.0.0.1:8000", False),
    ("http://evil.example:8000", "127.0.0.1:8000", False),
    ("http://localhost.evil.example:8000", "127.0.0.1:8000", False),
    ("http://192.168.1.20:8000", "127.0.0.1:8000", False),
    ("null", "127.0.0.1:8000", False),
    ("http://127.0.0.1:80x0", "127.0.0.1:8000", False),
    ("http://:8000", "127.0.0.1:8000", False),
])
def test_same_server(origin: str, host: str, expected: bool) -> None:
    assert same_server(origin, host, 8000) is expected


def test_loopback_hosts() -> None:
    assert all(map(is_loopback_host, ["localhost", "127.0.0.1", "127.9.9.9", "::1", "[::1]"]))
    assert not any(map(is_loopback_host, ["0.0.0.0", "::", "192.168.1.2", "example.org", ""]))


def test_participant_ids_are_signed_by_key_and_study() -> None:
    ids = ParticipantIds(b"k" * 32, "0123456789abcdef")
    participant, cookie = ids.issue()
    assert cookie.startswith(participant + ".") and ids.verify(cookie) == participant
    assert ids.issue()[0] != participant
    forged = cookie[:-1] + ("A" if cookie[-1] != "A" else "B")
    other_key = ParticipantIds(b"x" * 32, "0123456789abcdef")
    other_study = ParticipantIds(b"k" * 32, "fedcba9876543210")
    for bad in (forged, "x" + cookie, participant, "", None, "a.b", f"{participant}.",
                cookie + "."):
        assert ids.verify(bad) is None, bad
    assert other_key.verify(cookie) is None and other_study.verify(cookie) is None
    # the unsigned ids of older databases are told apart by their shape alone
    assert ParticipantIds.unsigned(participant) == participant
    assert ParticipantIds.unsigned(cookie) is None and ParticipantIds.unsigned("forged") is None


def test_access_tokens() -> None:
    token = token_from_secret(bytes(range(32)))
    assert len(token) == 20 and token == token_from_secret(bytes(range(32)))
    assert token_matches(token, token) and not token_matches(token[:-1], token)
    assert not token_matches(None, token) and not token_matches("é" * 20, token)
