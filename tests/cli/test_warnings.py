"""What the command line says besides errors: one line per warning or note, once each, exit 0;
a closed output pipe ends a command quietly."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from reliefkit.cli import BROKEN_PIPE, main

TINY = ["--size", "16x12", "--texture-size", "32"]


def _lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


@pytest.mark.parametrize(("command", "code"), [
    (["methods", "--json"], BROKEN_PIPE), (["methods"], BROKEN_PIPE),
    (["ops", "--json"], BROKEN_PIPE), (["materials"], BROKEN_PIPE),
    (["render", "--help"], 0),  # argparse itself ignores a failed write of its help
])
def test_a_closed_pipe_ends_the_command_quietly(command, code):
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written: every write fails
    try:
        done = subprocess.run([sys.executable, "-m", "reliefkit", *command], stdout=write,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert done.returncode == code, done.stderr
    assert done.stderr == ""


@pytest.mark.parametrize(("argv", "words"), [
    (["--scale", "50"], "--scale 50 is a relief deeper than"),
    (["--lights", "dir:120,0"], "light dir:120,0 is below the surface's horizon"),
    (["--lights", "point:0,0,-1"], "light point:0,0,-1 is below the surface's horizon"),
])
def test_settings_that_give_noise_or_no_light_warn_and_render(tmp_path, capsys, argv, words):
    out = tmp_path / "x.npy"
    assert main(["render", *TINY, "-o", str(out), *argv]) == 0
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith("reliefkit: warning: ") and words in err[0], err
    assert out.exists()


def test_a_light_above_the_horizon_says_nothing(tmp_path, capsys):
    assert main(["render", *TINY, "-o", str(tmp_path / "x.npy"), "--lights", "dir:80,0",
                 "--scale", "0.5"]) == 0
    assert capsys.readouterr().err == ""


def test_a_light_below_the_horizon_leaves_only_the_ambient_term(tmp_path, capsys):
    lit, dark = tmp_path / "lit.npy", tmp_path / "dark.npy"
    assert main(["render", *TINY, "-o", str(lit), "--lights", "dir:30,0"]) == 0
    assert main(["render", *TINY, "-o", str(dark), "--lights", "dir:120,0"]) == 0
    assert np.load(dark).mean() < 0.5 * np.load(lit).mean()


def test_an_old_material_name_works_with_one_deprecation_line(tmp_path, capsys):
    out = tmp_path / "g.npy"
    assert main(["render", *TINY, "--material", "gravel", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    err = _lines(captured.err)
    assert err == ["reliefkit: warning: material 'gravel' is now called 'gravel_photo' (the old "
                   "name will be removed)"]
    assert "on gravel_photo" in captured.out
    new = tmp_path / "new.npy"
    assert main(["render", *TINY, "--material", "gravel_photo", "-o", str(new)]) == 0
    assert capsys.readouterr().err == ""
    assert np.array_equal(np.load(out), np.load(new))


def test_a_warning_from_the_library_is_one_line_once(capsys):
    from reliefkit.cli import _one_line_warnings

    with _one_line_warnings():
        for _ in range(3):
            warnings.warn("first line\nsecond line", UserWarning, stacklevel=1)
    assert capsys.readouterr().err == "reliefkit: warning: first line second line\n"
