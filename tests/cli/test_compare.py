import html
import io
import re
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from reliefkit import materials
from reliefkit.cli import main
from reliefkit.cli.compare import DEFAULT_METHODS, run_comparison
from reliefkit.methods import registry
from reliefkit.scene import make_scene

TINY = ["--size", "40x30", "--texture-size", "64"]


def test_compare_writes_the_grid_and_a_self_contained_page(tmp_path, capsys):
    out = tmp_path / "fig5.png"
    assert main(["compare", "--view", "75", "-o", str(out), *TINY]) == 0
    text = capsys.readouterr().out
    for method in DEFAULT_METHODS:
        assert method in text
    with Image.open(out) as grid:
        assert grid.size[0] > grid.size[1] > 100
    page = out.with_suffix(".html").read_text()
    assert page.startswith("<!doctype html>")
    assert not re.search(r'src="(?!data:)', page)  # every image is embedded
    assert page.count("<tr>") == 1 + len(DEFAULT_METHODS)
    assert "Fig. 5a" in page and "Fig. 5b" in page


def test_comparison_errors_are_against_exact():
    material = materials.builtin("bricks", size=64)
    scene = make_scene(70, 30, width=32, height=24)
    comparison = run_comparison(scene, material, ("parallax", "exact", "iterative"), view=70)
    rows = {r["method"]: r for r in comparison.rows()}
    assert rows["exact"]["mean_error"] == 0.0
    assert rows["iterative"]["share_over_1"] > 0.0
    truth = comparison.results[1]
    parallax = comparison.results[0]
    covered = parallax.covered
    expected = material.height.distance_texels(parallax.uv[covered], truth.uv[covered])
    np.testing.assert_allclose(parallax.error[covered], expected)


def test_unregistered_methods_are_skipped_with_a_note(monkeypatch, tmp_path, capsys):
    monkeypatch.delitem(registry._REGISTRY, "iterative_robust")
    out = tmp_path / "c.png"
    assert main(["compare", "--methods", "iterative_robust,iterative,exact", "-o", str(out),
                 *TINY]) == 0
    captured = capsys.readouterr()
    assert "note: method 'iterative_robust' is not registered" in captured.err
    assert "iterative_robust" not in captured.out
    assert out.exists()


def test_parameters_reach_the_methods_that_have_them(tmp_path, capsys):
    out = tmp_path / "c.png"
    assert main(["compare", "--methods", "pom,iterative,exact", "--layers", "4",
                 "--max-iterations", "2", "-o", str(out), *TINY]) == 0
    table = capsys.readouterr().out
    iterative = next(line for line in table.splitlines() if " iterative " in line)
    fetches = float(iterative.split()[6])
    assert fetches <= 2.0


def test_demo_as_make_demo_runs_it(tmp_path, capsys):
    done = subprocess.run([sys.executable, "-m", "reliefkit", "demo", "--size", "48x36",
                           "--texture-size", "64", "--out", str(tmp_path / "demo")],
                          capture_output=True, text=True, timeout=180, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in (tmp_path / "demo").iterdir())
    assert names == ["compare-bricks-45.html", "compare-bricks-45.png",
                     "compare-bricks-80.html", "compare-bricks-80.png"]
    for view in ("45°", "80°"):
        assert done.stdout.count(view) == len(DEFAULT_METHODS)
    # the demo owns its folder: a second run overwrites its own files
    before = (tmp_path / "demo" / "compare-bricks-45.png").read_bytes()
    assert main(["demo", "--size", "32x24", "--texture-size", "32",
                 "--out", str(tmp_path / "demo")]) == 0
    assert (tmp_path / "demo" / "compare-bricks-45.png").read_bytes() != before
    assert "demo finished" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["render", "compare", "materials", "demo"])
def test_every_help_has_an_example(command, capsys):
    with pytest.raises(SystemExit) as done:
        main([command, "--help"])
    assert done.value.code == 0
    assert f"reliefkit {command}" in capsys.readouterr().out.split("example")[1]


