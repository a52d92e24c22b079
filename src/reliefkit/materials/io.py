"""Reading and writing height maps, normal maps and colour images; loading whole materials.

Orientation (DESIGN §2): an image file's top row is the highest v, so every image is flipped on
load (row 0 of the array is v ≈ 0, as OpenGL uploads a texture) and flipped back on save. A
``.npy`` file holds an array, not a picture: it is read and written in array order as it is
(row 0 = v ≈ 0), so ``numpy.save(path, field.heights)`` round-trips.

Decoding is left to libraries: PNG through imagecodecs (libpng: every bit depth, palette, grey
and alpha), TIFF through tifffile (8/16-bit, 32-bit float), anything else Pillow reads (JPEG,
BMP, WebP, …) through Pillow. The file's content decides, not its suffix.

Values follow one rule in every format (PNG, TIFF, JPEG, ``.npy``, …), for height, depth and
colour maps alike:

- *unsigned integers* use their full range: 8-bit values are divided by 255, 16-bit by 65535,
  32-bit by 2³² − 1, and 1-bit images give 0 and 1 — never stretched;
- *floats and signed integers* are taken as they are when they lie in [0, 1]; otherwise they are
  min–max normalised to [0, 1] (a displacement map in world units, a signed array), and a
  :class:`reliefkit._notes.Note` warning says so with the range found (the command line prints
  it as one line on stderr). ``normalize="none"`` refuses such a file instead.

Normal maps hold directions, not values: integers and floats in [0, 1] are the usual encoding
``(n + 1) / 2``; a float map with negative values holds the vectors themselves (normalised, with
a note). Colour images give heights as the Rec. 709 luma of the stored values,
``0.2126 R + 0.7152 G + 0.0722 B`` (height maps are data, not colour: no sRGB decoding); an alpha
channel is ignored unless ``channel="a"``. Images larger than :data:`MAX_SIDE` texels on a side
are refused before they are decoded.
"""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt

from .._atomic import atomic_path
from .._notes import note
from .field import HeightField
from .generators import MAX_SIDE
from .material import Material
from .normals import Convention, decode_normal_map, encode_normal_map, to_convention

__all__ = ["FILE_SCALE", "MAX_SIDE", "NORMALIZE", "linear_to_srgb", "load_height", "load_image_rgb",
           "load_material", "load_normal_map", "read_image", "save_height", "save_image",
           "save_normal_map", "srgb_to_linear"]

#: the default relief scale of a material loaded from a file or folder
FILE_SCALE = 0.05

Normalize = Literal["none", "minmax", "percentile"]
NORMALIZE: tuple[str, ...] = ("none", "minmax", "percentile")
#: The percentiles ``normalize="percentile"`` stretches to 0 and 1 (outliers are clipped).
PERCENTILES = (1.0, 99.0)
#: Rec. 709 luma weights (on the stored values).
LUMA = np.array([0.2126, 0.7152, 0.0722])

_PNG = b"\x89PNG\r\n\x1a\n"
_NPY = b"\x93NUMPY"
_TIFF = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")
_HEIGHT_SUFFIXES = (".png", ".tif", ".tiff", ".npy")

PathLike = str | os.PathLike[str]


# ------------------------------------------------------------------------------ decoding


def _check_size(rows: int, cols: int, path: Path) -> None:
    if rows < 1 or cols < 1:
        raise ValueError(f"{path}: the image is empty ({cols}x{rows})")
    if rows > MAX_SIDE or cols > MAX_SIDE:
        raise ValueError(f"{path}: the image is {cols}x{rows}, larger than the limit of "
                         f"{MAX_SIDE}x{MAX_SIDE} texels")


def _read_png(path: Path, data: bytes) -> np.ndarray:
    import imagecodecs

    # the IHDR chunk comes first: width and height are its first two big-endian words
    if len(data) < 33 or data[12:16] != b"IHDR":
        raise ValueError(f"{path}: not a readable PNG image (no IHDR header; truncated?)")
    cols, rows = struct.unpack(">II", data[16:24])
    _check_size(rows, cols, path)
    try:
        return np.asarray(imagecodecs.png_decode(data))
    except Exception as error:  # libpng reports truncation and corruption as PngError
        raise ValueError(f"{path}: truncated or corrupt PNG ({error})") from None


