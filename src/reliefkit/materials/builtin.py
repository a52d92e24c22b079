"""The built-in materials: procedural reliefs and three CC0 photographs, by name.

``names()`` lists them, ``builtin(name, size=...)`` makes one (cached in memory), ``describe()``
gives the rows a listing prints without generating anything. ``DEFAULT`` is the material used
when none is named.

The photographs ``brick_photo``, ``gravel_photo`` and ``grass_photo`` ship inside scikit-image
(``skimage.data``; CC0, nothing is downloaded); their names end in ``_photo`` so that
``brick_photo`` is not taken for the procedural ``bricks``. Their old names (``brick``,
``gravel``, ``grass``) still work, with a :class:`reliefkit._notes.Deprecated` warning. They are
grey images, used as height maps (brighter = higher, except ``brick_photo``, whose light mortar
is inverted into the joints; stretched between their 1st and 99th percentiles). They are not
periodic: reliefkit makes them tile seamlessly under wrap addressing by keeping only their
periodic component (Moisan's periodic-plus-smooth decomposition): every detail of the photo
stays where it is, and a smooth correction, largest at the borders, removes the jump across the
tile edge. (A blend of shifted copies doubles the brick joints, and mirroring draws chevrons in
the tilted courses of the brick photo: both were tried and look worse.)

References
----------
Moisan, L. (2011). Periodic plus smooth image decomposition. Journal of Mathematical Imaging and
Vision 39(2), 161–179.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._notes import deprecated
from . import generators as gen
from .field import HeightField
from .material import Material

#: The material used when none is named.
DEFAULT = "bricks"


@dataclass(frozen=True)
class _Spec:
    build: Callable[[int], tuple[np.ndarray, np.ndarray]]
    description: str
    default_scale: float
    addressing: str = "wrap"
    native_size: int | None = None  # the photos have one; procedural ones are made at any size


def _tint(height: np.ndarray, low: tuple[float, float, float], high: tuple[float, float, float]):
    """A linear-RGB albedo that runs from ``low`` to ``high`` with the height."""
    t = height[..., None].astype(np.float32)
    return np.asarray(low, np.float32) * (1 - t) + np.asarray(high, np.float32) * t


def _bricks(size: int):
    pattern = gen.brick_pattern(size)
    rng = np.random.default_rng(7)
    # linear-RGB brick reds (sRGB ≈ #9c4a32 … #b55a3c) and a grey mortar
    base = np.array([0.33, 0.07, 0.03], np.float32)
    variation = rng.uniform(0.75, 1.25, size=(pattern.cell.max() + 1, 1)).astype(np.float32)
    hue = rng.uniform(-0.02, 0.02, size=(pattern.cell.max() + 1, 3)).astype(np.float32)
    brick = base * variation[pattern.cell] + hue[pattern.cell]
    grain = gen.fbm(size, octaves=4, frequency=16, seed=11)[..., None]
    brick = brick * (0.8 + 0.4 * grain)
    mortar = np.array([0.30, 0.28, 0.25], np.float32) * (0.85 + 0.3 * grain)
    cover = pattern.coverage[..., None]
    albedo = mortar * (1 - cover) + brick * cover
    return pattern.height, np.clip(albedo, 0, 1)


def _sine(size: int):
    height = gen.sine_bumps(size, periods=4)
    return height, _tint(height, (0.10, 0.18, 0.35), (0.70, 0.75, 0.80))


def _fbm(size: int):
    height = gen.fbm(size, octaves=6, frequency=4, seed=1)
    return height, _tint(height, (0.08, 0.06, 0.04), (0.45, 0.40, 0.32))


def _tiles(size: int):
    pattern = gen.square_tile_pattern(size, tiles=4, seed=2)
    rng = np.random.default_rng(3)
    shade = rng.uniform(0.55, 0.8, size=(pattern.cell.max() + 1, 1)).astype(np.float32)
    face = np.array([0.9, 0.88, 0.82], np.float32) * shade[pattern.cell]
    grout = np.array([0.12, 0.12, 0.12], np.float32)
    cover = pattern.coverage[..., None]
    return pattern.height, np.clip(grout * (1 - cover) + face * cover, 0, 1)


def _hex(size: int):
    pattern = gen.hex_tile_pattern(size, columns=4, seed=4)
    rng = np.random.default_rng(5)
    colours = rng.uniform(0.15, 0.6, size=(pattern.cell.max() + 1, 3)).astype(np.float32)
    colours[:, 2] *= 0.6
    grout = np.array([0.2, 0.19, 0.17], np.float32)
    cover = pattern.coverage[..., None]
    return pattern.height, np.clip(grout * (1 - cover) + colours[pattern.cell] * cover, 0, 1)


def _cones(size: int):
    height = gen.cones(size, cells=4, radius=0.5)
    return height, _tint(height, (0.05, 0.25, 0.08), (0.85, 0.80, 0.50))


def _text(size: int):
    height = gen.engraved_text(size, "relief\nkit", depth=0.7, bevel=max(0.5, size / 512))
    return height, _tint(height, (0.05, 0.04, 0.03), (0.55, 0.50, 0.40))


def _test_pattern(size: int):
    height = gen.test_pattern(size)
    # a 8×8 checker in the albedo, offset from the height cells, so that uv errors show as
    # displaced colour edges
    u, v = gen.texel_centres(size)
    checker = ((np.floor(u * 8) + np.floor(v * 8)) % 2)[..., None].astype(np.float32)
    albedo = np.float32(0.15) + np.float32(0.6) * checker * np.ones(3, np.float32)
    albedo = albedo * _tint(height, (0.6, 0.8, 1.0), (1.0, 0.9, 0.6))
    return height, np.clip(albedo, 0, 1)


def periodic_component(image: np.ndarray) -> np.ndarray:
    """The periodic part of an image (Moisan's periodic-plus-smooth decomposition).

    ``image = periodic + smooth``, where ``smooth`` is the smooth (harmonic inside) image whose
    Laplacian is the jump across the image's borders; ``periodic`` keeps every detail of the
    photo and tiles without a seam, the change being a gentle shading near the borders.
    """
    image = np.asarray(image, dtype=np.float64)
    rows, cols = image.shape
    jumps = np.zeros_like(image)
    jumps[0, :] += image[-1, :] - image[0, :]
    jumps[-1, :] += image[0, :] - image[-1, :]
    jumps[:, 0] += image[:, -1] - image[:, 0]
    jumps[:, -1] += image[:, 0] - image[:, -1]
    q = np.arange(rows)[:, None]
    r = np.arange(cols)[None, :]
    # eigenvalues of the periodic discrete Laplacian; the mean (0, 0) is left to the periodic part
    denominator = 2.0 * np.cos(2 * np.pi * q / rows) + 2.0 * np.cos(2 * np.pi * r / cols) - 4.0
    denominator[0, 0] = 1.0
    smooth_hat = np.fft.fft2(jumps) / denominator
    smooth_hat[0, 0] = 0.0
    return image - np.real(np.fft.ifft2(smooth_hat))


def _percentile_stretch(image: np.ndarray, low: float = 1.0, high: float = 99.0) -> np.ndarray:
    lo, hi = np.percentile(image, [low, high])
    return np.clip((image - lo) / max(hi - lo, 1e-12), 0.0, 1.0)


def _resize(image: np.ndarray, size: int) -> np.ndarray:
    if image.shape == (size, size):
        return image
    from skimage.transform import resize

    # wrap: the resampling filter must see the tile's other side at the edges
    return resize(image, (size, size), order=1, mode="wrap", anti_aliasing=size < image.shape[0])


def _photo(loader_name: str, low, high, *, invert: bool = False):
    def build(size: int):
        import skimage.data

        photo = getattr(skimage.data, loader_name)().astype(np.float64) / 255.0
        # the photo's top row is the highest v, as for any image file (DESIGN §2)
        photo = np.flipud(photo)
        tone = np.clip(_resize(_percentile_stretch(periodic_component(photo)), size), 0.0, 1.0)
        # the brick photo's mortar is light: as a height map the joints must be the low parts
        height = (1.0 - tone if invert else tone).astype(np.float32)
        albedo = _tint(tone.astype(np.float32), low, high)
        return height, np.clip(albedo, 0, 1)

    return build


_SPECS: dict[str, _Spec] = {
    "bricks": _Spec(_bricks, "procedural running-bond bricks: bevelled faces, mortar joints", 0.06),
    "sine": _Spec(_sine, "egg-crate sine bumps, 4 periods per tile (smooth, slopes known)", 0.05),
    "fbm": _Spec(_fbm, "fractal gradient noise, 6 octaves (rough, multi-scale)", 0.05),
    "tiles": _Spec(_tiles, "square tiles with sunken grout (sharp steps, flat faces)", 0.05),
    "hex": _Spec(_hex, "hexagonal tiles with grout joints", 0.05),
    "cones": _Spec(_cones, "a 4×4 grid of touching cones on flat ground (straight flanks)", 0.08),
    "text": _Spec(_text, "text engraved in a plate (thin grooves, vertical-ish walls)", 0.05),
    "test_pattern": _Spec(_test_pattern, "checker of height steps and ramps for seeing errors",
                          0.08),
    "brick_photo": _Spec(_photo("brick", (0.10, 0.04, 0.02), (0.45, 0.40, 0.35), invert=True),
                   "photo of a brick wall (scikit-image, CC0), inverted (dark bricks high), "
                   "made periodic (periodic + smooth decomposition)", 0.05,
                   native_size=512),
    "gravel_photo": _Spec(_photo("gravel", (0.06, 0.06, 0.06), (0.55, 0.52, 0.48)),
                    "photo of gravel (scikit-image, CC0), made periodic", 0.05,
                    native_size=512),
    "grass_photo": _Spec(_photo("grass", (0.02, 0.06, 0.01), (0.25, 0.45, 0.10)),
                   "photo of grass (scikit-image, CC0), made periodic", 0.05,
                   native_size=512),
}


#: old names of built-ins -> their names now (accepted with a deprecation warning)
ALIASES: dict[str, str] = {"brick": "brick_photo", "gravel": "gravel_photo",
                           "grass": "grass_photo"}


def is_builtin(name: str) -> bool:
    """Whether ``name`` names a built-in, by its name or an old one (:data:`ALIASES`)."""
    return name in _SPECS or name in ALIASES


def canonical(name: str) -> str:
    """The built-in's name now: an old name (:data:`ALIASES`) is translated with a
    :class:`~reliefkit._notes.Deprecated` warning; any other name is returned as it is."""
    if name in ALIASES:
        new = ALIASES[name]
        deprecated(f"material {name!r} is now called {new!r} (the old name will be removed)")
        return new
    return name


def names() -> list[str]:
    """The names of the built-in materials, the default first."""
    return [DEFAULT, *(name for name in _SPECS if name != DEFAULT)]


def builtin_scale(name: str) -> float:
    """The default relief scale of built-in ``name`` (nothing is generated)."""
    name = canonical(name)
    if name not in _SPECS:
        raise ValueError(f"unknown material {name!r}; the built-in materials are: "
                         + ", ".join(names()))
    return _SPECS[name].default_scale


def describe() -> list[dict[str, object]]:
    """One row per built-in: name, description, size, addressing, default scale, default.

    Nothing is generated: this is what a listing prints.
    """
    rows = []
    for name in names():
        spec = _SPECS[name]
        size = f"{spec.native_size}x{spec.native_size}" if spec.native_size else "any (512x512)"
        rows.append({"name": name, "description": spec.description, "size": size,
                     "addressing": spec.addressing, "default_scale": spec.default_scale,
                     "default": name == DEFAULT})
    return rows


def builtin(name: str, *, size: int = 512) -> Material:
    """The built-in material ``name`` at ``size × size`` texels (cached in memory).

    Parameters
    ----------
    name : str
        One of :func:`names` (or an old name of :data:`ALIASES`, with a warning).
    size : int, optional
        Side of the height map and albedo in texels (default 512; the photos are resampled).

    Returns
    -------
    Material
        Its height field (wrap addressing), albedo, no loaded normal map (normals are baked at
        the render scale), default scale and description. Shared between calls: read-only.

    Examples
    --------
    >>> m = builtin("sine", size=32)
    >>> m.height.shape, m.albedo.shape
    ((32, 32), (32, 32, 3))
    """
    name = canonical(name)
    if name not in _SPECS:
        raise ValueError(f"unknown material {name!r}; the built-in materials are: "
                         + ", ".join(names()))
    if int(size) != size or not (1 <= size <= gen.MAX_SIDE):
        raise ValueError(f"size must be a whole number in [1, {gen.MAX_SIDE}], got {size!r}")
    return _make(name, int(size))


@lru_cache(maxsize=64)
def _make(name: str, size: int) -> Material:
    spec = _SPECS[name]
    height, albedo = spec.build(size)
    field = HeightField(height, spec.addressing, name=name)  # type: ignore[arg-type]
    return Material(name=name, height=field, albedo=albedo, default_scale=spec.default_scale,
                    description=spec.description)
