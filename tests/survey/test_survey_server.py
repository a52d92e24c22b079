"""The survey server over real sockets: only well-formed answers stored, only its files served."""

from __future__ import annotations

import http.client
import json

import pytest
from survey_fixtures import join as _join
from survey_fixtures import ranks_of as _ranks
from survey_fixtures import request as _request
from survey_fixtures import submit as _submit

from reliefkit.survey.server import MAX_BODY, SurveyServer
from reliefkit.survey.store import ResponseStore


@pytest.fixture
def server(study):
    with SurveyServer(study.path).start() as running:
        yield running


def test_state_is_blind_stable_and_resumable(server, study) -> None:
    cookie, state = _join(server)
    assert state["title"] == "Test study" and state["answered"] == 0
    text = json.dumps(state)
    assert not any(item in text for item in study.items)
    assert sorted(s["id"] for s in state["sets"]) == ["set01", "set02"]
    again = json.loads(_request(server, "GET", "/api/study", headers={"Cookie": cookie})[2])
    assert again == state  # the same participant sees the same arrangement after a reload
    orders = set()
    for _ in range(12):
        other = _join(server)[1]
        orders.add(tuple(image["id"] for image in other["sets"][0]["images"]
                         if other["sets"][0]["id"] == "set01"))
    assert len(orders) > 1  # other participants see other orders


def test_a_valid_answer_is_stored_once(server, study) -> None:
    cookie, state = _join(server)
    first = state["sets"][0]
    status, reply = _submit(server, cookie, {"set": first["id"], "ranks": _ranks(first)})
    assert (status, reply["remaining"]) == (201, 1)
    assert _submit(server, cookie, {"set": first["id"], "ranks": _ranks(first)})[0] == 409
    [response] = server.store.responses()
    by_image = {image.id: image.item for image in study.set(first["id"]).images}
    assert response.ranks == {by_image[i]: float(r) for i, r in _ranks(first).items()}
    assert response.shown == tuple(by_image[image["id"]] for image in first["images"])
    state = json.loads(_request(server, "GET", "/api/study", headers={"Cookie": cookie})[2])
    assert [s["done"] for s in state["sets"]] == [True, False]


def _malformed(first: dict, second: dict) -> list:
    ids = [image["id"] for image in first["images"]]
    good = _ranks(first)
    return [
        b"{not json",
        b"",
        b"\xff\xfe{}",
        b'{"set": "set01", "ranks": {"a": NaN}}',
        json.dumps([first["id"], good]).encode(),
        {"set": first["id"]},
        {"set": first["id"], "ranks": good, "extra": 1},
        {"set": "set99", "ranks": good},
        {"set": ["set01"], "ranks": good},
        {"set": first["id"], "ranks": [1, 2, 3]},
        {"set": first["id"], "ranks": dict.fromkeys(ids, 1)},
        {"set": first["id"], "ranks": {ids[0]: 1, ids[1]: 1, ids[2]: 2}},
        {"set": first["id"], "ranks": {ids[0]: 0, ids[1]: 1, ids[2]: 2}},
        {"set": first["id"], "ranks": {ids[0]: 1, ids[1]: 2, ids[2]: 4}},
        {"set": first["id"], "ranks": {ids[0]: 1.0, ids[1]: 2, ids[2]: 3}},
        {"set": first["id"], "ranks": {ids[0]: True, ids[1]: 2, ids[2]: 3}},
        {"set": first["id"], "ranks": {ids[0]: "1", ids[1]: 2, ids[2]: 3}},
        {"set": first["id"], "ranks": {ids[0]: 1, ids[1]: 2}},
        {"set": first["id"], "ranks": {**good, "0123456789abcdef": 4}},
        {"set": first["id"], "ranks": _ranks(second)},
        {"set": second["id"], "ranks": good},
        (f'{{"set": "{first["id"]}", "ranks": {{"{ids[0]}": 3, "{ids[0]}": 1, '
         f'"{ids[1]}": 2, "{ids[2]}": 3}}}}').encode(),
    ]


def test_malformed_answers_get_400_and_store_nothing(server) -> None:
    cookie, state = _join(server)
    first, second = state["sets"]
    for payload in _malformed(first, second):
        status, reply = _submit(server, cookie, payload)
        assert status == 400, payload
        assert reply["error"]
    assert server.store.count() == 0


def test_refused_requests_store_nothing(server) -> None:
    cookie, state = _join(server)
    first = state["sets"][0]
    payload = {"set": first["id"], "ranks": _ranks(first)}
    assert _submit(server, "rk_x=1", payload)[0] == 403  # no participant
    assert _submit(server, cookie.split("=")[0] + "=forged", payload)[0] == 403
    assert _submit(server, cookie, payload, Origin="http://evil.example")[0] == 403
    assert _submit(server, cookie, payload, Host="evil.example")[0] == 403
    body = json.dumps(payload).encode()
    status, _, _ = _request(server, "POST", "/api/responses", body,
                            {"Content-Type": "text/plain", "Cookie": cookie})
    assert status == 415
    big = json.dumps({"set": first["id"], "ranks": _ranks(first),
                      "pad": "x" * MAX_BODY}).encode()
    assert _submit(server, cookie, big)[0] == 413
    assert _request(server, "POST", "/api/other", body,
                    {"Content-Type": "application/json", "Cookie": cookie})[0] == 404
    assert _request(server, "PUT", "/api/responses", body,
                    {"Content-Type": "application/json", "Cookie": cookie})[0] == 405
    host, port = server.server_address[:2]
    connection = http.client.HTTPConnection(host, port, timeout=10)
    connection.putrequest("POST", "/api/responses")
    connection.putheader("Content-Type", "application/json")
    connection.putheader("Cookie", cookie)
    connection.endheaders()
    assert connection.getresponse().status == 411
    connection.close()
    assert server.store.count() == 0
    # the same answer, well formed and from the page's own origin, still goes in
    assert _submit(server, cookie, payload, Origin=server.url.rstrip("/"))[0] == 201