def _read_tiff(path: Path) -> np.ndarray:
    import tifffile

    try:
        with tifffile.TiffFile(path) as tif:
            page = tif.pages.first
            size = int(page.imagelength), int(page.imagewidth)
            if 1 <= size[0] <= MAX_SIDE and 1 <= size[1] <= MAX_SIDE:  # else refused below
                array = np.asarray(page.asarray())
            axes = page.axes
    except Exception as error:  # tifffile raises TiffFileError, ValueError, struct/zlib errors
        raise ValueError(f"{path}: truncated or corrupt TIFF ({error})") from None
    _check_size(*size, path)
    if axes.startswith("S") and array.ndim == 3:  # separate colour planes → interleaved
        array = np.moveaxis(array, 0, -1)
    return array


def _read_npy(path: Path) -> np.ndarray:
    try:
        header = np.load(path, mmap_mode="r", allow_pickle=False)
        shape = header.shape
    except Exception as error:
        raise ValueError(f"{path}: not a readable .npy array ({error})") from None
    if len(shape) not in (2, 3):
        raise ValueError(f"{path}: a height array must be (H, W) or (H, W, C), got {shape}")
    _check_size(shape[0], shape[1], path)
    return np.array(header)


def _read_pillow(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        image = Image.open(path)
    except UnidentifiedImageError:
        raise ValueError(f"{path}: not an image (no reader recognises its content)") from None
    with image:
        cols, rows = image.size
        _check_size(rows, cols, path)
        try:
            image.load()
        except (OSError, SyntaxError, EOFError) as error:
            raise ValueError(f"{path}: truncated or corrupt image ({error})") from None
        mode = image.mode
        if mode == "P":
            image = image.convert("RGBA" if "transparency" in image.info else "RGB")
        elif mode == "PA":
            image = image.convert("RGBA")
        elif mode == "1":
            image = image.convert("L")
        elif mode in ("CMYK", "YCbCr", "LAB", "HSV"):
            image = image.convert("RGB")
        array = np.asarray(image)
    if mode.startswith("I;16"):
        array = array.astype(np.uint16)
    return array


def read_image(path: PathLike) -> np.ndarray:
    """Decode an image or ``.npy`` file into an array in the file's own row order.

    Parameters
    ----------
    path : str or os.PathLike
        A PNG, TIFF, ``.npy`` or any image Pillow reads; recognised by content.

    Returns
    -------
    numpy.ndarray
        (H, W) or (H, W, C), with the stored dtype (``uint8``, ``uint16``, ``float32`` …); for
        images the first row is the file's top row (not yet flipped).

    Raises
    ------
    ValueError
        Not an image, truncated or corrupt, empty, or larger than :data:`MAX_SIDE`.
    FileNotFoundError
        No such file.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path} is a folder, not an image")
    with path.open("rb") as stream:
        magic = stream.read(8)
    if not magic:
        raise ValueError(f"{path}: the file is empty (0 bytes), not an image")
    if magic.startswith(_PNG):
        array = _read_png(path, path.read_bytes())
    elif magic.startswith(_NPY):
        array = _read_npy(path)
    elif magic[:4] in _TIFF:
        array = _read_tiff(path)
    else:
        array = _read_pillow(path)
    if array.ndim == 3 and array.shape[2] == 1:
        array = array[..., 0]
    if array.ndim not in (2, 3) or (array.ndim == 3 and array.shape[2] > 4):
        raise ValueError(f"{path}: unsupported image layout {array.shape}")
    return array


def _is_array_file(path: Path) -> bool:
    with path.open("rb") as stream:
        return stream.read(6) == _NPY


def _unit_values(array: np.ndarray) -> np.ndarray:
    """Stored values as float64: unsigned integers over their full range to [0, 1]; floats and
    signed integers as they are (checked against [0, 1] by :func:`_in_unit_range`)."""
    if array.dtype == np.bool_:
        return array.astype(np.float64)
    if np.issubdtype(array.dtype, np.unsignedinteger):
        return array / float(np.iinfo(array.dtype).max)
    if np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer):
        return array.astype(np.float64)
    raise ValueError(f"cannot read values from {array.dtype} data")


def _in_unit_range(values: np.ndarray, path: Path, what: str, normalize: str | None
                   ) -> np.ndarray:
    """The one rule for values outside [0, 1]: min–max normalised with a note (``None``, the
    default), or refused (``"none"``)."""
    low, high = float(values.min()), float(values.max())
    if low >= 0.0 and high <= 1.0:
        return values
    if normalize == "none":
        raise ValueError(f"{path}: {what} lie in [{low:g}, {high:g}], outside [0, 1]; "
                         "pass normalize='minmax' or 'percentile'")
    note(f"{path}: {what} lie in [{low:g}, {high:g}], outside [0, 1]: min–max normalised to "
         "[0, 1]", stacklevel=4)
    return _stretch(values, low, high)


def _stretch(values: np.ndarray, low: float, high: float) -> np.ndarray:
    if high - low <= 0.0:  # a constant image has no range to stretch: it is flat ground
        return np.zeros_like(values)
    return np.clip((values - low) / (high - low), 0.0, 1.0)


_CHANNELS = {"r": 0, "g": 1, "b": 2}


def _select_channel(values: np.ndarray, channel: str | int | None, path: Path) -> np.ndarray:
    """One plane of heights: luma by default, a named channel, or a stored channel by index."""
    count = 1 if values.ndim == 2 else values.shape[2]
    planes = values[..., None] if values.ndim == 2 else values
    has_alpha = count in (2, 4)
    colour = planes[..., : count - 1] if has_alpha else planes
    if isinstance(channel, (int, np.integer)) and not isinstance(channel, bool):
        if not 0 <= channel < count:
            raise ValueError(f"{path}: channel {channel} out of range for {count} channel(s)")
        return planes[..., channel]
    if channel is None or channel == "luma":
        return colour[..., 0] if colour.shape[2] == 1 else colour @ LUMA
    if channel == "a":
        if not has_alpha:
            raise ValueError(f"{path}: the image has no alpha channel")
        return planes[..., -1]
    if channel in _CHANNELS:
        # a grey image's r, g and b are its grey
        return colour[..., 0] if colour.shape[2] == 1 else colour[..., _CHANNELS[channel]]
    raise ValueError(f"channel must be None, 'luma', 'r', 'g', 'b', 'a' or an index, "
                     f"got {channel!r}")


def _normalized(values: np.ndarray, normalize: str | None, path: Path) -> np.ndarray:
    if normalize in (None, "none"):
        return _in_unit_range(values, path, "heights", normalize)
    if normalize == "minmax":
        low, high = float(values.min()), float(values.max())
    else:
        low, high = (float(p) for p in np.percentile(values, PERCENTILES))
    return _stretch(values, low, high)


def load_height(
    path: PathLike,
    *,
    depth: bool = False,
    normalize: Normalize | None = None,
    channel: str | int | None = None,
    addressing: Literal["wrap", "clamp"] = "wrap",
) -> HeightField:
    """Load a height map (or a depth map) from an image or ``.npy`` file.

    Parameters
    ----------
    path : str or os.PathLike
        PNG or TIFF (8/16-bit integer, 32-bit float), grey, RGB, RGBA or palette; any image
        Pillow reads; or a ``.npy`` array (taken in array order, not flipped).
    depth : bool, optional
        The file is a depth map (1 = deepest): heights are ``1 − d`` (DESIGN §2).
    normalize : {None, "none", "minmax", "percentile"}, optional
        ``None`` (default): the module's rule — unsigned integers over their full range, other
        values as they are if in [0, 1], else min–max normalised with a
        :class:`~reliefkit._notes.Note` warning. ``none``: values outside [0, 1] are an error.
        ``minmax``: stretch min…max to 0…1. ``percentile``: stretch the 1st…99th percentiles to
        0…1 and clip. Applied before ``depth``.
    channel : {None, "luma", "r", "g", "b", "a"} or int, optional
        Which channel holds the heights; by default the Rec. 709 luma of a colour image.
    addressing : {"wrap", "clamp"}, optional
        The height field's addressing.

    Returns
    -------
    HeightField
        Row 0 at v ≈ 0: the file's top row is the highest v. Named after the file.

    Raises
    ------
    ValueError
        Not an image, truncated, empty, NaN or infinite values, larger than :data:`MAX_SIDE`,
        values outside [0, 1] with ``normalize="none"``.
    """
    path = Path(path)
    if normalize is not None and normalize not in NORMALIZE:
        raise ValueError(f"normalize must be one of {NORMALIZE}, got {normalize!r}")
    array = read_image(path)
    values = _unit_values(array)
    values = _select_channel(values, channel, path)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{path}: heights must be finite (found NaN or infinity)")
    values = _normalized(values, normalize, path)
    if depth:
        values = 1.0 - values
    if not _is_array_file(path):
        values = np.flipud(values)
    return HeightField(values, addressing, name=path.stem)


# ------------------------------------------------------------------------------ colour


def srgb_to_linear(encoded: npt.ArrayLike) -> np.ndarray:
    """The sRGB decoding curve (IEC 61966-2-1) for values in [0, 1]."""
    c = np.asarray(encoded, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear: npt.ArrayLike) -> np.ndarray:
    """The sRGB encoding curve (IEC 61966-2-1) for values in [0, 1]."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


def load_image_rgb(path: PathLike, *, flip_rows: bool = True) -> np.ndarray:
    """Load a colour texture as linear RGB.

    Parameters
    ----------
    path : str or os.PathLike
        Any image :func:`read_image` reads. Unsigned integer images are taken as sRGB-encoded
        (over their full range) and decoded; float and signed images (TIFF, ``.npy``) as linear
        already, min–max normalised with a note when they leave [0, 1] (the module's rule).
    flip_rows : bool, optional
        Flip so that row 0 is v ≈ 0 (default, as for heights; a ``.npy`` is never flipped).

    Returns
    -------
    numpy.ndarray
        (H, W, 3) float32 linear RGB in [0, 1]. Grey is repeated into RGB; alpha is dropped.
    """
    path = Path(path)
    array = read_image(path)
    values = _unit_values(array)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{path}: colours must be finite (found NaN or infinity)")
    if np.issubdtype(array.dtype, np.unsignedinteger) or array.dtype == np.bool_:
        linear = srgb_to_linear(values)
    else:
        linear = _in_unit_range(values, path, "linear colours", None)
    if linear.ndim == 2:
        linear = linear[..., None]
    if linear.shape[2] in (2, 4):
        linear = linear[..., :-1]
    if linear.shape[2] == 1:
        linear = np.repeat(linear, 3, axis=2)
    if flip_rows and not _is_array_file(path):
        linear = np.flipud(linear)
    return np.ascontiguousarray(linear, dtype=np.float32)


# ------------------------------------------------------------------------------ writing


def _suffix(path: Path, allowed: tuple[str, ...]) -> str:
    suffix = path.suffix.lower()
    if suffix not in allowed:
        raise ValueError(f"{path}: cannot write {suffix or 'a file without suffix'}; "
                         f"use one of {', '.join(allowed)}")
    return suffix


def _quantize(values: np.ndarray, bits: int) -> np.ndarray:
    top = (1 << bits) - 1
    return np.rint(np.clip(values, 0.0, 1.0) * top).astype(np.uint8 if bits == 8 else np.uint16)


def _write_raster(path: Path, array: np.ndarray) -> None:
    """Write an array whose row 0 is the file's top row, atomically, by suffix."""
    suffix = path.suffix.lower()
    with atomic_path(path) as tmp:
        if suffix == ".png":
            import imagecodecs

            tmp.write_bytes(imagecodecs.png_encode(np.ascontiguousarray(array)))
        elif suffix in (".tif", ".tiff"):
            import tifffile

            photometric = "rgb" if array.ndim == 3 else "minisblack"
            tifffile.imwrite(tmp, np.ascontiguousarray(array), photometric=photometric)
        else:  # .npy
            with tmp.open("wb") as stream:
                np.save(stream, array, allow_pickle=False)


def save_height(path: PathLike, field_or_array: HeightField | npt.ArrayLike, *,
                bits: int = 16) -> None:
    """Save heights as a grey PNG or TIFF (top row = highest v) or a ``.npy`` (array order).

    Parameters
    ----------
    path : str or os.PathLike
        ``.png`` (8 or 16 bits), ``.tif``/``.tiff`` (8, 16, or 32 = float32) or ``.npy``
        (float32 whatever ``bits``).
    field_or_array : HeightField or (H, W) array_like
        Heights in [0, 1], row 0 at v ≈ 0.
    bits : {8, 16, 32}, optional
        Bit depth (default 16). 32 writes float32 (TIFF only).

    Notes
    -----
    Written atomically (:func:`reliefkit._atomic.atomic_path`). Integer files quantise to
    ``round(h·(2^bits − 1))``, so a reload is within half a step of the original.
    """
    path = Path(path)
    suffix = _suffix(path, _HEIGHT_SUFFIXES)
    field = field_or_array if isinstance(field_or_array, HeightField) \
        else HeightField(field_or_array)
    heights = field.heights
    if suffix == ".npy":
        _write_raster(path, np.asarray(heights, dtype=np.float32))
        return
    if bits not in (8, 16, 32) or (bits == 32 and suffix == ".png"):
        raise ValueError(f"bits must be 8 or 16 for PNG, 8, 16 or 32 for TIFF; got {bits}")
    flipped = np.flipud(heights)
    _write_raster(path, flipped.astype(np.float32) if bits == 32 else _quantize(flipped, bits))


def save_normal_map(path: PathLike, normals: npt.ArrayLike, *, bits: int = 8,
                    convention: Convention = "opengl") -> None:
    """Save a normal map as an RGB PNG or TIFF, ``[-1, 1] → [0, 2^bits − 1]``.

    Parameters
    ----------
    path : str or os.PathLike
        ``.png`` or ``.tif``/``.tiff``.
    normals : (H, W, 3) array_like
        Unit normals in reliefkit's convention (OpenGL: green = +v), row 0 at v ≈ 0.
    bits : {8, 16}, optional
        Bit depth (default 8).
    convention : {"opengl", "directx"}, optional
        The file's convention: ``directx`` stores green flipped.
    """
    path = Path(path)
    _suffix(path, (".png", ".tif", ".tiff"))
    encoded = encode_normal_map(to_convention(normals, convention), bits=bits)
    _write_raster(path, np.flipud(encoded))


def load_normal_map(path: PathLike, *, convention: Convention = "opengl") -> np.ndarray:
    """Load a tangent-space normal map into reliefkit's convention (OpenGL, row 0 at v ≈ 0).

    Parameters
    ----------
    path : str or os.PathLike
        An 8- or 16-bit RGB(A) image (alpha ignored), a float image in [0, 1] encoding, or a
        float image of the vectors themselves (negative values present; read with a note).
    convention : {"opengl", "directx"}, optional
        The file's convention; ``directx`` maps have green flipped back on load.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) float32 unit vectors.
    """
    path = Path(path)
    array = read_image(path)
    if array.ndim != 3 or array.shape[2] < 3:
        raise ValueError(f"{path}: a normal map needs three colour channels, got {array.shape}")
    rgb = array[..., :3]
    if np.issubdtype(rgb.dtype, np.floating):
        vectors = rgb.astype(np.float64)
        if not np.all(np.isfinite(vectors)) or vectors.max() > 1.0 or vectors.min() < -1.0:
            raise ValueError(f"{path}: a float normal map must hold [0, 1]-encoded values or "
                             "the vectors themselves in [-1, 1]")
        if vectors.min() >= 0.0:
            vectors = 2.0 * vectors - 1.0
        else:
            note(f"{path}: the float normal map has negative values: read as the normal "
                 "vectors themselves, not (n + 1) / 2", stacklevel=3)
        length = np.linalg.norm(vectors, axis=-1, keepdims=True)
        if np.any(length < 1e-6) or np.any(vectors[..., 2] <= 0.0):
            raise ValueError(f"{path}: a normal map's vectors must point out of the surface "
                             "(z > 0)")
        normals = (vectors / length).astype(np.float32)
    elif rgb.dtype in (np.uint8, np.uint16):
        try:
            normals = decode_normal_map(rgb)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
    else:
        raise ValueError(f"{path}: cannot read normals from {rgb.dtype} values")
    if not _is_array_file(path):
        normals = np.flipud(normals)
    return np.ascontiguousarray(to_convention(normals, convention))


def save_image(path: PathLike, image: npt.ArrayLike, *, bits: int = 8, srgb: bool = True,
               flip_rows: bool = True) -> None:
    """Save a linear-RGB (or grey) image as an 8- or 16-bit PNG (or TIFF).

    Parameters
    ----------
    path : str or os.PathLike
        ``.png``, ``.tif`` or ``.tiff``.
    image : (H, W, 3) or (H, W) array_like
        Linear values in [0, 1] (clipped; NaN is written as 0).
    bits : {8, 16}, optional
        Bit depth (default 8).
    srgb : bool, optional
        Encode with the sRGB curve (default); ``False`` stores the values as they are.
    flip_rows : bool, optional
        Row 0 is v ≈ 0 and goes to the bottom of the file (default, the texture convention of
        :func:`load_image_rgb`); pass ``False`` for an image whose row 0 is its top row (a
        screen image).
    """
    path = Path(path)
    _suffix(path, (".png", ".tif", ".tiff"))
    if bits not in (8, 16):
        raise ValueError(f"bits must be 8 or 16, got {bits}")
    array = np.nan_to_num(np.asarray(image, dtype=np.float64), nan=0.0)
    if array.ndim == 3 and array.shape[2] == 1:
        array = array[..., 0]
    if not (array.ndim == 2 or (array.ndim == 3 and array.shape[2] == 3)):
        raise ValueError(f"an image must have shape (H, W, 3) or (H, W), got {array.shape}")
    if array.shape[0] < 1 or array.shape[1] < 1:
        raise ValueError(f"an image must not be empty, got shape {array.shape}")
    encoded = linear_to_srgb(array) if srgb else np.clip(array, 0.0, 1.0)
    if flip_rows:
        encoded = np.flipud(encoded)
    _write_raster(path, _quantize(encoded, bits))


# ------------------------------------------------------------------------------ materials

# file-name patterns of a material folder's maps (case-insensitive), most specific first
_MAPS: tuple[tuple[str, re.Pattern[str]], ...] = tuple(
    (role, re.compile(pattern, re.IGNORECASE)) for role, pattern in (
        ("normal_dx", r"[_\-.]normal[_\-]?(dx|directx)"),
        ("normal_gl", r"[_\-.]normal"),
        ("depth", r"[_\-.]depth([_\-.]|$)"),
        ("height", r"[_\-.](height|disp|bump)"),
        ("albedo", r"[_\-.](albedo|basecolor|base_color|color|colour|diffuse|diff)([_\-.]|$)"),
    )
)
_IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".npy", ".jpg", ".jpeg", ".bmp", ".webp", ".tga")


