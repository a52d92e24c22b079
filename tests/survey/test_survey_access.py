"""The server's edges: deep JSON, page views that must not write, origins under loopback aliases,
the access token of a study served to a network, and databases of the first schema."""

from __future__ import annotations

import json
import sqlite3

import pytest
from survey_fixtures import join, ranks_of, request, submit

from reliefkit.survey.server import SurveyServer
from reliefkit.survey.store import ResponseStore

DEEP_BODIES = [
    ("[" * 6000 + "]" * 6000).encode(),
    ('{"a": ' * 2000 + "1" + "}" * 2000).encode(),
    ('{"set": "set01", "ranks": ' + '{"a": ' * 2000 + "1" + "}" * 2001).encode(),
]


@pytest.fixture
def server(study):
    with SurveyServer(study.path).start() as running:
        yield running


@pytest.mark.parametrize("body", DEEP_BODIES, ids=["arrays", "objects", "inside-ranks"])
def test_deeply_nested_json_is_a_400_with_a_cookie_and_a_403_without(server, body,
                                                                     capsys) -> None:
    cookie, state = join(server)
    status, reply = submit(server, cookie, body)
    assert status == 400 and "nested deeper" in reply["error"]
    # without a participant the body is never read, let alone decoded
    assert submit(server, "rk_x=1", body)[0] == 403
    assert capsys.readouterr().err == ""  # no internal error was logged
    first = state["sets"][0]
    assert submit(server, cookie, {"set": first["id"], "ranks": ranks_of(first)})[0] == 201
    assert server.store.count() == 1


def test_page_views_write_nothing_until_the_first_answer(server, study) -> None:
    for method in ("GET", "HEAD"):
        for _ in range(25):  # a crawler, or a reload loop without cookies
            status, headers, _ = request(server, method, "/api/study")
            assert status == 200 and headers["Set-Cookie"].startswith(server.cookie_name)
        for path in ("/", "/app.js"):
            assert request(server, method, path)[0] == 200
    assert server.store.participant_count() == 0 and server.store.count() == 0
    cookie, state = join(server)
    again = json.loads(request(server, "GET", "/api/study", headers={"Cookie": cookie})[2])
    assert again == state  # the unrecorded participant keeps their order
    assert server.store.participant_count() == 0
    first = state["sets"][0]
    status, reply = submit(server, cookie, {"set": first["id"], "ranks": ranks_of(first)})
    assert (status, reply["remaining"]) == (201, 1)
    assert server.store.participant_count() == 1
    [response] = server.store.responses()
    assert response.participant == state["participant"]
    state = json.loads(request(server, "GET", "/api/study", headers={"Cookie": cookie})[2])
    assert state["answered"] == 1 and server.store.participant_count() == 1


def test_origin_may_be_any_loopback_alias_of_the_served_port(server) -> None:
    port = server.server_address[1]
    cookie, state = join(server)
    for number, origin in enumerate([f"http://localhost:{port}", f"http://[::1]:{port}",
                                     f"http://127.0.0.1:{port}"]):
        study_set = state["sets"][number % 2]
        status, reply = submit(server, cookie if number < 2 else join(server)[0],
                               {"set": study_set["id"], "ranks": ranks_of(study_set)},
                               Origin=origin)
        assert status == 201, (origin, reply)
    for origin in (f"http://localhost:{port + 1}", "http://evil.example",
                   f"http://evil.example:{port}", f"https://127.0.0.1:{port}", "null"):
        assert submit(server, cookie, {"set": "set01", "ranks": {}}, Origin=origin) \
            == (403, {"error": "cross-origin submissions are refused"}), origin
    # the same alias through the Host header: the page opened as http://localhost:PORT
    other, state = join(server, Host=f"localhost:{port}")
    first = state["sets"][0]
    assert submit(server, other, {"set": first["id"], "ranks": ranks_of(first)},
                  Host=f"localhost:{port}", Origin=f"http://127.0.0.1:{port}")[0] == 201
    assert server.store.count() == 4


