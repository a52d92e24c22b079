"""Textures a method's shader samples besides the height map, described as an engine ships them.

A :class:`TextureMap` is one texture: its mip levels (level 0 first), the encoding of its texels
(8- or 16-bit unsigned normalised, or float), what each channel holds and how the shader decodes
it, the filtering, and how values were rounded to the encoding. The same description drives the
GL backend's upload (:func:`reliefkit.render.gl_context.map_texture`), the files that
``reliefkit bake`` writes and the loaders of exported shaders, so the texture a shader reads in a
test is the texture an engine loads.

Rounding is part of the contract: a map whose values bound the relief (a maximum, a cone that no
step may exceed) is rounded in the direction that keeps the bound — maxima up, cone ratios down —
so that a step taken from the stored value never passes a crossing the exact value would have
stopped at. :func:`quantize` does that rounding; a method quantises its maps when it builds them,
so the CPU reference traces the very values the GPU reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

Encoding = Literal["unorm8", "unorm16", "float32"]
Rounding = Literal["nearest", "up", "down"]

#: the largest code of each unsigned normalised encoding
UNORM_MAX: dict[str, int] = {"unorm8": 255, "unorm16": 65535}


def quantize(values: npt.ArrayLike, encoding: Encoding, rounding: Rounding = "nearest",
             ) -> np.ndarray:
    """``values`` in [0, 1] rounded to the texels of ``encoding``, as float32.

    Parameters
    ----------
    values : array_like
        Values in [0, 1] (clipped there for the unorm encodings).
    encoding : {"unorm8", "unorm16", "float32"}
        The texel format; ``float32`` only converts.
    rounding : {"nearest", "up", "down"}
        ``up`` never stores less than the value (maxima), ``down`` never more (cone ratios).

    Returns
    -------
    ndarray of float32
        Each value is ``code / UNORM_MAX`` for an integer code, so uploading it as that
        encoding is exact.

    Examples
    --------
    >>> round(float(quantize(0.5, "unorm8", "up")) * 255)
    128
    >>> round(float(quantize(0.5, "unorm8", "down")) * 255)
    127
    """
    array = np.asarray(values, dtype=np.float64)
    if encoding == "float32":
        return array.astype(np.float32)
    if encoding not in UNORM_MAX:
        raise ValueError(f"encoding must be one of unorm8, unorm16, float32, got {encoding!r}")
    top = UNORM_MAX[encoding]
    scaled = np.clip(array, 0.0, 1.0) * top
    if rounding == "up":
        steps = np.ceil(scaled)
    elif rounding == "down":
        steps = np.floor(scaled)
    elif rounding == "nearest":
        steps = np.rint(scaled)
    else:
        raise ValueError(f"rounding must be nearest, up or down, got {rounding!r}")
    steps = np.array(steps, dtype=np.float64, ndmin=1)  # a scalar too takes the corrections
    out = (steps / top).astype(np.float32)
    # float32 cannot hold every code/top exactly: where that crossed the value, one code further
    if rounding == "up":
        low = out.astype(np.float64) < array
        out[low] = (np.minimum(steps[low] + 1, top) / top).astype(np.float32)
    elif rounding == "down":
        high = out.astype(np.float64) > array
        out[high] = (np.maximum(steps[high] - 1, 0) / top).astype(np.float32)
    return out.reshape(array.shape)


def codes(values: npt.ArrayLike, encoding: Encoding) -> np.ndarray:
    """The integer texels (uint8 or uint16) of values already quantised to ``encoding``."""
    if encoding not in UNORM_MAX:
        raise ValueError(f"{encoding!r} has no integer codes")
    top = UNORM_MAX[encoding]
    dtype = np.uint8 if encoding == "unorm8" else np.uint16
    return np.rint(np.asarray(values, dtype=np.float64) * top).astype(dtype)


@dataclass(frozen=True, eq=False)
class TextureMap:
    """One texture of a method's shader, as built, uploaded, baked and shipped.

    Attributes
    ----------
    uniform : str
        The sampler's name in the shader (``rk_cone_map``).
    levels : tuple of ndarray
        Mip levels, level 0 first; each (H, W) or (H, W, C) float32, already quantised to
        ``encoding``. One level: the engine builds no mips (or ``mipmaps="auto"``: it may).
        For ``layout="array"`` each level is one layer of a 2-D texture array instead.
    encoding : {"unorm8", "unorm16", "float32"}
        Texel format per channel.
    channels : tuple of str
        What each channel holds, in order (``("height", "cone ratio")``).
    decode : str
        How the shader turns a read texel into the quantity it uses (one line, for headers).
    filtering : {"linear", "nearest"}
        Linear: read with the hardware's bilinear filter; nearest: read with ``texelFetch``.
    mipmaps : {"none", "auto", "levels"}
        ``auto``: standard box-filtered mips (the engine may generate them); ``levels``: exactly
        the given levels, read with an explicit level; ``none``: level 0 only.
    wrap : bool
        REPEAT (the height map tiles) or CLAMP_TO_EDGE.
    rounding : str
        How the values were rounded to the encoding and why that is safe (for headers).
    layout : {"2d", "array"}
        A 2-D texture with mips, or a 2-D texture array (one layer per level).
    upload : {"channels", "packed"}
        How the GPU holds it: one channel per named channel, in ``encoding``; or ``packed``,
        two ``unorm16`` channels in one 32-bit unsigned integer texel (``R32UI``: the first
        channel's code in the low 16 bits, the second's in the high; the bytes of an RG16 texel
        as they lie in memory), read with ``texelFetch``/``textureGather`` and decoded in the
        shader: a texel quad's every channel in one gather.
    """

    uniform: str
    levels: tuple[np.ndarray, ...]
    encoding: Encoding
    channels: tuple[str, ...]
    decode: str
    filtering: Literal["linear", "nearest"] = "linear"
    mipmaps: Literal["none", "auto", "levels"] = "none"
    wrap: bool = True
    rounding: str = "nearest"
    layout: Literal["2d", "array"] = "2d"
    upload: Literal["channels", "packed"] = "channels"

    def __post_init__(self) -> None:
        if not self.levels:
            raise ValueError(f"texture {self.uniform!r} has no levels")
        if self.upload == "packed" and (self.encoding != "unorm16" or len(self.channels) != 2
                                        or self.filtering != "nearest" or self.layout != "2d"
                                        or self.mipmaps != "none" or len(self.levels) != 1):
            raise ValueError(f"texture {self.uniform!r}: a packed upload holds two unorm16 "
                             "channels of one 2-D level, read without filtering")
        for level in self.levels:
            if level.dtype != np.float32:
                raise ValueError(f"texture {self.uniform!r}: levels must be float32")
            if (level.shape[2] if level.ndim == 3 else 1) != len(self.channels):
                raise ValueError(f"texture {self.uniform!r}: {len(self.channels)} channels "
                                 f"named, level of shape {level.shape}")

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of level 0."""
        return int(self.levels[0].shape[0]), int(self.levels[0].shape[1])

    @property
    def components(self) -> int:
        return len(self.channels)

    @property
    def nbytes(self) -> int:
        """Bytes as the encoding stores them (what an engine's memory holds)."""
        per = {"unorm8": 1, "unorm16": 2, "float32": 4}[self.encoding]
        return int(sum(level.size for level in self.levels) * per)

    def describe(self) -> str:
        """One line for a shader header: name, format, channels, mips, filtering."""
        fmt = {"unorm8": "8-bit unorm", "unorm16": "16-bit unorm", "float32": "32-bit float"}
        what = ", ".join(f"{'RGBA'[k]} = {name}" for k, name in enumerate(self.channels))
        mips = {"none": "no mips", "auto": "standard mips",
                "levels": f"{len(self.levels)} explicit levels"}[self.mipmaps]
        kind = "2-D array" if self.layout == "array" else "2-D"
        if self.upload == "packed":
            return (f"{self.uniform}: {kind}, R32UI (RG16 codes packed: {self.channels[0]} in "
                    f"bits 0-15, {self.channels[1]} in bits 16-31), no filtering; {mips}, "
                    f"{'REPEAT' if self.wrap else 'CLAMP_TO_EDGE'}; {self.decode}; "
                    f"{self.rounding}")
        return (f"{self.uniform}: {kind}, {fmt[self.encoding]}, {what}; {mips}, "
                f"{self.filtering} filtering, {'REPEAT' if self.wrap else 'CLAMP_TO_EDGE'}; "
                f"{self.decode}; {self.rounding}")