def _classify(path: Path) -> str | None:
    """The role of a file in a material folder by its name, or None."""
    if path.suffix.lower() not in _IMAGE_SUFFIXES:
        return None
    stem = "_" + path.stem  # so that a bare "height.png" matches the separators too
    for role, pattern in _MAPS:
        if pattern.search(stem):
            return role
    return None


def material_maps(folder: PathLike) -> dict[str, Path]:
    """The maps found in a material folder by file name: height/depth, albedo, normal.

    Returns
    -------
    dict
        Keys among ``height``, ``depth``, ``albedo``, ``normal_gl``, ``normal_dx``; the first
        file in name order wins where several match one role.
    """
    found: dict[str, Path] = {}
    for path in sorted(Path(folder).iterdir()):
        role = _classify(path) if path.is_file() else None
        if role and role not in found:
            found[role] = path
    return found


def _grey_albedo(field: HeightField) -> np.ndarray:
    # a material without a colour map shows its relief in a mid grey (linear 0.18 ≈ sRGB 0.46)
    return np.full((*field.shape, 3), 0.18, dtype=np.float32)


def load_material(
    path_or_name: PathLike,
    *,
    depth: bool | None = None,
    scale: float | None = None,
    normalize: Normalize | None = None,
    addressing: Literal["wrap", "clamp"] = "wrap",
) -> Material:
    """A material from a built-in name, a height-map file, or a folder of maps.

    Parameters
    ----------
    path_or_name : str or os.PathLike
        A built-in name (:func:`reliefkit.materials.names`); an image or ``.npy`` file, read as
        the height map; or a folder whose maps are recognised by name, case-insensitive:
        ``*_height*.*``, ``*_disp*.*`` (``_displacement``), ``*_bump*.*`` (heights),
        ``*_depth.*`` (a depth map), ``*_albedo.*``, ``*_basecolor.*``, ``*_color.*``,
        ``*_diffuse.*`` (colour, sRGB; a ``_2K``-style suffix may follow), ``*_normal*.*``
        (OpenGL normals) and ``*_normal_dx*.*`` (DirectX normals). Also ``-`` or ``.`` before the
        role, and a bare ``height.png`` etc. Other files (roughness, AO, …) are ignored.
    depth : bool, optional
        ``True``: the height image is a depth map (``h = 1 − d``). ``None`` or ``False``: decided
        by the file name (a ``*_depth.*`` map is converted, others are heights).
    scale : float, optional
        The material's ``default_scale`` (default 0.05 for files; a built-in's own otherwise).
    normalize : {None, "none", "minmax", "percentile"}, optional
        For the height map (see :func:`load_height`); by default the module's rule: float or
        signed values outside [0, 1] (a displacement map in world units) are min–max normalised
        with a note.
    addressing : {"wrap", "clamp"}, optional
        For a file or folder: the height field's addressing.

    Returns
    -------
    Material
        With ``normal=None`` unless the folder has a normal map, and a grey albedo unless it has a
        colour map.

    Raises
    ------
    ValueError
        An unknown name (the message lists the built-ins), or a folder without a height map.
    """
    from .builtin import builtin, is_builtin, names

    text = os.fspath(path_or_name)
    path = Path(text)
    if not path.exists():
        if is_builtin(text):
            material = builtin(text)
            if scale is None:
                return material
            return Material(material.name, material.height, material.albedo, material.normal,
                            default_scale=scale, description=material.description)
        raise ValueError(f"{text!r} is neither a built-in material ({', '.join(names())}) "
                         "nor an existing file or folder")
    maps: dict[str, Path]
    if path.is_dir():
        maps = material_maps(path)
        if "height" not in maps and "depth" not in maps:
            raise ValueError(f"{path}: no height map found (expected a file named like "
                             "*_height.png, *_disp.png, *_displacement.png or *_depth.png)")
    else:
        maps = {"depth" if _classify(path) == "depth" else "height": path}
    height_path = maps.get("height", maps.get("depth"))
    assert height_path is not None
    is_depth = bool(depth) or ("height" not in maps)
    field = load_height(height_path, depth=is_depth, normalize=normalize,
                        addressing=addressing)
    albedo = load_image_rgb(maps["albedo"]) if "albedo" in maps else _grey_albedo(field)
    normal = None
    if "normal_dx" in maps:
        normal = load_normal_map(maps["normal_dx"], convention="directx")
    elif "normal_gl" in maps:
        normal = load_normal_map(maps["normal_gl"])
    name = path.name if path.is_dir() else path.stem
    parts = [f"height from {height_path.name}" + (" (depth map)" if is_depth else "")]
    if "albedo" in maps:
        parts.append(f"albedo from {maps['albedo'].name}")
    if normal is not None:
        parts.append(f"normals from {maps.get('normal_dx', maps.get('normal_gl')).name}")
    return Material(name, field, albedo, normal,
                    default_scale=FILE_SCALE if scale is None else scale,
                    description="; ".join(parts))
