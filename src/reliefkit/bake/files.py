"""The image files of a bake: 8- and 16-bit PNG for unorm texels, OpenEXR for float32.

Every file is written as image files are (DESIGN §2): its top row is the highest v, so the array
(row 0 at v ≈ 0) is flipped on write and back on read. Texels are stored exactly: a unorm map's
integer codes go into the PNG as they are (libpng through imagecodecs writes 16-bit grey, RGB and
RGBA, which Pillow cannot), float32 maps go into OpenEXR's 32-bit FLOAT channels, and reading a
file back gives the same codes and floats bit for bit.

Channel layout. PNG holds 1, 3 or 4 channels and EXR readers (three.js's ``EXRLoader`` among
them) expect Y, RGB or RGBA, so a 2-channel map is written as RGB with a zero third channel (not
as grey + alpha, which engines premultiply or drop); :data:`FILE_CHANNELS` says which, and the
sidecar records it for each file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..materials.maps import UNORM_MAX, Encoding, codes

#: the channels a file holds for a map of 1–4 channels (the 2-channel map gets a zero blue)
FILE_CHANNELS: dict[int, str] = {1: "R", 2: "RGB", 3: "RGB", 4: "RGBA"}
#: the file suffix of each encoding
SUFFIX: dict[str, str] = {"unorm8": ".png", "unorm16": ".png", "float32": ".exr"}
_EXR_NAMES = {1: ("Y",), 3: ("R", "G", "B"), 4: ("R", "G", "B", "A")}


def _file_layout(array: np.ndarray) -> np.ndarray:
    """(H, W) or (H, W, C) in array order → the file's layout: rows flipped, 2 channels padded."""
    out = np.flipud(array)
    if out.ndim == 3 and out.shape[2] == 1:
        out = out[..., 0]
    if out.ndim == 3 and out.shape[2] == 2:
        out = np.concatenate([out, np.zeros_like(out[..., :1])], axis=2)
    return np.ascontiguousarray(out)


def encode(level: np.ndarray, encoding: Encoding) -> bytes:
    """The file bytes of one level (float32 values already quantised to ``encoding``)."""
    if level.ndim == 3 and level.shape[2] > 4:
        raise ValueError(f"a texture file holds at most 4 channels, got {level.shape[2]}")
    if encoding == "float32":
        return _exr_bytes(_file_layout(np.asarray(level, dtype=np.float32)))
    if encoding not in UNORM_MAX:
        raise ValueError(f"encoding must be one of unorm8, unorm16, float32, got {encoding!r}")
    import imagecodecs

    return bytes(imagecodecs.png_encode(_file_layout(codes(level, encoding))))


def _exr_bytes(array: np.ndarray) -> bytes:
    import tempfile

    import OpenEXR

    planes = array[..., None] if array.ndim == 2 else array
    names = _EXR_NAMES[planes.shape[2]]
    channels = {name: np.ascontiguousarray(planes[..., k]) for k, name in enumerate(names)}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    # the bindings write to a path only
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "level.exr"
        OpenEXR.File(header, channels).write(str(path))
        return path.read_bytes()


def decode(path: Path, encoding: Encoding, channels: int) -> np.ndarray:
    """One level read back: float32 values in array order, (H, W) or (H, W, C).

    unorm codes become ``code / (2^bits − 1)`` in float32, the values the baked map held
    (:func:`reliefkit.materials.maps.quantize` makes exactly these).
    """
    if encoding == "float32":
        array = _read_exr(path)
    else:
        array = _read_png(path, encoding)
    planes = array[..., None] if array.ndim == 2 else array
    if planes.shape[2] < channels:
        raise ValueError(f"{path}: {planes.shape[2]} channel(s) in the file, {channels} expected")
    out = np.flipud(planes[..., :channels])
    if channels == 1:
        out = out[..., 0]
    return np.ascontiguousarray(out, dtype=np.float32)


def _read_png(path: Path, encoding: str) -> np.ndarray:
    import imagecodecs

    try:
        array = np.asarray(imagecodecs.png_decode(path.read_bytes()))
    except Exception as error:  # libpng reports truncation and corruption as PngError
        raise ValueError(f"{path}: truncated or corrupt PNG ({error})") from None
    dtype = np.uint8 if encoding == "unorm8" else np.uint16
    if array.dtype != dtype:
        raise ValueError(f"{path}: {array.dtype} texels, {encoding} expected")
    top = UNORM_MAX[encoding]
    return (array.astype(np.float64) / top).astype(np.float32)


def _read_exr(path: Path) -> np.ndarray:
    import OpenEXR

    try:
        planes = OpenEXR.File(str(path), separate_channels=True).channels()
    except Exception as error:  # the bindings raise RuntimeError on a damaged file
        raise ValueError(f"{path}: truncated or corrupt EXR ({error})") from None
    for names in _EXR_NAMES.values():
        if set(names) == set(planes):
            stack = [np.asarray(planes[name].pixels) for name in names]
            if any(plane.dtype != np.float32 for plane in stack):
                raise ValueError(f"{path}: 32-bit float channels expected")
            return np.stack(stack, axis=-1)
    raise ValueError(f"{path}: channels {sorted(planes)}, expected Y, RGB or RGBA")
