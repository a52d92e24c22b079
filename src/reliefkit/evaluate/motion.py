"""Motion: a turntable per method, the swimming it shows, and the turntable as a GIF or MP4.

Swimming — the paper's complaint about offset limiting — is a motion artefact: as the eye moves,
the texture seen at a fixed point of the polygon slides in a way the real relief would not. It is
measured on a turntable: the eye orbits the surface at a fixed angle θ from the normal, N frames
over a full turn of the azimuth φ. For every fixed polygon point the method's found uv and the
exact one are traced in each frame; their difference ``e_f`` (in texels, modulo the tile) is the
part of the parallax the method gets wrong. A constant ``e_f`` is a static offset (the texture
sits in the wrong place but does not move); the variation of ``e_f`` over the frames is the
swimming. Two numbers per method:

- ``swimming`` — the root-mean-square over frames of ``|e_f − mean_f e_f|``, averaged over
  points (texels): how far the texture drifts around its average place;
- ``jitter`` — the mean frame-to-frame change ``|e_{f+1} − e_f|`` (texels per frame): how fast.

``exact`` scores 0 on both by construction.

References
----------
The paper (``docs/paper.md``) on offset limiting's swimming; Welsh 2004.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import methods as registry
from .._atomic import atomic_path
from .inputs import load_field, load_material, start_points
from .report import readable

FORMATS: tuple[str, ...] = (".gif", ".mp4")


@dataclass(frozen=True)
class Swimming:
    """The swimming of one method on one turntable."""

    method: str
    theta: float
    frames: int
    swimming: float  #: texels, RMS drift of the error vector about its mean
    jitter: float  #: texels per frame
    error_mean: float  #: texels, mean |e_f| over points and frames

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def orbit_azimuths(frames: int, phi0: float = 0.0) -> np.ndarray:
    """``frames`` azimuths (degrees) evenly over one full turn, starting at ``phi0``."""
    if not isinstance(frames, int | np.integer) or frames < 2:
        raise ValueError(f"a turntable needs at least 2 frames, got {frames!r}")
    return phi0 + 360.0 * np.arange(frames) / frames


def error_vectors(field, found_uv: np.ndarray, exact_uv: np.ndarray) -> np.ndarray:
    """``found − exact`` in texels (…, 2), wrapped into half a tile on a wrapping field."""
    delta = np.asarray(found_uv, dtype=np.float64) - np.asarray(exact_uv, dtype=np.float64)
    if field.wrap:
        delta = delta - np.round(delta)
    rows, cols = field.shape
    return delta * np.array([cols, rows], dtype=np.float64)


def swimming_from_errors(errors: np.ndarray) -> tuple[float, float, float]:
    """(swimming, jitter, mean error) from error vectors of shape (frames, points, 2).

    The turntable is closed (the last frame is followed by the first), so the jitter counts
    every one of the ``frames`` steps.
    """
    errors = np.asarray(errors, dtype=np.float64)
    if errors.ndim != 3 or errors.shape[-1] != 2 or errors.shape[0] < 2:
        raise ValueError(f"error vectors must have shape (frames ≥ 2, points, 2), got "
                         f"{errors.shape}")
    drift = errors - errors.mean(axis=0, keepdims=True)
    swimming = float(np.sqrt((drift ** 2).sum(axis=-1).mean(axis=0)).mean())
    steps = np.roll(errors, -1, axis=0) - errors
    jitter = float(np.linalg.norm(steps, axis=-1).mean())
    error_mean = float(np.linalg.norm(errors, axis=-1).mean())
    return swimming, jitter, error_mean


def swimming(material: str, method: str, *, theta: float = 60.0, frames: int = 24,
             scale: float | None = None, size: int | None = 128, resolution: int = 64,
             reference: str = "bottom", phi0: float = 0.0, **params: Any) -> Swimming:
    """Measure the swimming of ``method`` on a turntable at angle ``theta``.

    Parameters
    ----------
    material : str
        Built-in name or material path.
    method : str
        A registered method; ``params`` are its parameters.
    theta : float
        The orbit's angle from the normal, degrees in [0, 90).
    frames : int
        Frames over one full turn of the azimuth.
    scale : float, optional
        Relief depth (default: the material's own).
    size : int, optional
        Built-in material size in texels.
    resolution : int
        Fixed polygon points per side (a grid over one tile).
    reference : str
        Reference plane of the local methods (DESIGN §2).

    Returns
    -------
    Swimming
    """
    field = load_field(material, size)
    s = float(scale if scale is not None else load_material(material, size).default_scale)
    uv = start_points(resolution).reshape(-1, 2)
    errors = []
    for phi in orbit_azimuths(frames, phi0):
        view = registry.view_vector(theta, phi)
        found = registry.trace(method, field, uv, view, scale=s, reference=reference, **params)
        exact = registry.trace("exact", field, uv, view, scale=s, reference=reference)
        errors.append(error_vectors(field, found.uv, exact.uv))
    swim, jitter, error_mean = swimming_from_errors(np.stack(errors))
    return Swimming(method, float(theta), int(frames), swim, jitter, error_mean)


#: pixels of the strip above each panel that names its method
LABEL_HEIGHT = 14


def label_strip(text: str, width: int, height: int = LABEL_HEIGHT) -> np.ndarray:
    """``text`` in dark grey, centred on a white strip (height, width, 3) uint8; cut at the
    right edge where the panel is narrower than the text."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=max(8, height - 3))
    strip = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(strip)
    left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
    x = max(0, (width - (right - left)) // 2) - left
    y = (height - (bottom - top)) // 2 - top
    draw.text((x, y), text, fill=(40, 40, 40), font=font)
    return np.asarray(strip, dtype=np.uint8)


def turntable_frames(material: str, methods: list[str], *, theta: float = 60.0,
                     frames: int = 24, scale: float | None = None, size: int | None = 128,
                     image_size: int = 128, reference: str = "bottom", phi0: float = 0.0,
                     labels: bool = True) -> list[np.ndarray]:
    """Rendered turntable frames, the methods side by side (left to right), sRGB uint8.

    Each method renders at its defaults with the standard scene (``make_scene``) orbiting the
    plane; put ``exact`` among ``methods`` to show the reference beside the others. With
    ``labels`` each panel has its method's name in a strip of :data:`LABEL_HEIGHT` pixels above
    it (the frames are that much taller than ``image_size``).
    """
    from ..render import render
    from ..render.output import quantize
    from .imaging import scene_for

    if not methods:
        raise ValueError("a turntable needs at least one method")
    for name in methods:
        registry.get(name)
    found = load_material(material, size)
    s = float(scale if scale is not None else found.default_scale)
    heads = [label_strip(name, image_size) for name in methods] if labels else None
    out = []
    for phi in orbit_azimuths(frames, phi0):
        scene = scene_for(theta, float(phi), image_size)
        panels = [quantize(render(scene, found, name, reference=reference, scale=s).image)
                  for name in methods]
        if heads is not None:
            panels = [np.concatenate([head, panel], axis=0)
                      for head, panel in zip(heads, panels, strict=True)]
        gap = np.full((panels[0].shape[0], 2, 3), 255, dtype=np.uint8)
        row = [panels[0]]
        for panel in panels[1:]:
            row += [gap, panel]
        out.append(np.concatenate(row, axis=1))
    return out


def save_animation(path: str | os.PathLike[str], frames: list[np.ndarray], *,
                   fps: float = 12.0) -> Path:
    """Write frames as an animated GIF (looping) or an MP4 (H.264), chosen by the extension."""
    import imageio.v3 as iio

    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"animation format must be one of {', '.join(FORMATS)}, got "
                         f"{target.name!r}")
    if not frames:
        raise ValueError("no frames to save")
    if not target.parent.is_dir():
        raise ValueError(f"folder {target.parent} does not exist")
    stack = np.stack(frames)
    with atomic_path(target) as tmp:
        if suffix == ".gif":
            iio.imwrite(tmp, stack, extension=".gif", duration=1000.0 / fps, loop=0)
        else:
            # H.264 in yuv420p wants sides in whole 16-pixel macro blocks: pad with edge pixels
            # rather than let the writer rescale the frames
            pad = ((0, 0), (0, -stack.shape[1] % 16), (0, -stack.shape[2] % 16), (0, 0))
            iio.imwrite(tmp, np.pad(stack, pad, mode="edge"), extension=".mp4",
                        plugin="FFMPEG", fps=fps, macro_block_size=1)
    readable(target)
    return target

