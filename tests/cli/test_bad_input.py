"""Every user error: one clear line on stderr, exit code 2, no traceback, no partial output.

Most cases call ``reliefkit.cli.main`` in-process (fast); a few run ``python -m reliefkit`` as a
user would, to see the real process's exit code and stderr.
"""

import os
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest
from PIL import Image

from reliefkit.cli import main
from reliefkit.render.output import encode_png

TINY = ["--size", "16x12", "--texture-size", "32"]


def _png_claiming(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width``×``height`` (the pixel data is a 1×1 image's)."""
    data = bytearray(encode_png(np.zeros((1, 1, 3), np.uint8)))
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    data[16:29] = header
    data[29:33] = struct.pack(">I", zlib.crc32(b"IHDR" + header) & 0xFFFFFFFF)
    return bytes(data)


@pytest.fixture
def inputs(tmp_path):
    """Broken and odd input files in tmp_path/in; outputs go to tmp_path/out."""
    folder = tmp_path / "in"
    folder.mkdir()
    rng = np.random.default_rng(0)
    grey = (rng.random((16, 16)) * 255).astype(np.uint8)
    Image.fromarray(grey).save(folder / "height.png")
    good = (folder / "height.png").read_bytes()
    (folder / "truncated.png").write_bytes(good[: len(good) // 2])
    (folder / "notes.png").write_text("this is not an image")
    (folder / "empty.png").write_bytes(_png_claiming(0, 0))
    (folder / "huge.png").write_bytes(_png_claiming(100_000, 100_000))
    Image.fromarray(np.zeros((1, 1), np.uint8)).save(folder / "one.png")
    nan = rng.random((8, 8))
    nan[3, 4] = np.nan
    np.save(folder / "nan.npy", nan)
    (folder / "no-maps").mkdir()
    (folder / "no-maps" / "readme.txt").write_text("nothing here")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "exists.png").write_bytes(b"keep me")
    (tmp_path / "a-file").write_text("not a folder")
    return tmp_path


def _run(argv):
    """``main(argv)``'s exit code; argparse's own errors leave through SystemExit."""
    try:
        return main(argv)
    except SystemExit as exit_:
        return exit_.code


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


CASES = [
    # (extra argv for `render`, a word the message must contain)
    (["--material", "{in}/missing.png"], "neither a built-in"),
    (["--material", "{in}/notes.png"], "not an image"),
    (["--material", "{in}/truncated.png"], "truncated"),
    (["--material", "{in}/empty.png"], "empty"),
    (["--material", "{in}/one.png"], "at least 2x2"),
    (["--material", "{in}/huge.png"], "larger than the limit"),
    (["--material", "{in}/nan.npy"], "NaN"),
    (["--material", "{in}/no-maps"], "height"),
    (["--material", "marble"], "bricks"),  # the list of valid names
    (["--method", "raymarch"], "valid: flat, normal"),
    (["--method", "iterative", "--layers", "8"], "no parameter 'layers'"),
    (["--method", "pom", "--param", "bogus=1"], "no parameter 'bogus'"),
    (["--param", "max_iterations"], "NAME=VALUE"),
    (["--max-iterations", "many"], "max_iterations"),
    (["--max-iterations", "0"], "max_iterations"),
    (["--scale", "-0.1"], "scale"),
    (["--scale", "0"], "scale"),
    (["--scale", "nan"], "scale"),
    (["--view", "90"], "view angle"),
    (["--view", "120"], "view angle"),
    (["--view", "steep"], "invalid float"),
    (["--size", "0x10"], "width"),
    (["--size", "100000x100000"], "8192"),
    (["--size", "8000x8000"], "over the limit"),
    (["--size", "big"], "WxH"),
    (["--texture-size", "0"], "--texture-size"),
    (["--texture-size", "100000"], "--texture-size"),
    (["--fov", "0"], "field of view"),
    (["--distance", "-1"], "distance"),
    (["--tiling", "0"], "tiling"),
    (["--shadows", "hard", "--shadow-steps", "0"], "shadow steps"),
    (["--azimuth", "nan"], "azimuth"),
    (["--bits", "12"], "invalid choice"),
    (["--samples", "2"], "samples"),
    (["--lights", "dir:45,30,-1"], "intensity"),
    (["--lights", "point:0,0,1,1,zzzzzz"], "RRGGBB"),
    (["--lights", "sun:45"], "dir:THETA,PHI"),
    (["--lights", "dir:45,x"], "not a number"),
    (["--reference-plane", "side"], "invalid choice"),
    (["--shadows", "dark"], "invalid choice"),
    (["-o", "{tmp}/nowhere/x.png"], "does not exist"),
    (["-o", "{tmp}/a-file/x.png"], "not a folder"),
    (["-o", "{tmp}/out/exists.png"], "--force"),
    (["-o", "{tmp}/out/x.gif"], ".png or .jpg or .jpeg or .exr or .npy"),
    (["-o", "{tmp}/out"], ".exr"),
]


@pytest.mark.parametrize(("argv", "word"), CASES, ids=[" ".join(c[0]) for c in CASES])
def test_bad_render_input(inputs, capsys, argv, word):
    before = _listing(inputs)
    argv = [a.format(**{"in": inputs / "in", "tmp": inputs}) for a in argv]
    if "-o" not in argv:
        argv += ["-o", str(inputs / "out" / "x.png")]
    code = _run(["render", *TINY, *argv])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "error" in lines[0] and word in lines[0], lines[0]
    assert "Traceback" not in err
    assert _listing(inputs) == before  # no partial output, nothing overwritten
    assert (inputs / "out" / "exists.png").read_bytes() == b"keep me"


def test_unwritable_output_folder(inputs, capsys):
    locked = inputs / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        code = main(["render", "-o", str(locked / "x.png"), *TINY])
        err = capsys.readouterr().err
        if os.access(locked, os.W_OK):  # root may write anyway: then the render succeeds
            assert code == 0
        else:
            assert code == 2 and "not writable" in err and len(err.strip().splitlines()) == 1
    finally:
        locked.chmod(0o700)


@pytest.mark.parametrize("name", ["rgba", "palette", "grey16", "rgb16"])
def test_rgba_palette_and_16_bit_inputs_work(tmp_path, capsys, name):
    rng = np.random.default_rng(1)
    path = tmp_path / f"{name}.png"
    if name == "rgba":
        Image.fromarray((rng.random((16, 16, 4)) * 255).astype(np.uint8), "RGBA").save(path)
    elif name == "palette":
        Image.fromarray((rng.random((16, 16, 3)) * 255).astype(np.uint8)).convert(
            "P", palette=Image.Palette.ADAPTIVE).save(path)
    elif name == "grey16":
        Image.fromarray((rng.random((16, 16)) * 65535).astype(np.uint16)).save(path)
    else:
        path.write_bytes(encode_png((rng.random((16, 16, 3)) * 65535).astype(np.uint16)))
    out = tmp_path / "out.png"
    assert main(["render", "--material", str(path), "-o", str(out), *TINY]) == 0
    assert out.exists() and "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "word"), [
    (["render", "--material", "{in}/truncated.png", "-o", "{tmp}/out/x.png"], "truncated"),
    (["render", "--view", "90", "-o", "{tmp}/out/x.png"], "view angle"),
    (["compare", "--methods", "pom,warp", "-o", "{tmp}/out/c.png"], "unknown method"),
    (["demo", "--out", "{tmp}/nowhere/deeper"], "does not exist"),
])
def test_bad_input_in_a_real_process(inputs, argv, word):
    before = _listing(inputs)
    argv = [a.format(**{"in": inputs / "in", "tmp": inputs}) for a in argv]
    done = subprocess.run([sys.executable, "-m", "reliefkit", *argv], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert _listing(inputs) == before


@pytest.mark.parametrize(("argv", "word"), [
    (["compare", "--methods", "pom,warp"], "unknown method"),
    (["compare", "--methods", ","], "at least one"),
    (["compare", "--layers", "8", "--methods", "iterative,exact"], "no method among"),
    (["compare", "--view", "91"], "view angle"),
    (["materials", "--sheet", "{tmp}/out/exists.png"], "--force"),
    (["materials", "--sheet", "{tmp}/out/s.png", "--texture-size", "0"], "texture-size"),
    (["demo", "--size", "0"], "width"),
])
def test_bad_input_to_the_other_commands(inputs, capsys, argv, word):
    before = _listing(inputs)
    argv = [a.format(tmp=inputs) for a in argv]
    if argv[0] == "compare":
        argv = [argv[0], *TINY, "-o", str(inputs / "out" / "c.png"), *argv[1:]]
    code = _run(argv)
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and word in err, err
    assert _listing(inputs) == before
