import numpy as np

from reliefkit.cli import main
from reliefkit.evaluate import motion


def test_turntable_writes_a_gif_and_prints_swimming(tmp_path, capsys):
    out = tmp_path / "t.gif"
    assert main(["turntable", "--material", "sine", "--frames", "4", "--texture-size", "32",
                 "--size", "16", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert out.read_bytes().startswith(b"GIF8")
    assert "offset_limiting" in text and "iterative" in text and "exact" in text
    assert main(["turntable", "--material", "sine", "--frames", "4", "-o", str(out)]) == 2
    assert "exists" in capsys.readouterr().err


def test_turntable_bad_input(tmp_path, capsys):
    assert main(["turntable", "--frames", "1"]) == 2
    assert main(["turntable", "-o", str(tmp_path / "x.avi")]) == 2
    assert main(["turntable", "--material", "nosuch"]) == 2
    assert "unknown material" in capsys.readouterr().err


def test_each_panel_is_labelled_with_its_method():
    methods = ["parallax", "exact"]
    kwargs = dict(theta=60.0, frames=2, size=32, image_size=48)
    labelled = motion.turntable_frames("sine", methods, **kwargs)
    plain = motion.turntable_frames("sine", methods, labels=False, **kwargs)
    height = motion.LABEL_HEIGHT
    for with_label, without in zip(labelled, plain, strict=True):
        assert with_label.shape == (48 + height, 2 * 48 + 2, 3)
        # below the strips the panels are the renders themselves
        assert np.array_equal(with_label[height:], without)
        strips = [with_label[:height, :48], with_label[:height, 50:]]
        for strip, name in zip(strips, methods, strict=True):
            assert np.array_equal(strip, motion.label_strip(name, 48))
            assert (strip.min(axis=-1) < 128).sum() > 20  # dark text on white
        assert not np.array_equal(strips[0], strips[1])


def test_the_old_spellings_of_turntable_options_warn_once(tmp_path, capsys):
    assert main(["turntable", "--material", "sine", "--frames", "2", "--texture-size", "16",
                 "--theta", "50", "--image-size", "8", "-o", str(tmp_path / "t.gif")]) == 0
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [
        "reliefkit: warning: --theta is deprecated here; use --view",
        "reliefkit: warning: --image-size is deprecated here; use --size"]
    assert "θ = 50°" in captured.out
