"""``reliefkit tune`` as a user runs it: tables, JSON, plot, the export (loaded back, compiled),
and bad input (one line, exit 2, nothing written)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from reliefkit import methods as registry
from reliefkit.bake import SIDECAR, load
from reliefkit.cli import main
from reliefkit.evaluate.tune import TUNE_FILE
from reliefkit.shaders import glsl_literal

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "shaders"))
from shader_compilers import compile_export

#: a small, fast run: a built-in at 32², two bands, a few methods, 1024 rays an angle
MAP = ["tune", "bricks", "--texture-size", "32", "--scale", "0.05"]
SMALL = [*MAP, "--angles", "40:70:80",
         "--rays", "1024", "--methods", "parallax,pom", "iterative_robust", "exact",
         "--budget", "0.5,1,2"]


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as stop:  # argparse's own errors
        return stop.code


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One tune with every output, its stdout and stderr and the folder they went to."""
    folder = tmp_path_factory.mktemp("tune")
    argv = [*SMALL, "--json", str(folder / "tune.json"), "--plot", str(folder / "fronts.png"),
            "--export", str(folder / "tuned"), "--target", "glsl330"]
    done = subprocess.run([sys.executable, "-m", "reliefkit", *argv], cwd=folder,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return folder, done.stdout, done.stderr


def test_the_tables_and_the_why_line(run):
    folder, out, err = run
    assert "θ 40–70°" in out and "θ 70–80°" in out and "θ 40–80°" in out
    for column in ("method", "setting", "p95", "block"):
        assert column in out
    why = [line for line in out.splitlines() if line.startswith("pick: ")]
    assert len(why) == 1 and " wins over 40–80° " in why[0]
    report = json.loads((folder / "tune.json").read_text(encoding="utf-8"))
    assert why[0] == f"pick: {report['why']}"
    assert f"wrote {folder / 'tuned'}" in err and "Traceback" not in err
    assert (folder / "fronts.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_same_map_gives_the_same_json(run, tmp_path):
    folder, _, _ = run
    again = tmp_path / "again.json"
    assert main([*SMALL, "--json", str(again)]) == 0
    assert again.read_text(encoding="utf-8") == (folder / "tune.json").read_text(
        encoding="utf-8")


def test_the_export_loads_back_and_its_shader_compiles(run, tmp_path):
    folder, _, _ = run
    report = json.loads((folder / "tune.json").read_text(encoding="utf-8"))
    pick = report["recommendation"]
    baked = load(folder / "tuned")
    method = pick["method"]
    assert baked.methods() == [method] and baked.scale == 0.05
    assert baked.params(method) == pick["params"]
    assert json.loads((folder / "tuned" / TUNE_FILE).read_text(encoding="utf-8")) == report
    sidecar = json.loads((folder / "tuned" / SIDECAR).read_text(encoding="utf-8"))
    for name, value in pick["tuned"].items():  # the sidecar's uniforms carry them
        assert sidecar["methods"][method]["uniforms"][f"u_{name}"] == value
    shader = (folder / "tuned" / f"rk_{method}.glsl").read_text(encoding="ascii")
    compile_export(shader, method, "glsl330", tmp_path)
    spec = registry.get(method)
    literals = ", ".join(glsl_literal(pick["params"][p.name]) for p in spec.params)
    assert f"return rk_{method}(ray, {literals});" in shader  # rk_<method>_defaults
    for name, value in pick["tuned"].items():
        if value != spec.defaults()[name]:
            assert f"// - {name} = {glsl_literal(value)} (reliefkit's default" in shader


def test_a_users_map_with_an_hlsl_export(tmp_path, capsys):
    grey = (np.random.default_rng(3).random((24, 24)) * 65535).astype(np.uint16)
    path = tmp_path / "rock_height.png"
    Image.fromarray(grey).save(path)
    out = tmp_path / "rock"
    assert main(["tune", str(path), "--scale", "0.03", "--angles", "60", "--rays", "512",
                 "--methods", "pom", "exact", "--export", str(out), "--target", "hlsl"]) == 0
    method = load(out).methods()[0]
    compile_export((out / f"rk_{method}.hlsl").read_text(encoding="ascii"), method, "hlsl",
                   tmp_path)
    assert "pick: " in capsys.readouterr().out


@pytest.fixture
def full_folder(tmp_path):
    folder = tmp_path / "full"
    folder.mkdir()
    (folder / "keep.txt").write_text("mine")
    return folder


BAD = [
    (["--angles", "80:30"], "angles"),
    (["--angles", "0:95"], "angles"),
    (["--max-error", "0"], "max_error"),
    (["--share", "1.5"], "share"),
    (["--rays", "4"], "rays"),
    (["--methods", "nosuch"], "unknown method 'nosuch'"),
    (["--methods", "pom", "--budget", "1"], "--budget"),
    (["--budget", "one"], "--budget"),
    (["--budget", "-1"], "budgets"),
    (["--scale", "-1"], "--scale"),
    (["--json", "OUT/x.json"], "does not exist"),
    (["--json", "report.txt"], ".json"),
    (["--plot", "fronts.jpg"], ".png or .svg"),
    (["--export", "FULL"], "not empty"),
    (["--target", "vulkan"], "invalid choice"),
]


@pytest.mark.parametrize("extra, word", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_and_writes_nothing(extra, word, tmp_path, full_folder,
                                                 monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    argv = [*MAP, *[a.replace("FULL", str(full_folder)) for a in extra]]
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error:" in err and word in err, err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_a_missing_map_is_one_line(tmp_path, capsys):
    assert _exit_code(["tune", str(tmp_path / "nothing.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("reliefkit: error: ") and err.count("\n") == 1
