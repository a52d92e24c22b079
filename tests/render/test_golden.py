"""Small golden images of the CPU renderer, compared with a tolerance.

Regenerate after an intended change with::

    RELIEFKIT_REGENERATE_GOLDEN=1 .venv/bin/pytest tests/render/test_golden.py -p no:xdist

which writes the files and then fails every case on purpose (a regenerated image proves
nothing): look at the new files in tests/golden/, then run the tests again without the variable
before committing them.
"""

import os
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from reliefkit import materials
from reliefkit.render import render
from reliefkit.render.output import quantize, save_png
from reliefkit.scene import make_scene

GOLDEN = Path(__file__).parent.parent / "golden"
REGENERATE = os.environ.get("RELIEFKIT_REGENERATE_GOLDEN") == "1"

CASES = {
    # name: (method, view, azimuth, surface, shadows)
    "bricks-parallax-60": ("parallax", 60.0, 30.0, "plane", None),
    "bricks-iterative-60": ("iterative", 60.0, 30.0, "plane", None),
    "bricks-pom-75": ("pom", 75.0, 30.0, "plane", None),
    "bricks-exact-75-soft": ("exact", 75.0, 30.0, "plane", "soft"),
    "bricks-exact-cylinder-40": ("exact", 40.0, 20.0, "cylinder", "hard"),
}


@pytest.fixture(scope="module")
def bricks():
    return materials.builtin("bricks", size=128)


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_image(bricks, name):
    method, view, azimuth, surface, shadows = CASES[name]
    scene = make_scene(view, azimuth, width=96, height=72, surface=surface)
    linear = render(scene, bricks, method, shadows=shadows).image
    image = quantize(linear, 8).astype(int)
    path = GOLDEN / f"{name}.png"
    if REGENERATE:
        save_png(path, linear)
        pytest.fail(f"regenerated {path}: look at it, then run again without "
                    "RELIEFKIT_REGENERATE_GOLDEN to compare against it")
    with Image.open(path) as stored:
        golden = np.asarray(stored.convert("RGB")).astype(int)
    assert golden.shape == image.shape
    difference = np.abs(image - golden).max(axis=-1)
    # float64 results may differ by an ulp across CPUs; the iterative methods amplify a few
    assert (difference <= 2).mean() >= 0.99, f"{name}: {(difference > 2).mean():.2%} differ"
    assert difference.mean() < 0.5


def test_regenerating_writes_the_image_and_then_fails(bricks, monkeypatch, tmp_path):
    monkeypatch.setattr(sys.modules[__name__], "REGENERATE", True)
    monkeypatch.setattr(sys.modules[__name__], "GOLDEN", tmp_path)
    with pytest.raises(pytest.fail.Exception, match=r"regenerated .*bricks-pom-75\.png"):
        test_golden_image(bricks, "bricks-pom-75")
    with Image.open(tmp_path / "bricks-pom-75.png") as written:
        assert written.size == (96, 72)
