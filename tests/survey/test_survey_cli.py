"""``reliefkit survey stats|create|serve``: results on stdout, one-line errors with exit 2."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import urllib.error
import urllib.request

import numpy as np
import pytest
from PIL import Image

from reliefkit.cli import main
from reliefkit.survey.stats import kendall_w
from reliefkit.survey.store import ResponseStore
from reliefkit.survey.study import load_study


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["survey", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_stats_of_a_csv(tmp_path, capsys) -> None:
    path = tmp_path / "ranks.csv"
    rows = [[1, 2, 3], [1, 3, 2], [2, 1, 3], [1, 2.5, 2.5]]
    path.write_text("iterative,parallax,pom\n" + "\n".join(",".join(map(str, r)) for r in rows))
    code, out, _ = _run(capsys, "stats", str(path), "--json")
    assert code == 0
    data = json.loads(out)
    expected = kendall_w(rows)
    assert data["w"] == pytest.approx(expected.w) and data["raters"] == 4
    assert data["order"] == ["iterative", "parallax", "pom"]
    assert data["chi2"] == pytest.approx(4 * 2 * expected.w)
    code, out, _ = _run(capsys, "stats", str(path))
    assert code == 0 and "iterative" in out and f"W = {expected.w:.4f}" in out


@pytest.mark.parametrize(("argv", "match"), [
    (["stats", "{tmp}/missing.csv"], "no such file"),
    (["stats", "{tmp}/bad.csv"], "line 3"),
    (["stats", "{tmp}"], "not a study directory"),
    (["create", "--methods", "pom", "--materials", "bricks", "-o", "{tmp}/s"], "at least 2"),
    (["create", "--methods", "pom", "nope", "--materials", "bricks", "-o", "{tmp}/s"],
     "unknown method 'nope'"),
    (["create", "--methods", "pom", "parallax", "--materials", "marble", "-o", "{tmp}/s"],
     "unknown material 'marble'"),
    (["create", "--methods", "pom", "parallax", "--materials", "{tmp}/bad.csv", "-o",
      "{tmp}/s"], "cannot load material"),
    (["stats", "{tmp}/image.png"], "is not a CSV or study file: it holds binary data"),
    (["stats", "{tmp}/latin1.csv"], "is not a CSV or study file: it is not UTF-8 text"),
    (["stats", "{tmp}/notes.txt"], "is not a CSV or study file: line 1 names 1 item"),
    (["serve", "{tmp}", "--token", "x"], "not a study directory"),
    (["create", "--methods", "pom", "parallax", "--materials", "bricks", "--views", "90/0",
      "-o", "{tmp}/s"], r"\[0, 90\)"),
    (["create", "--methods", "pom", "parallax", "--materials", "bricks", "--views", "a/b",
      "-o", "{tmp}/s"], "THETA/PHI"),
    (["create", "--methods", "pom", "parallax", "--materials", "bricks", "--size", "4",
      "-o", "{tmp}/s"], "size"),
    (["create", "--methods", "pom", "parallax", "--materials", "bricks", "-o", "{tmp}"],
     "already exists"),
    (["serve", "{tmp}"], "not a study directory"),
    (["serve", "{tmp}", "--port", "70000"], "--port"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, match: str) -> None:
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n1,zz\n")
    Image.new("RGB", (4, 4)).save(tmp_path / "image.png")
    # a PNG without NUL bytes in reach still fails as text: \x85 starts no UTF-8 sequence
    (tmp_path / "latin1.csv").write_bytes(b"caf\xe9,\x85pom\n1,2\n")
    (tmp_path / "notes.txt").write_text("Notes on the study\nnothing to rank here\n")
    code, out, err = _run(capsys, *[a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("reliefkit: error: ")
    assert re.search(match, err)


def test_stats_of_a_study_file_points_at_its_directory(tmp_path, capsys) -> None:
    from survey_fixtures import make_study

    study = make_study(tmp_path / "s")
    ResponseStore(study.responses_path, study.uid).close()
    for name in ("responses.sqlite", "images/" + study.sets[0].images[0].file.split("/")[1]):
        code, out, err = _run(capsys, "stats", str(study.path / name))
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
        assert "not a CSV or study file" in err and f"give its directory {study.path}" in err


def test_serve_refuses_a_bad_token_and_a_port_in_use(tmp_path, capsys) -> None:
    from survey_fixtures import make_study

    from reliefkit.survey.server import SurveyServer

    study = make_study(tmp_path / "s")
    code, out, err = _run(capsys, "serve", str(study.path), "--token", "no spaces!")
    assert code == 2 and out == "" and err.startswith("reliefkit: error: an access token")
    with SurveyServer(study.path) as taken:
        port = taken.server_address[1]
        code, out, err = _run(capsys, "serve", str(study.path), "--port", str(port))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert err.startswith(f"reliefkit: error: cannot serve on 127.0.0.1:{port}: Address already")


def test_create_with_a_height_map_of_ones_own(tmp_path, capsys) -> None:
    # a 32×32 map of raised squares, mixed with a built-in
    height = np.zeros((32, 32), np.uint8)
    height[4:12, 4:12] = height[20:28, 16:30] = 255
    own = tmp_path / "my.png"
    Image.fromarray(height).save(own)
    code, out, err = _run(capsys, "create", "--methods", "iterative,parallax", "--materials",
                          str(own), "sine", "--size", "24", "-o", str(tmp_path / "s"))
    assert code == 0, err
    assert "2 sets of 2 images" in out
    study = load_study(tmp_path / "s")
    assert [s.meta["material"] for s in study.sets] == [str(own), "sine"]
    assert study.meta["materials"] == [str(own), "sine"]
    assert study.sets[0].meta["scale"] == pytest.approx(0.05)  # a loaded map's default scale
    pixels = {}
    for study_set in study.sets:
        for image in study_set.images:
            with Image.open(study.path / image.file) as png:
                assert png.size == (24, 24)
                pixels[study_set.meta["material"], image.item] = np.asarray(png, np.float64)
    # the squares show: the map's render is not flat, and differs from the built-in's
    assert pixels[str(own), "parallax"].std() > 1.0
    assert np.abs(pixels[str(own), "parallax"] - pixels["sine", "parallax"]).mean() > 1.0


def test_create_renders_every_method_for_every_set(tmp_path, capsys) -> None:
    code, out, err = _run(capsys, "create", "--methods", "iterative,parallax", "--materials",
                          "sine", "--views", "60/0", "70/30", "--size", "24",
                          "-o", str(tmp_path / "s"))
    assert code == 0, err
    assert "2 sets of 2 images" in out
    study = load_study(tmp_path / "s")
    assert study.items == ("iterative", "parallax")
    assert [s.meta["view"] for s in study.sets] == [60.0, 70.0]
    assert study.meta["size"] == 24 and study.meta["backend"] == "cpu"
    pixels = {}
    for image in study.sets[1].images:
        with Image.open(study.path / image.file) as png:
            assert png.size == (24, 24) and png.mode == "RGB"
            pixels[image.item] = png.tobytes()
    # the same scene, two methods: the images differ
    assert pixels["iterative"] != pixels["parallax"]
    # stats of a study without answers is a clear error
    code, _, err = _run(capsys, "stats", str(tmp_path / "s"))
    assert code == 2 and "no responses" in err


def test_serve_prints_its_url_and_stops_on_interrupt(tmp_path) -> None:
    from survey_fixtures import make_study

    study = make_study(tmp_path / "s")
    process = subprocess.Popen(
        [sys.executable, "-m", "reliefkit", "survey", "serve", str(study.path), "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        line = process.stdout.readline()
        assert "serving" in line and "127.0.0.1" in line, process.stderr.read()
        url = line.split(" at ")[1].split()[0]
        with urllib.request.urlopen(url + "api/study", timeout=60) as response:
            assert json.load(response)["title"] == "Test study"
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=60) == 0, process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
        process.stderr.close()


def test_serve_on_a_lab_network_prints_a_link_with_its_token(tmp_path) -> None:
    from survey_fixtures import make_study

    study = make_study(tmp_path / "s")
    process = subprocess.Popen(
        [sys.executable, "-m", "reliefkit", "survey", "serve", str(study.path), "--host",
         "0.0.0.0", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        match = re.search(r" at http://[^:/]+:(\d+)/\?token=([A-Za-z0-9_-]{20}) ", line)
        assert match, line + process.stderr.read()
        port, token = match.groups()
        local = f"http://127.0.0.1:{port}"
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"{local}/api/study", timeout=60)
        assert refused.value.code == 403
        refused.value.close()
        with urllib.request.urlopen(f"{local}/api/study?token={token}", timeout=60) as response:
            assert json.load(response)["title"] == "Test study"
        process.terminate()  # SIGTERM stops it as Ctrl-C does
        assert process.wait(timeout=60) == 0, process.stderr.read()
        assert "stopped" in process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        process.stdout.close()
        process.stderr.close()


def test_stats_of_a_study(tmp_path, capsys) -> None:
    from survey_fixtures import make_study

    from reliefkit.survey.store import ResponseStore

    study = make_study(tmp_path / "s")
    store = ResponseStore(study.responses_path, study.uid)
    for order in [(1, 2, 3), (1, 3, 2), (2, 1, 3)]:
        store.add(store.new_participant(), "set01", dict(zip(study.items, order, strict=True)),
                  [])
    code, out, _ = _run(capsys, "stats", str(study.path))
    assert code == 0
    assert "3 rankings from 3 participant(s)" in out and "W = 0.4444" in out
    assert "set02 (material=noise1, view=60/0): fewer than 2 rankings" in out
    assert "set01 (material=noise0, view=60/0): W = 0.4444" in out