@pytest.mark.parametrize("path", [
    "/study.json", "/../study.json", "/img/../study.json", "/responses.sqlite",
    "/%2e%2e/study.json", "/img/%2e%2e/study.json", "//etc/passwd", "/../../../../etc/passwd",
    "/web/index.html", "/survey/server.py", "/img/", "/img/0123456789abcdef.png",
])
def test_only_allow_listed_files_are_served(server, study, path: str) -> None:
    host, port = server.server_address[:2]
    connection = http.client.HTTPConnection(host, port, timeout=10)
    connection.request("GET", path)  # sent as written: no client-side normalisation
    response = connection.getresponse()
    assert response.status == 404
    assert b"reliefkit-study" not in response.read()
    connection.close()
    # the images' own files are not reachable under their study paths either
    image = study.sets[0].images[0]
    assert _request(server, "GET", "/" + image.file)[0] == 404


def test_page_and_images_are_served_with_strict_headers(server, study) -> None:
    status, headers, body = _request(server, "GET", "/")
    assert status == 200 and b'<script src="/app.js"' in body
    assert "default-src 'none'" in headers["Content-Security-Policy"]
    assert headers["X-Content-Type-Options"] == "nosniff"
    for path, kind in (("/app.js", "text/javascript"), ("/style.css", "text/css")):
        status, headers, _ = _request(server, "GET", path + "?v=../study.json")
        assert status == 200 and headers["Content-Type"].startswith(kind)
    image = study.sets[0].images[0]
    status, headers, body = _request(server, "GET", f"/img/{image.id}.png")
    assert status == 200 and headers["Content-Type"] == "image/png"
    assert body == (study.path / image.file).read_bytes()
    status, _, body = _request(server, "HEAD", "/")
    assert status == 200 and body == b""


def test_a_restart_loses_nothing_and_the_participant_resumes(study) -> None:
    with SurveyServer(study.path).start() as first_server:
        cookie, state = _join(first_server)
        port = first_server.server_address[1]
        first = state["sets"][0]
        assert _submit(first_server, cookie, {"set": first["id"], "ranks": _ranks(first)})[0] == 201
    assert ResponseStore(study.responses_path, study.uid).count() == 1
    with SurveyServer(study.path, port=port).start() as second_server:
        status, _, body = _request(second_server, "GET", "/api/study", headers={"Cookie": cookie})
        resumed = json.loads(body)
        assert status == 200 and resumed["participant"] == state["participant"]
        assert [s["done"] for s in resumed["sets"]] == [True, False]
        assert _submit(second_server, cookie, {"set": first["id"], "ranks": _ranks(first)})[0] \
            == 409
        assert second_server.store.count() == 1


def test_a_stalled_or_short_body_is_cut_off(study) -> None:
    import socket

    with SurveyServer(study.path, request_timeout=0.5).start() as server:
        cookie, state = _join(server)
        first = state["sets"][0]
        body = json.dumps({"set": first["id"], "ranks": _ranks(first)}).encode()
        head = (f"POST /api/responses HTTP/1.0\r\nHost: 127.0.0.1:{server.server_address[1]}"
                f"\r\nContent-Type: application/json\r\nCookie: {cookie}\r\n"
                f"Content-Length: {len(body)}\r\n\r\n").encode()
        for close_early in (False, True):
            with socket.create_connection(server.server_address[:2], timeout=10) as raw:
                raw.sendall(head + body[:10])
                if close_early:
                    raw.shutdown(socket.SHUT_WR)
                reply = raw.makefile("rb").read()
            # a stalled body is answered 408; a client that gives up mid-body gets no answer
            assert reply.split(b" ")[:2] == [b"HTTP/1.0", b"408"] if not close_early \
                else reply == b""
        assert server.store.count() == 0
        assert _submit(server, cookie, json.loads(body))[0] == 201  # still serving


def test_a_database_fault_is_a_500_and_the_server_carries_on(server, monkeypatch,
                                                             capsys) -> None:
    import sqlite3

    cookie, state = _join(server)
    first = state["sets"][0]

    def broken(*args, **kwargs):
        raise sqlite3.OperationalError("disk I/O error")

    monkeypatch.setattr(server.store, "add_many", broken)
    status, reply = _submit(server, cookie, {"set": first["id"], "ranks": _ranks(first)})
    assert status == 500 and "internal error" in reply["error"]
    assert "disk I/O error" in capsys.readouterr().err
    monkeypatch.undo()
    assert _submit(server, cookie, {"set": first["id"], "ranks": _ranks(first)})[0] == 201
