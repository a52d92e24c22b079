"""The command line on curved surfaces and meshes: render, compare, and bad mesh files."""

import sys
from pathlib import Path

import numpy as np
from PIL import Image

from reliefkit.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scene"))
from mesh_cases import quad, sphere_mesh, write_obj

TINY = ["--size", "32x24", "--texture-size", "32"]


def test_compare_on_a_sphere_measures_against_the_curved_truth(tmp_path, capsys):
    out = tmp_path / "sphere.png"
    code = main(["compare", "--surface", "sphere", "--reference-plane", "top", "--methods",
                 "pom,iterative_robust,exact", "--silhouettes", "true", "-o", str(out), *TINY])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "curved_truth" in captured.out and "silhouette err" in captured.out
    assert "exact does not support silhouettes (the flat ground truth)" in captured.err
    assert "iterative_robust does not support" not in captured.err
    page = out.with_suffix(".html").read_text()
    assert "silhouette error" in page and page.count("<tr>") == 1 + 4
    with Image.open(out) as grid:
        assert grid.size[0] > grid.size[1]


def test_render_a_mesh_file_with_silhouettes(tmp_path, capsys):
    positions, faces, uvs = sphere_mesh(lon=32, lat=16)
    mesh = write_obj(tmp_path / "ball.obj", positions, faces, uvs)
    out = tmp_path / "ball.npy"
    assert main(["render", "--surface", str(mesh), "--method", "relief", "--silhouettes",
                 "true", "--reference-plane", "top", "--error", "-o", str(out), *TINY]) == 0
    image = np.load(out)
    assert image.shape == (24, 32, 3)
    assert "mean error" in capsys.readouterr().out


def test_a_mesh_without_uvs_is_one_line(tmp_path, capsys):
    positions, faces, _ = quad()
    mesh = write_obj(tmp_path / "bare.obj", positions, faces)
    code = main(["render", "--surface", str(mesh), "-o", str(tmp_path / "x.png"), *TINY])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "no texture coordinates" in err
    assert not (tmp_path / "x.png").exists()


def test_a_degenerate_mesh_warns_and_renders(tmp_path, capsys):
    positions, faces, uvs = quad()
    faces = np.concatenate([faces, [[0, 0, 1]]])  # a triangle with a repeated vertex
    mesh = write_obj(tmp_path / "chipped.obj", positions, faces, uvs)
    out = tmp_path / "chipped.png"
    code = main(["render", "--surface", str(mesh), "--view", "20", "-o", str(out), *TINY])
    err = capsys.readouterr().err
    assert code == 0
    assert "reliefkit: warning:" in err and "dropped 1 of 3 triangles" in err
    assert out.exists()


def test_unknown_surfaces_are_errors(tmp_path, capsys):
    assert main(["render", "--surface", "cube", "-o", str(tmp_path / "x.png"), *TINY]) == 2
    assert "neither a built-in" in capsys.readouterr().err
    assert main(["render", "--surface", str(tmp_path / "gone.obj"), "-o",
                 str(tmp_path / "x.png"), *TINY]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["render", "--method", "exact", "--surface", "sphere", "--silhouettes", "true",
                 "-o", str(tmp_path / "x.png"), *TINY]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not support silhouettes" in err


def test_iterative_robust_silhouettes_default_on_a_sphere(tmp_path, capsys):
    def left_the_volume(*extra):
        out = tmp_path / f"ball{len(extra)}.png"
        assert main(["render", "--surface", "sphere", "--method", "iterative_robust",
                     "--reference-plane", "bottom", "--aovs", "-o", str(out), *extra,
                     "--size", "64x48", "--texture-size", "32"]) == 0
        t = np.load(out.with_suffix(".t.npy"))
        valid = np.load(out.with_suffix(".valid.npy"))
        return int(np.count_nonzero(np.isfinite(t) & ~valid))

    assert left_the_volume() > 0  # on by default: rays near the outline miss
    assert left_the_volume("--silhouettes", "false") == 0
    capsys.readouterr()
