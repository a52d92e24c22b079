"""Image metrics of a sweep cell: the shaded image against a supersampled exact reference.

The reference is ``exact`` rendered with k×k samples per pixel (a box filter over each pixel's
footprint), so that PSNR, SSIM and FLIP measure the method's displacement error, not the aliasing
of a one-sample reference. The method itself is rendered as an engine would: one sample per pixel.
Rendering ``exact`` at one sample gives the baseline that aliasing alone costs.

References
----------
DESIGN §5 (exact-shaded images are the reference) and §7; Wang et al. 2004 (SSIM); Andersson et
al. 2020 (FLIP).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from . import metrics
from .inputs import load_material
from .spec import Cell

#: samples per pixel side of the reference (4×4 as the evaluation issue suggests)
SUPERSAMPLE = 4
#: the reference is never rendered at more than this many pixels per side
MAX_REFERENCE_SIDE = 1024


def supersample_factor(size: int, requested: int = SUPERSAMPLE) -> int:
    """Samples per pixel side for an image of ``size`` pixels per side (capped in total work)."""
    return max(1, min(requested, MAX_REFERENCE_SIDE // max(size, 1)))


def box_downsample(image: np.ndarray, factor: int) -> np.ndarray:
    """Mean over ``factor``×``factor`` blocks: a box-filtered (H/f, W/f, ...) image."""
    if factor == 1:
        return image
    height, width = image.shape[:2]
    if height % factor or width % factor:
        raise ValueError(f"image {width}x{height} is not a multiple of {factor}")
    blocks = image.reshape(height // factor, factor, width // factor, factor, *image.shape[2:])
    return blocks.mean(axis=(1, 3))


def scene_for(theta: float, phi: float, size: int, factor: int = 1):
    """The standard scene (``make_scene``) viewed at θ, φ, ``size``·``factor`` pixels square."""
    from ..scene import make_scene

    return make_scene(theta, phi, width=size * factor, height=size * factor)


@lru_cache(maxsize=4)
def reference_image(material: str, size: int | None, theta: float, phi: float, scale: float,
                    image_size: int, factor: int) -> np.ndarray:
    """The exact-shaded image, ``factor``² samples per pixel, linear RGB (cached per process)."""
    from ..render import render

    result = render(scene_for(theta, phi, image_size, factor), load_material(material, size),
                    "exact", scale=scale)
    return box_downsample(result.image.astype(np.float64), factor)


def png(image: np.ndarray) -> bytes:
    """sRGB 8-bit PNG bytes of a linear RGB image."""
    from ..render.output import encode_png, quantize

    return encode_png(quantize(image))


def difference_png(image: np.ndarray, reference: np.ndarray, *, limit: float = 0.25) -> bytes:
    """A heat map (magma) of the per-pixel absolute sRGB difference, saturating at ``limit``."""
    from matplotlib import colormaps

    from ..render.output import encode_png

    delta = np.abs(metrics.linear_to_srgb(image) - metrics.linear_to_srgb(reference)).max(axis=-1)
    rgb = colormaps["magma"](np.clip(delta / limit, 0.0, 1.0))[..., :3]
    return encode_png(np.rint(rgb * 255).astype(np.uint8))


def measure_images(cell: Cell, *, image_size: int | None = None,
                   supersample: int = SUPERSAMPLE) -> tuple[dict[str, Any], dict[str, bytes]]:
    """Render ``cell``'s method and compare it with the supersampled exact reference.

    Returns the metric columns (``psnr``, ``ssim``, ``flip``, ``image_size``) and PNGs of the
    method's image, the reference and their difference.
    """
    from ..render import render

    size = cell.resolution if image_size is None else image_size
    if size < 8:
        raise ValueError(f"image metrics need images of at least 8×8 pixels, got {size}")
    factor = supersample_factor(size, supersample)
    reference = reference_image(cell.material, cell.size, cell.theta, cell.phi, cell.scale, size,
                                factor)
    result = render(scene_for(cell.theta, cell.phi, size), load_material(cell.material, cell.size),
                    cell.method, reference=cell.reference, scale=cell.scale, **dict(cell.params))
    image = result.image.astype(np.float64)
    row = {**metrics.image_metrics(image, reference), "image_size": size}
    images = {"image": png(image), "reference": png(reference),
              "difference": difference_png(image, reference)}
    return row, images
