"""The moderngl side of the ``gl`` backend: one headless context per process, cached programs.

The context is a standalone EGL one (Mesa's llvmpipe where there is no GPU, a vendor driver
unchanged where there is one). Failing to make it is one clear error, :class:`GLUnavailableError`
(an ``OSError``, so the command line prints it as one line and exits 2).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import shaders
from ..materials.field import HeightField

#: texture formats for height maps: moderngl dtype and the bytes written per texel
HEIGHT_FORMATS: dict[str, str] = {"r32f": "f4", "r16": "nu2", "r8": "f1"}


class GLUnavailableError(OSError):
    """No OpenGL 3.3 context could be made (no EGL, no driver)."""


_CONTEXT = None
_PROGRAMS: dict[tuple[Any, ...], Any] = {}


def context():
    """The process's standalone OpenGL 3.3 context (made on first use)."""
    global _CONTEXT
    if _CONTEXT is None:
        import moderngl

        backend = os.environ.get("RELIEFKIT_GL_BACKEND", "egl")
        try:
            _CONTEXT = moderngl.create_standalone_context(require=330, backend=backend)
        except Exception as error:  # moderngl raises bare Exceptions from the loaders
            first_line = str(error).strip().splitlines()[0] if str(error).strip() else ""
            raise GLUnavailableError(
                f"no OpenGL 3.3 context ({backend}): {first_line or type(error).__name__}; "
                "install libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri or a GPU driver"
            ) from None
    return _CONTEXT


def use_context(ctx) -> None:
    """Make ``ctx`` (e.g. a window's, from ``moderngl.create_context()``) the backend's context.

    Programs compiled for the previous context are dropped.
    """
    global _CONTEXT
    _CONTEXT = ctx
    _PROGRAMS.clear()


def renderer_name() -> str:
    """The GL renderer string (e.g. ``llvmpipe (LLVM 15.0.6, 256 bits)``)."""
    return str(context().info["GL_RENDERER"])


def program(fragment: str, method: str | None, defines: Mapping[str, Any] | None = None,
            *, vertex: str = "passes/fullscreen.vert", glue: str | None = None):
    """A linked program for the pass ``fragment`` (with ``method`` traced in it), cached.

    ``glue`` replaces the registry-made uniforms and ``RK_TRACE`` call (a shader that is not
    a registered method, such as the benchmark's baseline). Where the driver has
    ``GL_ARB_texture_gather`` it is enabled and ``RK_GATHER`` and ``RK_GATHER_PACKED`` defined (a
    cell's four texels in one read, ``include/cells.glsl``, and a packed map's texel quad in one,
    ``iterative_robust.glsl``) unless ``defines`` sets ``RK_GATHER`` to ``False``.
    """
    key = (fragment, method, tuple(sorted((defines or {}).items())), vertex, glue)
    if key not in _PROGRAMS:
        ctx = context()
        version = "#version 330 core"
        frag_defines = dict(defines or {})
        if frag_defines.get("RK_GATHER", True) and "GL_ARB_texture_gather" in ctx.extensions:
            version += "\n#extension GL_ARB_texture_gather : require"
            frag_defines["RK_GATHER"] = True
            # a packed (R32UI) map's texel quad in one gather too; the exports read it with
            # texelFetch (SPIRV-Cross writes no HLSL gather of an integer texture)
            frag_defines["RK_GATHER_PACKED"] = True
        else:
            frag_defines.pop("RK_GATHER", None)
            frag_defines.pop("RK_GATHER_PACKED", None)
        if method is None:
            fragment_source = shaders.plain(fragment, frag_defines, version=version)
        else:
            fragment_source = shaders.program(fragment, method, frag_defines, version=version,
                                              glue=glue)
        _PROGRAMS[key] = ctx.program(vertex_shader=shaders.plain(vertex, defines),
                                     fragment_shader=fragment_source)
    return _PROGRAMS[key]


def set_uniforms(prog, values: Mapping[str, Any]) -> None:
    """Write ``values`` into ``prog``'s uniforms; names the compiler removed are skipped."""
    for name, value in values.items():
        if name in prog:
            prog[name].value = value


def height_texture(field: HeightField, fmt: str = "r32f", *, mipmaps: bool = True):
    """``field`` as a single-channel texture, linear filtering, REPEAT or CLAMP_TO_EDGE.

    Row ``i`` of the heights is uploaded as texture row ``i`` (v increases with i), which puts
    texel centres at ``((j + 0.5)/W, (i + 0.5)/H)`` as the CPU sampler has them.
    """
    import moderngl

    if fmt not in HEIGHT_FORMATS:
        raise ValueError(f"height texture format must be one of {tuple(HEIGHT_FORMATS)}, "
                         f"got {fmt!r}")
    rows, cols = field.shape
    heights = field.heights
    if fmt == "r32f":
        data = np.ascontiguousarray(heights, dtype=np.float32).tobytes()
    elif fmt == "r16":
        data = np.round(heights.astype(np.float64) * 65535.0).astype(np.uint16).tobytes()
    else:
        data = np.round(heights.astype(np.float64) * 255.0).astype(np.uint8).tobytes()
    ctx = context()
    texture = ctx.texture((cols, rows), 1, data, dtype=HEIGHT_FORMATS[fmt], alignment=1)
    texture.repeat_x = texture.repeat_y = field.wrap
    if mipmaps:
        texture.build_mipmaps()
        texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    else:
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
    return texture