def test_without_output_the_grid_is_named_after_the_material_and_view(tmp_path, monkeypatch,
                                                                        capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["compare", "--methods", "parallax,exact", "--view", "70", *TINY]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["compare-bricks-70.html",
                                                          "compare-bricks-70.png"]


def test_the_pages_text_follows_the_methods_shown(tmp_path, capsys):
    out = tmp_path / "c.png"
    assert main(["compare", "--methods", "parallax,iterative,exact", "-o", str(out),
                 *TINY]) == 0
    page = out.with_suffix(".html").read_text()
    for absent in ("offset limiting", "Figure 5", "iterative_robust", "occlusion"):
        assert absent not in page, absent
    for name in ("parallax", "iterative", "exact"):
        assert f"<li><b>{name}</b>: {html.escape(registry.get(name).summary)}" in page
    full = tmp_path / "f.png"
    assert main(["compare", "-o", str(full), *TINY]) == 0
    assert "The paper's Figure 5" in full.with_suffix(".html").read_text()


def test_panels_are_at_the_image_size_asked_for(tmp_path):
    from reliefkit.cli.compare_page import error_rgb, figure_png, layout
    from reliefkit.render.output import quantize

    material = materials.builtin("bricks", size=64)
    scene = make_scene(70, 30, width=120, height=90)
    comparison = run_comparison(scene, material, ("pom", "exact"), view=70, azimuth=30)
    with Image.open(io.BytesIO(figure_png(comparison))) as grid:
        pixels = np.asarray(grid.convert("RGB"))
    boxes = layout(2, 120, 90)
    assert pixels.shape[:2] == (boxes.height, boxes.width)
    for result, (left, top, width, height), (e_left, e_top, _, _) in zip(
            comparison.results, boxes.renders, boxes.errors, strict=True):
        assert (width, height) == (120, 90)
        # one image pixel, one PNG pixel: the panels are the renders themselves
        assert np.array_equal(pixels[top:top + height, left:left + width],
                              quantize(result.image, 8))
        assert np.array_equal(pixels[e_top:e_top + height, e_left:e_left + width],
                              error_rgb(result.error, result.covered))


def test_precomputation_is_timed_apart_from_the_trace(monkeypatch, capsys, tmp_path):
    import dataclasses
    import time

    method = registry.get("cone")

    def slow_prepare(field, **params):  # a precomputation that takes 0.4 s, and says so
        start = time.perf_counter()
        time.sleep(0.4)
        data, report = method.prepare(field, **params)
        return data, dataclasses.replace(report, seconds=time.perf_counter() - start)

    monkeypatch.setitem(registry._REGISTRY, "cone",
                        dataclasses.replace(method, prepare=slow_prepare))
    monkeypatch.setattr(registry, "_PREPARED", {})
    material = materials.builtin("sine", size=32)  # not prepared by any other test here
    scene = make_scene(70, 30, width=24, height=18)
    comparison = run_comparison(scene, material, ("cone", "exact"), view=70)
    row = next(r for r in comparison.rows() if r["method"] == "cone")
    assert row["precompute_s"] >= 0.4
    assert row["seconds"] < 0.4
    out = tmp_path / "c.png"
    assert main(["compare", "--methods", "cone,exact", "-o", str(out), "--material", "sine",
                 "--texture-size", "32", "--size", "24x18"]) == 0
    text = capsys.readouterr().out
    assert "precomp s" in text and "compile s" in text and "trace s" in text
    page = out.with_suffix(".html").read_text()
    assert "<th>precompute (s)</th>" in page


def test_compare_on_the_gl_backend(tmp_path, capsys):
    out = tmp_path / "gl.png"
    assert main(["compare", "--backend", "gl", "--methods", "pom,exact", "-o", str(out),
                 *TINY]) == 0
    rows = {}
    for line in capsys.readouterr().out.splitlines():
        words = line.split()
        if len(words) > 3 and words[1] in ("pom", "exact"):
            rows[words[1]] = float(words[2])
    # gl's exact against the CPU's: float32 against float64, a small fraction of a texel
    assert rows["exact"] < 0.05 and rows["pom"] > rows["exact"]
    assert out.exists() and out.with_suffix(".html").exists()


def test_a_message_shows_while_a_precomputation_runs(monkeypatch, tmp_path, capsys):
    from reliefkit import _progress

    monkeypatch.setattr(registry, "_PREPARED", {})
    shown = []
    real = _progress.status

    def recording(message, **options):
        shown.append(message)
        return real(message, enabled=True)  # stderr is no terminal here: shown as a line

    monkeypatch.setattr(_progress, "status", recording)
    assert main(["compare", "--methods", "cone,pom,exact", "-o", str(tmp_path / "c.png"),
                 *TINY]) == 0
    assert [m.split(":")[0] for m in shown] == ["exact", "cone"]  # pom precomputes nothing
    err = capsys.readouterr().err
    assert "reliefkit: cone: precomputing its data for the 64x64 map" in err
    assert main(["compare", "--methods", "cone,exact", "-o", str(tmp_path / "d.png"),
                 *TINY]) == 0
    assert len(shown) == 2  # built once: the second comparison starts at once
