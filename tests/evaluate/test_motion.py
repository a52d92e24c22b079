import imageio.v3 as iio
import numpy as np
import pytest

import reliefkit as rk
from reliefkit.evaluate import motion


def test_swimming_of_known_error_vectors():
    frames, points = 8, 5
    static = np.tile([[[1.5, -0.5]]], (frames, points, 1))  # an offset that never moves
    assert motion.swimming_from_errors(static) == pytest.approx((0.0, 0.0, np.hypot(1.5, 0.5)))
    # an error of length r turning once around the circle: drift r, chord 2r·sin(π/N) a frame
    r = 2.0
    angles = 2 * np.pi * np.arange(frames) / frames
    circle = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=-1)[:, None, :]
    swim, jitter, error = motion.swimming_from_errors(np.repeat(circle, points, axis=1))
    assert swim == pytest.approx(r)
    assert jitter == pytest.approx(2 * r * np.sin(np.pi / frames))
    assert error == pytest.approx(r)
    with pytest.raises(ValueError, match="frames"):
        motion.swimming_from_errors(np.zeros((1, 3, 2)))


def test_error_vectors_wrap():
    field = rk.HeightField(np.zeros((4, 8)))
    e = motion.error_vectors(field, [[0.99, 0.5]], [[0.01, 0.5]])
    np.testing.assert_allclose(e, [[-0.02 * 8, 0.0]], atol=1e-12)


def test_offset_limiting_swims_and_exact_does_not():
    welsh = motion.swimming("sine", "offset_limiting", theta=60, frames=6, size=32,
                            resolution=16, scale=0.1)
    exact = motion.swimming("sine", "exact", theta=60, frames=6, size=32, resolution=16,
                            scale=0.1)
    assert exact.swimming == 0.0 and exact.jitter == 0.0
    assert welsh.swimming > 0.1 and welsh.jitter > 0.1


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_turntable_animation_files(tmp_path, suffix):
    frames = motion.turntable_frames("sine", ["offset_limiting", "exact"], theta=60, frames=4,
                                     size=32, image_size=24)
    assert len(frames) == 4 and frames[0].shape == (24 + motion.LABEL_HEIGHT, 2 * 24 + 2, 3)
    assert not np.array_equal(frames[0], frames[1])  # the view moves
    path = motion.save_animation(tmp_path / f"t{suffix}", frames)
    back = iio.imread(path, index=None) if suffix == ".gif" else iio.imread(path, plugin="FFMPEG",
                                                                            index=None)
    assert back.shape[0] == 4
    with pytest.raises(ValueError, match="format"):
        motion.save_animation(tmp_path / "t.avi", frames)
