"""``reliefkit bake`` and ``export-shader --target threejs`` as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from reliefkit.bake import SIDECAR, load
from reliefkit.cli import main


@pytest.fixture
def height_png(tmp_path):
    grey = (np.random.default_rng(0).random((24, 20)) * 65535).astype(np.uint16)
    path = tmp_path / "rock_height.png"
    Image.fromarray(grey).save(path)
    return path, grey


def test_bake_writes_the_folder_and_says_where(tmp_path, height_png, capsys):
    path, grey = height_png
    out = tmp_path / "baked"
    assert main(["bake", str(path), "-o", str(out), "--scale", "0.04", "--method", "pom",
                 "--method", "cone", "--n-max", "24"]) == 0
    assert f"wrote {out}" in capsys.readouterr().err
    baked = load(out)
    assert baked.methods() == ["pom", "cone"] and baked.scale == 0.04
    assert baked.params("pom")["n_max"] == 24
    # the file's top row is the highest v: the loaded field is the image flipped, to the bit
    assert np.array_equal(np.rint(baked.field.heights * 65535).astype(np.uint16), grey[::-1])


def test_bake_a_built_in_material_with_directx_normals(tmp_path):
    out = tmp_path / "tiles"
    assert main(["bake", "tiles", "--texture-size", "16", "-o", str(out), "--method",
                 "iterative", "--normal-convention", "directx", "--reference-plane",
                 "top"]) == 0
    sidecar = json.loads((out / SIDECAR).read_text())
    assert sidecar["normal_map"]["file"] == "normal_dx.png"
    assert sidecar["reference_plane"] == "top" and (out / "albedo.png").is_file()


@pytest.mark.parametrize("args, message", [
    (["missing.png"], "nor an existing file or folder"),
    (["notimage.png"], "cannot load"),
    (["rock_height.png", "--scale", "-1"], "--scale must be positive"),
    (["rock_height.png", "--param", "nope=1", "--method", "pom"], "no method among pom"),
    (["rock_height.png", "--method", "pom", "--n-max", "0"], "n_max"),
    (["rock_height.png", "--texture-size", "1"], None),
    (["bricks", "--texture-size", "1"], "--texture-size must lie in"),
])
def test_bad_input_is_one_line_and_exit_2_with_nothing_written(tmp_path, height_png, capsys,
                                                               monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notimage.png").write_bytes(b"this is not a PNG")
    before = sorted(p.name for p in tmp_path.iterdir())
    code = main(["bake", *args, "-o", "out"])
    err = capsys.readouterr().err
    if message is None:  # a size that only applies to built-ins is ignored for a file
        assert code == 0
        return
    assert code == 2, err
    assert err.startswith("reliefkit: error: ") and err.count("\n") == 1 and message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_non_empty_output_is_kept_unless_forced(tmp_path, height_png, capsys):
    path, _ = height_png
    out = tmp_path / "baked"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["bake", str(path), "-o", str(out), "--method", "pom"]) == 2
    assert "not empty (use --force" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert main(["bake", str(path), "-o", str(out), "--method", "pom", "--force"]) == 0
    assert (out / SIDECAR).is_file()


def test_an_unknown_method_is_refused_by_the_parser(tmp_path, height_png, capsys):
    path, _ = height_png
    with pytest.raises(SystemExit) as stop:
        main(["bake", str(path), "-o", str(tmp_path / "x"), "--method", "nope"])
    assert stop.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_bake_as_a_process_exits_2_without_a_traceback(tmp_path):
    run = subprocess.run([sys.executable, "-m", "reliefkit", "bake",
                          str(tmp_path / "none.png"), "-o", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.count("\n") == 1


@pytest.mark.parametrize("method", ["pom", "iterative_robust"])
def test_export_threejs_writes_a_module_node_accepts(tmp_path, method):
    out = tmp_path / f"{method}.mjs"
    assert main(["export-shader", "--method", method, "--target", "threejs", "-o",
                 str(out)]) == 0
    text = out.read_text()
    assert text.isascii()
    assert f'"name": "{method}"' in text and "export function addRelief" in text
    assert f"RkHit rk_{method}(RkRay ray" in text  # reliefkit's own GLSL, not a copy
    check = subprocess.run(["node", "--check", str(out)], capture_output=True, text=True,
                           timeout=60)
    assert check.returncode == 0, check.stderr


def test_export_threejs_refuses_depth_map(capsys):
    assert main(["export-shader", "--method", "pom", "--target", "threejs", "--depth-map"]) == 2
    assert "reliefkit bake --depth-map" in capsys.readouterr().err