def float_texture(array: np.ndarray):
    """An (H, W, C) float array as a nearest-filtered float32 texture (C in 1..4)."""
    import moderngl

    rows, cols, channels = array.shape
    texture = context().texture((cols, rows), channels,
                                np.ascontiguousarray(array, dtype=np.float32).tobytes(),
                                dtype="f4")
    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    texture.repeat_x = texture.repeat_y = False
    return texture


def grid_shape(count: int, max_width: int = 1024) -> tuple[int, int]:
    """(rows, columns) of the smallest grid of width ≤ ``max_width`` that holds ``count``."""
    cols = max(1, min(count, max_width))
    return -(-count // cols), cols


def array_texture(array: np.ndarray):
    """A (layers, H, W) float array as an R32F 2-D texture array, read with texelFetch."""
    import moderngl

    layers, rows, cols = array.shape
    texture = context().texture_array((cols, rows, layers), 1,
                                      np.ascontiguousarray(array, dtype=np.float32).tobytes(),
                                      dtype="f4", alignment=1)
    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return texture


def rg_texture(array: np.ndarray, wrap: bool, *, mipmaps: bool = True):
    """An (H, W, 2) float array (a cone map) as an RG32F texture, linear filtering."""
    return rgb_texture(array, wrap, mipmaps=mipmaps)


def rgb_texture(array: np.ndarray, wrap: bool, *, mipmaps: bool = True):
    """An (H, W, C) float array (albedo, normal map) as a float32 texture, linear filtering."""
    import moderngl

    rows, cols, channels = array.shape
    texture = context().texture((cols, rows), channels,
                                np.ascontiguousarray(array, dtype=np.float32).tobytes(),
                                dtype="f4", alignment=1)
    texture.repeat_x = texture.repeat_y = wrap
    if mipmaps:
        texture.build_mipmaps()
        texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    else:
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
    return texture


_MAP_DTYPES = {"unorm8": "f1", "unorm16": "nu2", "float32": "f4"}


def map_texture(spec):
    """A :class:`~reliefkit.materials.maps.TextureMap` uploaded as its encoding says.

    unorm maps go up as their integer texels (``GL_R8``/``GL_R16`` …, read as normalised
    floats), so the shader reads exactly the quantised values the CPU kernels use; explicit mip
    levels are written one by one; an ``array`` layout becomes a 2-D texture array, one layer
    per level.
    """
    import moderngl

    from ..materials.maps import codes

    ctx = context()

    def data(level: np.ndarray) -> bytes:
        if spec.encoding == "float32":
            return np.ascontiguousarray(level, dtype=np.float32).tobytes()
        return np.ascontiguousarray(codes(level, spec.encoding)).tobytes()

    rows, cols = spec.shape
    if spec.upload == "packed":
        # two 16-bit codes a texel, the first in the low half: R32UI, read unfiltered
        level = np.ascontiguousarray(codes(spec.levels[0], spec.encoding)).astype(np.uint32)
        packed = np.ascontiguousarray(level[..., 0] | (level[..., 1] << 16))
        texture = ctx.texture((cols, rows), 1, packed.tobytes(), dtype="u4", alignment=1)
        texture.repeat_x = texture.repeat_y = spec.wrap
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return texture
    dtype = _MAP_DTYPES[spec.encoding]
    if spec.layout == "array":
        payload = b"".join(data(level) for level in spec.levels)
        texture = ctx.texture_array((cols, rows, len(spec.levels)), spec.components, payload,
                                    dtype=dtype, alignment=1)
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return texture
    texture = ctx.texture((cols, rows), spec.components, data(spec.levels[0]), dtype=dtype,
                          alignment=1)
    texture.repeat_x = texture.repeat_y = spec.wrap
    nearest = spec.filtering == "nearest"
    if spec.mipmaps == "none":
        texture.filter = ((moderngl.NEAREST, moderngl.NEAREST) if nearest
                          else (moderngl.LINEAR, moderngl.LINEAR))
        return texture
    texture.build_mipmaps(max_level=len(spec.levels) - 1 if spec.mipmaps == "levels" else 1000)
    if spec.mipmaps == "levels":
        for k, level in enumerate(spec.levels[1:], start=1):
            texture.write(data(level), level=k, alignment=1)
    texture.filter = ((moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST) if nearest
                      else (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR))
    return texture
