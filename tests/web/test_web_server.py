"""The page's server over HTTP: its routes, bakes of uploads, and refusals of bad requests."""

from __future__ import annotations

import io
import json
import urllib.error
import urllib.request

import numpy as np
import pytest
from PIL import Image

from reliefkit.bake import shader_methods
from reliefkit.cli import main
from reliefkit.web import server as web


def _get(url: str) -> tuple[int, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=30) as answer:
            return answer.status, answer.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def _post(url: str, body: bytes, name: str) -> tuple[int, dict]:
    request = urllib.request.Request(url, data=body, method="POST",
                                     headers={"X-Filename": name})
    try:
        with urllib.request.urlopen(request, timeout=120) as answer:
            return answer.status, json.loads(answer.read())
    except urllib.error.HTTPError as error:
        return error.code, json.loads(error.read())


@pytest.fixture(scope="module")
def running():
    field = web.ReliefServer("tiles", methods=["pom", "cone"]).start()
    yield field
    field.stop()


def test_routes(running):
    status, body = _get(running.url)
    assert status == 200 and b'type="importmap"' in body
    status, body = _get(running.url + "api/methods")
    info = json.loads(body)
    assert [m["name"] for m in info["methods"]] == ["pom", "cone"]
    assert info["first"]["url"] == "/bakes/0/" and info["first"]["source"] == "tiles"
    status, body = _get(running.url + "module/pom.js")
    assert status == 200 and b"export async function loadBaked" in body
    status, body = _get(running.url + "bakes/0/reliefkit-bake.json")
    assert status == 200 and json.loads(body)["format"] == "reliefkit-bake"
    status, _ = _get(running.url + "node_modules/three/build/three.module.js")
    assert status == 200


@pytest.mark.parametrize("path", ["module/exact.js", "node_modules/left-pad/index.js",
                                  "static/../server.py", "bakes/9/height.png",
                                  "bakes/0/../../etc/passwd", "nowhere"])
def test_what_is_not_served_is_a_404(running, path):
    status, body = _get(running.url + path)
    assert status == 404 and "\n" not in json.loads(body)["error"]


def test_an_upload_is_baked_and_served(running):
    image = io.BytesIO()
    Image.fromarray((np.random.default_rng(0).random((12, 10)) * 255).astype(np.uint8)) \
        .save(image, "PNG")
    status, info = _post(running.url + "api/bake?scale=0.03", image.getvalue(), "my.png")
    assert status == 200 and info["size"] == [10, 12] and info["scale"] == 0.03
    status, body = _get(running.url + info["url"].lstrip("/") + "reliefkit-bake.json")
    assert json.loads(body)["methods"]["cone"]["textures"]


@pytest.mark.parametrize("body, query, message", [
    (b"plain text", "", "my.png: not an image"),
    (b"", "", "the upload is empty"),
    (None, "?scale=-2", "scale must be a positive"),
    (None, "?scale=abc", "could not convert"),
])
def test_a_bad_upload_is_a_400_with_one_line(running, body, query, message):
    if body is None:
        image = io.BytesIO()
        Image.fromarray(np.zeros((4, 4), np.uint8)).save(image, "PNG")
        body = image.getvalue()
    status, answer = _post(running.url + "api/bake" + query, body, "my.png")
    assert status == 400 and message in answer["error"] and "\n" not in answer["error"]
    assert "reliefkit-web-" not in answer["error"]  # no server paths


def test_without_three_installed_the_command_says_what_to_run(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("RELIEFKIT_NODE_MODULES", str(tmp_path))
    assert main(["web", "tiles", "--texture-size", "8"]) == 2
    err = capsys.readouterr().err
    assert "three.js is not installed: run `make setup`" in err and err.count("\n") == 1


def test_web_refuses_bad_options(capsys):
    assert main(["web", "--port", "70000"]) == 2
    assert "--port must lie in" in capsys.readouterr().err
    assert main(["web", "no-such-map.png"]) == 2
    assert "nor an existing file" in capsys.readouterr().err


def test_every_shader_method_is_served_by_default():
    assert [m["name"] for m in web.methods_info()] == shader_methods()
