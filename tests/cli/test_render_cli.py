import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from reliefkit.cli import main

SMALL = ["--size", "32x24", "--texture-size", "64"]


def test_render_as_a_user_runs_it(tmp_path):
    out = tmp_path / "out.png"
    done = subprocess.run(
        [sys.executable, "-m", "reliefkit", "render", "--material", "bricks", "--method",
         "iterative", "--view", "75", "--azimuth", "30", "-o", str(out), *SMALL],
        capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "wrote" in done.stdout and "iterative on bricks" in done.stdout
    with Image.open(out) as image:
        assert image.size == (32, 24) and image.mode == "RGB"


def test_render_writes_aovs_and_reports_error(tmp_path, capsys):
    out = tmp_path / "r.png"
    code = main(["render", "--method", "pom", "--layers", "16", "--error", "--aovs",
                 "--shadows", "soft", "--bits", "16", "-o", str(out), *SMALL])
    assert code == 0
    text = capsys.readouterr().out
    assert "mean error" in text and "AOVs" in text
    names = sorted(p.name for p in tmp_path.iterdir())
    for aov in ("uv", "depth", "fetches", "iterations", "converged", "error", "shadow_fetches"):
        assert f"r.{aov}.npy" in names
    fetches = np.load(tmp_path / "r.fetches.npy")
    assert fetches.shape == (24, 32) and fetches.max() > 0
    assert np.load(tmp_path / "r.uv.npy").shape == (24, 32, 2)


def test_param_flag_and_param_option_agree(tmp_path, capsys):
    a, b = tmp_path / "a.npy", tmp_path / "b.npy"
    assert main(["render", "--method", "iterative", "--max-iterations", "3", "-o", str(a),
                 *SMALL]) == 0
    assert main(["render", "--method", "iterative", "--param", "max_iterations=3", "-o", str(b),
                 *SMALL]) == 0
    assert np.array_equal(np.load(a), np.load(b))
    assert main(["render", "--method", "iterative", "-o", str(tmp_path / "c.npy"), *SMALL]) == 0
    assert not np.array_equal(np.load(a), np.load(tmp_path / "c.npy"))


def test_every_option_of_the_scene(tmp_path, capsys):
    out = tmp_path / "c.png"
    code = main(["render", "--method", "exact", "--surface", "cylinder", "--borders",
                 "--reference-plane", "top", "--scale", "0.04", "--lights", "dir:30,40,1.5",
                 "point:0,0,2,3,ffddaa", "--shadows", "hard", "--fov", "50", "--distance", "2",
                 "--tiling", "3", "--samples", "3", "-o", str(out), *SMALL])
    assert code == 0
    assert "exact on bricks, s=0.04, top plane" in capsys.readouterr().out


def test_an_existing_aov_is_not_overwritten_without_force(tmp_path, capsys):
    (tmp_path / "r.depth.npy").write_bytes(b"keep")
    assert main(["render", "--aovs", "-o", str(tmp_path / "r.png"), *SMALL]) == 2
    assert "r.depth.npy" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.depth.npy"]


def test_force_overwrites(tmp_path, capsys):
    out = tmp_path / "o.png"
    out.write_bytes(b"old")
    assert main(["render", "-o", str(out), *SMALL]) == 2
    assert out.read_bytes() == b"old"
    assert main(["render", "-o", str(out), "--force", *SMALL]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_a_folder_of_maps_renders_with_its_albedo(tmp_path, capsys):
    rng = np.random.default_rng(2)
    folder = tmp_path / "rock"
    folder.mkdir()
    Image.fromarray((rng.random((32, 32)) * 255).astype(np.uint8)).save(folder / "rock_height.png")
    Image.fromarray(np.full((32, 32, 3), (200, 40, 40), np.uint8)).save(folder / "rock_albedo.png")
    out = tmp_path / "rock.npy"
    assert main(["render", "--material", str(folder), "--method", "exact", "-o", str(out),
                 "--size", "24x16"]) == 0
    image = np.load(out)
    shown = image[image.sum(axis=-1) > 0.2]
    assert shown.size and np.all(shown[:, 0] > 2 * shown[:, 1])  # the red albedo was read


def test_exr_keeps_the_linear_image_and_jpeg_is_its_srgb(tmp_path, capsys):
    from reliefkit.render.output import load_exr, quantize

    linear, exr, jpeg = tmp_path / "a.npy", tmp_path / "a.exr", tmp_path / "a.jpg"
    for out in (linear, exr, jpeg):
        assert main(["render", "--method", "pom", "-o", str(out), *SMALL]) == 0
    image = np.load(linear)
    assert exr.read_bytes()[:4] == b"\x76\x2f\x31\x01"  # the OpenEXR magic number
    assert np.array_equal(load_exr(exr), image)  # float32, lossless
    with Image.open(jpeg) as stored:
        assert stored.format == "JPEG" and stored.size == (32, 24)
        decoded = np.asarray(stored.convert("RGB")).astype(int)
    assert np.abs(decoded - quantize(image, 8).astype(int)).mean() < 5  # lossy, but the same


def test_without_output_the_image_is_named_after_what_it_shows(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--method", "pom", "--view", "70", *SMALL]) == 0
    assert (tmp_path / "render-bricks-pom-70.png").exists()
    assert "wrote render-bricks-pom-70.png" in capsys.readouterr().out
    assert main(["render", "--method", "pom", "--view", "70", *SMALL]) == 2  # never overwritten
    assert "--force" in capsys.readouterr().err


def test_albedo_and_normal_map_flags_replace_the_materials_maps(tmp_path, capsys):
    from reliefkit import materials
    from reliefkit.materials import io
    from reliefkit.render import render
    from reliefkit.scene import make_scene

    rng = np.random.default_rng(5)
    albedo = np.clip(rng.random((16, 16, 3)), 0.05, 0.95).astype(np.float32)
    io.save_image(tmp_path / "colour.png", albedo, bits=16)
    flat = np.zeros((8, 8, 3), np.float32)
    flat[..., 2] = 1.0
    io.save_normal_map(tmp_path / "flat_normal.png", flat, bits=16)
    out = tmp_path / "mapped.npy"
    assert main(["render", "--method", "exact", "--albedo", str(tmp_path / "colour.png"),
                 "--normal-map", str(tmp_path / "flat_normal.png"), "-o", str(out),
                 *SMALL]) == 0
    bricks = materials.builtin("bricks", size=64)
    expected = materials.Material(
        "bricks", bricks.height, io.load_image_rgb(tmp_path / "colour.png"),
        io.load_normal_map(tmp_path / "flat_normal.png"), default_scale=bricks.default_scale)
    want = render(make_scene(60, 30, width=32, height=24), expected, "exact").image
    assert np.array_equal(np.load(out), want)
    plain = render(make_scene(60, 30, width=32, height=24), bricks, "exact").image
    assert not np.allclose(want, plain)


@pytest.mark.parametrize(("flag", "word"), [("--albedo", "--albedo"),
                                            ("--normal-map", "--normal-map")])
def test_a_missing_map_file_is_one_line(tmp_path, capsys, flag, word):
    assert main(["render", flag, str(tmp_path / "nope.png"), "-o", str(tmp_path / "x.png"),
                 *SMALL]) == 2
    err = capsys.readouterr().err.strip()
    assert word in err and "\n" not in err
    assert not (tmp_path / "x.png").exists()