def test_an_access_token_guards_every_request(study) -> None:
    token = "lab-2024_rank"
    with SurveyServer(study.path, token=token).start() as server:
        assert server.url.endswith(f"/?token={token}")
        image = f"/img/{study.sets[0].images[0].id}.png"
        for path in ("/", "/app.js", "/api/study", image, f"/?token={token}x", "/?token="):
            status, _, body = request(server, "GET", path)
            assert status == 403 and b"access token" in body, path
        assert request(server, "POST", "/api/responses", b"{}",
                       {"Content-Type": "application/json"})[0] == 403
        status, headers, body = request(server, "GET", f"/?token={token}")
        assert status == 200 and b"<script" in body
        [access] = [c.split(";")[0] for c in headers.get_all("Set-Cookie")]
        assert access == f"{server.access_cookie}={token}"
        assert "HttpOnly" in headers["Set-Cookie"] and "SameSite=Strict" in headers["Set-Cookie"]
        # the page's own requests carry no token: the cookie lets them in
        for path in ("/app.js", image):
            assert request(server, "GET", path, headers={"Cookie": access})[0] == 200
        assert request(server, "GET", image,
                       headers={"Cookie": f"{server.access_cookie}=wrong-token"})[0] == 403
        cookie, state = join(server, Cookie=access)
        first = state["sets"][0]
        payload = {"set": first["id"], "ranks": ranks_of(first)}
        assert submit(server, cookie, payload)[0] == 403
        assert submit(server, f"{cookie}; {access}", payload)[0] == 201
        assert server.store.count() == 1
    with pytest.raises(ValueError, match="access token"):
        SurveyServer(study.path, token="short")


def test_serving_beyond_loopback_requires_a_token_that_outlives_a_restart(study) -> None:
    with SurveyServer(study.path, host="0.0.0.0").start() as server:
        token = server.access_token
        assert token and server.url.endswith(f"/?token={token}")
        assert server.allowed_hosts is None
        assert request(server, "GET", "/api/study")[0] == 403
        status, _, body = request(server, "GET", f"/api/study?token={token}")
        assert status == 200 and json.loads(body)["title"] == "Test study"
    with SurveyServer(study.path, host="0.0.0.0") as again:
        assert again.access_token == token  # the link participants hold still works
    with SurveyServer(study.path, host="0.0.0.0", token="chosen-token") as chosen:
        assert chosen.access_token == "chosen-token"
    with SurveyServer(study.path) as local:
        assert local.access_token is None and "token" not in local.url


def test_a_first_schema_database_is_upgraded_and_its_participants_resume(study) -> None:
    store = ResponseStore(study.responses_path, study.uid)
    legacy = store.new_participant()  # recorded when issued, unsigned: the first schema's way
    store.add(legacy, "set01", {"iterative": 1, "parallax": 2, "pom": 3}, [])
    store.close()
    with sqlite3.connect(study.responses_path) as db:
        db.execute("DROP TABLE secrets")
        db.execute("PRAGMA user_version = 1")
    db.close()
    with SurveyServer(study.path).start() as server:
        cookie = f"{server.cookie_name}={legacy}"
        status, _, body = request(server, "GET", "/api/study", headers={"Cookie": cookie})
        state = json.loads(body)
        assert status == 200 and state["participant"] == legacy and state["answered"] == 1
        second = next(s for s in state["sets"] if not s["done"])
        assert submit(server, cookie, {"set": second["id"], "ranks": ranks_of(second)})[0] == 201
        # an unsigned id that was never stored is nobody
        assert submit(server, f"{server.cookie_name}={'x' * 24}",
                      {"set": second["id"], "ranks": ranks_of(second)})[0] == 403
    with sqlite3.connect(study.responses_path) as db:
        assert db.execute("PRAGMA user_version").fetchone()[0] == 2
    db.close()
    assert ResponseStore(study.responses_path, study.uid).count() == 2


def test_connections_are_kept_alive_and_oversized_headers_refused(server, study,
                                                                 capsys) -> None:
    import http.client

    host, port = server.server_address
    connection = http.client.HTTPConnection(host, port, timeout=10)
    try:
        sockets = set()
        image = f"/img/{study.sets[0].images[0].id}.png"
        for path in ("/", "/app.js", "/api/study", image, "/missing"):
            connection.request("GET", path)
            response = connection.getresponse()
            response.read()
            assert response.status == (404 if path == "/missing" else 200)
            assert response.version == 11 and response.getheader("Connection") != "close"
            sockets.add(id(connection.sock))
        assert len(sockets) == 1  # one connection served them all
    finally:
        connection.close()
    assert request(server, "GET", "/api/study", headers={"X-Pad": "x" * 20_000})[0] == 400
    many = {f"X-Header-{k}": "x" for k in range(200)}
    assert request(server, "GET", "/api/study", headers=many)[0] == 400
    assert request(server, "GET", "/api/study")[0] == 200
    # a malformed request is the client's fault: no traceback in the server's terminal
    assert "Traceback" not in capsys.readouterr().err
