"""Saving renders: PNG (sRGB, 8- or 16-bit), JPEG (sRGB, 8-bit), OpenEXR (linear float32) and
``.npy`` (linear float32), and the AOVs as ``.npy``; every file written atomically.

PNG is written by a small encoder here (RGB, 8 or 16 bits per channel, no filter, zlib at a fixed
level) because Pillow does not write 16-bit RGB; the bytes depend only on the pixels, so equal
images give byte-identical files. JPEG goes through Pillow; EXR through the OpenEXR project's
own Python bindings (``OpenEXR``), as 32-bit float R, G, B channels with lossless ZIP
compression, so the linear image reads back bit for bit.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .._atomic import atomic_path, write_bytes
from .result import RenderResult


def linear_to_srgb(linear: npt.ArrayLike) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) of linear values, clipped to [0, 1]."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_to_linear(encoded: npt.ArrayLike) -> np.ndarray:
    """Inverse of :func:`linear_to_srgb`, for values in [0, 1]."""
    x = np.clip(np.asarray(encoded, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def quantize(image: npt.ArrayLike, bits: int = 8) -> np.ndarray:
    """Linear RGB (H, W, 3) to sRGB-encoded uint8 (bits=8) or uint16 (bits=16)."""
    if bits not in (8, 16):
        raise ValueError(f"PNG bit depth must be 8 or 16, got {bits!r}")
    array = np.asarray(image)
    if array.ndim != 3 or array.shape[2] != 3:
        raise ValueError(f"an image must have shape (H, W, 3), got {array.shape}")
    top = 255 if bits == 8 else 65535
    encoded = np.rint(linear_to_srgb(np.nan_to_num(array, nan=0.0)) * top)
    return encoded.astype(np.uint8 if bits == 8 else np.uint16)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def encode_png(pixels: np.ndarray) -> bytes:
    """PNG bytes of uint8 or uint16 pixels (H, W, 3) or (H, W) (grey), row 0 at the top."""
    if pixels.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"PNG pixels must be uint8 or uint16, got {pixels.dtype}")
    if pixels.ndim == 2:
        colour_type = 0
    elif pixels.ndim == 3 and pixels.shape[2] == 3:
        colour_type = 2
    else:
        raise ValueError(f"PNG pixels must be (H, W) or (H, W, 3), got {pixels.shape}")
    height, width = pixels.shape[:2]
    if height < 1 or width < 1:
        raise ValueError(f"cannot write an empty image ({width}x{height})")
    depth = 8 if pixels.dtype == np.uint8 else 16
    big_endian = pixels.astype(pixels.dtype.newbyteorder(">"), copy=False)
    rows = big_endian.reshape(height, -1).view(np.uint8)
    # filter type 0 (None) before each row
    raw = np.concatenate([np.zeros((height, 1), dtype=np.uint8), rows], axis=1).tobytes()
    header = struct.pack(">IIBBBBB", width, height, depth, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header)
            + _chunk(b"IDAT", zlib.compress(raw, 6)) + _chunk(b"IEND", b""))


def save_png(path: str | os.PathLike[str], image: npt.ArrayLike, *, bits: int = 8) -> Path:
    """Write a linear RGB image (H, W, 3) as an sRGB PNG, atomically; returns the path."""
    target = Path(path)
    write_bytes(target, encode_png(quantize(image, bits)))
    return target


def save_jpeg(path: str | os.PathLike[str], image: npt.ArrayLike, *, quality: int = 95) -> Path:
    """Write a linear RGB image (H, W, 3) as an sRGB JPEG (8-bit, Pillow), atomically."""
    from PIL import Image

    if not 1 <= int(quality) <= 100:
        raise ValueError(f"JPEG quality must lie in [1, 100], got {quality!r}")
    target = Path(path)
    buffer = io.BytesIO()
    # 4:4:4: a render's colour edges are what it is looked at for; no chroma subsampling
    Image.fromarray(quantize(image, 8), "RGB").save(buffer, format="JPEG", quality=int(quality),
                                                    subsampling=0)
    write_bytes(target, buffer.getvalue())
    return target


def save_exr(path: str | os.PathLike[str], image: npt.ArrayLike) -> Path:
    """Write a linear RGB image (H, W, 3) as an OpenEXR file of float32 R, G, B, atomically."""
    import OpenEXR

    array = np.asarray(image)
    if array.ndim != 3 or array.shape[2] != 3:
        raise ValueError(f"an image must have shape (H, W, 3), got {array.shape}")
    pixels = np.ascontiguousarray(np.nan_to_num(array, nan=0.0), dtype=np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    target = Path(path)
    with atomic_path(target) as tmp, OpenEXR.File(header, {"RGB": pixels}) as exr:
        exr.write(str(tmp))
    return target


def load_exr(path: str | os.PathLike[str]) -> np.ndarray:
    """The (H, W, 3) float32 linear RGB image of an OpenEXR file written by :func:`save_exr`."""
    import OpenEXR

    with OpenEXR.File(str(path)) as exr:
        channels = exr.channels()
        if "RGB" in channels:
            return np.asarray(channels["RGB"].pixels, dtype=np.float32)
        planes = [channels[name].pixels for name in ("R", "G", "B")]
    return np.stack(planes, axis=-1).astype(np.float32)


#: the image formats :func:`save_result` writes, by extension
IMAGE_SUFFIXES: tuple[str, ...] = (".png", ".jpg", ".jpeg", ".exr", ".npy")


def save_npy(path: str | os.PathLike[str], array: npt.ArrayLike) -> Path:
    """Write one array as ``.npy``, atomically."""
    target = Path(path)
    buffer = io.BytesIO()
    np.save(buffer, np.asarray(array), allow_pickle=False)
    write_bytes(target, buffer.getvalue())
    return target


def aov_paths(image_path: str | os.PathLike[str], names: list[str] | tuple[str, ...]
              ) -> dict[str, Path]:
    """Where the AOVs of an image go: ``out.png`` → ``out.uv.npy``, ``out.depth.npy``, …"""
    base = Path(image_path)
    stem = base.with_suffix("") if base.suffix else base
    return {name: stem.parent / f"{stem.name}.{name}.npy" for name in names}


def save_result(
    result: RenderResult,
    path: str | os.PathLike[str],
    *,
    bits: int = 8,
    aovs: bool = False,
) -> list[Path]:
    """Save the image of ``result`` (and, with ``aovs``, every AOV beside it); the paths written.

    The format follows the extension (:data:`IMAGE_SUFFIXES`): ``.png`` (sRGB, ``bits`` 8 or
    16), ``.jpg``/``.jpeg`` (sRGB, 8 bits), ``.exr`` (linear float32) or ``.npy`` (the linear
    float32 array).
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix == ".png":
        written = [save_png(target, result.image, bits=bits)]
    elif suffix in (".jpg", ".jpeg"):
        written = [save_jpeg(target, result.image)]
    elif suffix == ".exr":
        written = [save_exr(target, result.image)]
    elif suffix == ".npy":
        written = [save_npy(target, result.image)]
    else:
        raise ValueError(f"output must end in {', '.join(IMAGE_SUFFIXES)}, got {target.name!r}")
    if aovs:
        arrays = result.aovs()
        for name, aov_path in aov_paths(target, tuple(arrays)).items():
            written.append(save_npy(aov_path, arrays[name]))
    return written


__all__ = ["IMAGE_SUFFIXES", "aov_paths", "atomic_path", "encode_png", "linear_to_srgb",
           "load_exr", "quantize", "save_exr", "save_jpeg", "save_npy", "save_png", "save_result",
           "srgb_to_linear"]
