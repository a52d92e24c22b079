"""The ``gl`` backend: every method's GLSL shader run through moderngl on a headless context.

:func:`trace` is the method-level entry point, the GPU twin of :func:`reliefkit.trace`: the same
rays go in (one fragment each, read from float textures), the method's shader runs once per ray,
and t, fetches, iterations and convergence come back from a float render target; uv is then
``P0 + t·V_uv`` in float64, as the CPU registry computes it.

References
----------
The paper (``docs/paper.md``), formulas (1)–(5); DESIGN §2 for the conventions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import methods as registry
from .. import shaders
from ..materials.field import HeightField
from ..materials.maps import TextureMap
from ..methods.hits import Hits
from ..methods.rays import make_rays
from . import gl_context
from .gl_context import GLUnavailableError, context, grid_shape
from .gl_textures import method_textures

__all__ = ["CPU_ONLY", "GLUnavailableError", "context", "shader_methods", "trace"]

#: registered methods that have no shader yet, and why (docs/shaders.md lists them)
CPU_ONLY: dict[str, str] = {}


def method_uniforms(method_name: str, resolved: dict[str, Any],
                    field: HeightField | None = None) -> dict[str, Any]:
    """``u_<param>`` uniform values for a method's resolved parameters, and with ``field`` the
    uniforms the map sets (``Method.map_uniforms``)."""
    method = registry.get(method_name)
    values = {p.name: resolved.get(p.name, p.default) for p in method.params}  # defaults fill in
    uniforms = {f"u_{name}": (int(value) if isinstance(value, bool) else value)
                for name, value in values.items()}
    if field is not None:
        uniforms.update(registry.map_uniform_values(method, field))
    return uniforms


def trace(
    method: str,
    field: HeightField,
    uv: npt.ArrayLike,
    view: npt.ArrayLike,
    *,
    scale: float = 0.1,
    reference: str = "bottom",
    bend: npt.ArrayLike | None = None,
    height_format: str = "r32f",
    maps: Sequence[TextureMap] | None = None,
    **params: Any,
) -> Hits:
    """Trace view rays with the GLSL shader of ``method`` (the GPU twin of ``reliefkit.trace``).

    Parameters
    ----------
    method : str
        A registered method with a shader (every one has).
    field : HeightField
        The height field, uploaded as a texture (mip level 0 is read).
    uv : (..., 2) array_like
        Mesh texture coordinates (rounded to float32 on the GPU).
    view : (..., 3) or (3,) array_like
        Unit tangent-space vectors toward the eye, ``V_h > 0``.
    scale : float
        Relief depth ``s`` in texture units.
    reference : {"bottom", "top", "middle"}
        Where the polygon sits in the relief volume (DESIGN §2).
    bend : (...) array_like, optional
        Per-ray bend of a curved surface, for methods run with ``silhouettes`` (as for
        :func:`reliefkit.trace`).
    height_format : {"r32f", "r16", "r8"}
        The height texture's format.
    maps : sequence of TextureMap, optional
        The method's textures to upload instead of those built from ``field`` (e.g. a bake's,
        :meth:`reliefkit.bake.Baked.maps`).
    **params
        The method's parameters, as for :func:`reliefkit.trace`.

    Returns
    -------
    Hits
        As :func:`reliefkit.trace` returns them; ``t`` is the float32 result in float64.

    Raises
    ------
    GLUnavailableError
        When no OpenGL 3.3 context can be made.

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> from reliefkit.render import gl
    >>> field = rk.HeightField(np.full((8, 8), 0.5))
    >>> hits = gl.trace("parallax", field, [0.5, 0.5], [0.0, 0.0, 1.0], scale=0.1)
    >>> round(float(hits.t), 6)
    0.05
    """
    spec = registry.get(method)
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    resolved = spec.resolve(params)
    rays = make_rays(uv, view, scale, reference, bend)
    count = rays.uv_mesh.shape[0]
    rows, cols = grid_shape(count)
    padded = rows * cols
    uv_grid = np.zeros((padded, 2), dtype=np.float32)
    uv_grid[:count] = rays.uv_mesh
    view_grid = np.zeros((padded, 4), dtype=np.float32)
    view_grid[:, 2] = 1.0  # padding rays look straight down
    view_grid[:count, :3] = rays.view
    view_grid[:count, 3] = rays.bend_column()

    ctx = context()
    prog = gl_context.program("passes/trace.frag", method,
                              {"RK_LOD0": True, "RK_WRAP": int(field.wrap),
                               "RK_SILHOUETTES": bool(resolved.get("silhouettes", False))})
    textures, precompute = method_textures(spec, field, resolved, height_format, maps)
    uv_tex = gl_context.float_texture(uv_grid.reshape(rows, cols, 2))
    view_tex = gl_context.float_texture(view_grid.reshape(rows, cols, 4))
    target = ctx.texture((cols, rows), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[target])
    vao = ctx.vertex_array(prog, [])
    try:
        units = {"rk_rays_uv": uv_tex, "rk_rays_view": view_tex, **textures}
        for unit, (name, texture) in enumerate(units.items()):
            texture.use(unit)
            gl_context.set_uniforms(prog, {name: unit})
        gl_context.set_uniforms(prog, {"u_scale": rays.scale, "u_ref_factor": rays.ref_factor,
                                       "u_wrap": int(field.wrap),
                                       **method_uniforms(method, resolved, field)})
        fbo.use()
        fbo.viewport = (0, 0, cols, rows)
        vao.render(mode=ctx.TRIANGLES, vertices=3)
        out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
    finally:
        for resource in (vao, fbo, target, uv_tex, view_tex, *textures.values()):
            resource.release()
    out = out.reshape(padded, 4)[:count].astype(np.float64)
    t = out[:, 0]
    fetches = np.rint(out[:, 1]).astype(np.int32)
    field.fetches += int(fetches.sum())
    hits = Hits(
        uv=rays.p0 + t[:, None] * rays.view[:, :2],
        t=t,
        fetches=fetches,
        iterations=np.rint(out[:, 2]).astype(np.int32),
        converged=out[:, 3] > 0.5,
        valid=out[:, 3] > -0.5,
        method=method,
        precompute=precompute,
    )
    return hits.reshape(rays.shape)


def shader_methods() -> list[str]:
    """The registered methods that have a shader (all of them, once every shader is written)."""
    return [name for name in registry.names() if shaders.has_method(name)]
