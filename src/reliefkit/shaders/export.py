"""One method's shader as a standalone, commented GLSL snippet an engine can paste.

The snippet is the method's own ``<method>.glsl`` with its includes resolved (the ray set-up,
sampling, and for the search methods the shared linear search), the fetch counter compiled out,
a header that spells out every convention (height or depth map, scale, reference plane, V's
direction, how to get the displaced uv) and the default parameters, and a ``_defaults`` wrapper
that calls the method with them.
"""

from __future__ import annotations

import textwrap

from . import expand, glsl_literal, has_method

#: export targets: the ``#version`` the snippet is written for, and what a user must add
TARGETS: dict[str, tuple[str, str]] = {
    "glsl330": ("#version 330 core", "OpenGL 3.3 core / GLSL 3.30"),
    "gles300": ("#version 300 es", "OpenGL ES 3.0 / WebGL 2 (declare precision highp float;)"),
}

_CONVENTIONS = """\
Conventions (reliefkit DESIGN §2):
- Tangent space: z up; T = +u, B = +v, N = +z (a unit frame; a surface that tiles its texture
  scales uv, not the frame).
- V: the unit tangent-space vector from the surface point TOWARD the eye, V.z > 0 (not the
  eye-to-surface direction many engines pass).
- {height}
  Texel (i, j) is centred at ((j + 0.5)/W, (i + 0.5)/H): upload rows bottom-up (OpenGL).
  Bilinear filtering; REPEAT to tile, CLAMP_TO_EDGE otherwise.
- s (scale): the relief depth in texture units; the relief surface is z = s·h(u, v).
- ref_factor: where the mesh polygon sits in the relief volume: 0.0 bottom (bumps rise above
  it, the paper's convention), 1.0 top (relief carved below it, as most engines), 0.5 middle.
- The ray: P(t) = p0 + t·V.xy at height t·V.z, t in [0, s/V.z]; the displaced texture
  coordinate is uv = ray.p0 + hit.t·ray.V.xy (never wrapped: sample with REPEAT).
- Sampling: define RK_LOD0 to read mip 0 (textureLod); otherwise textureGrad with the pixel's
  footprint: set rk_grad_x = dFdx(uv_mesh) and rk_grad_y = dFdy(uv_mesh) before the call.
"""

#: the precomputed textures a method's shader reads besides the height map
_EXTRA_TEXTURES: dict[str, list[str]] = {
    "cone": ["rk_cone_map: RG32F, R = height, G = relaxed cone ratio (horizontal texture units "
             "per unit of normalised height; reliefkit.materials.conemap.cone_map), linear "
             "filtering, the height map's addressing."],
    "qdm": [
        "rk_max_mip: R16 unorm, nearest, its explicit mip levels the max mip of the bilinear "
        "cells (reliefkit.materials.maxmip.max_mip(field).texture(); level 0 texel (i, j) = "
        "the max of the four texels of cell (i, j), level k = the max over 2x2 of level k - 1, "
        "GL's mip sizes, rounded up to 16-bit codes), read with texelFetch.",
        "u_wrap: 1 if the height map tiles (REPEAT), 0 if it clamps (cells are indexed by "
        "hand).",
        "rk_pyramid: declared by the shared cell-walk include, not read: bind nothing.",
    ],
    "maxmip": [
        "rk_max_mip: R16 unorm, nearest, its explicit mip levels the max mip of the bilinear "
        "cells (reliefkit.materials.maxmip.max_mip(field).texture()), read with texelFetch.",
        "rk_height_map is also read with texelFetch (the four texels of a cell's patch).",
        "u_wrap: 1 if the height map tiles (REPEAT), 0 if it clamps (cells are indexed by "
        "hand).",
        "rk_pyramid: declared by the shared cell-walk include, not read: bind nothing.",
    ],
    "iterative_robust": [
        "rk_cone_map: RG32F, R = height, G = relaxed cone ratio eroded by a 3x3 minimum "
        "(reliefkit.methods.iterative_robust's precomputation), linear filtering.",
        "rk_pyramid: R32F 2-D array texture, layer L = the min-max pyramid's maxima at level L "
        "(reliefkit.materials.pyramid.min_max_pyramid(field).maxima), read with texelFetch.",
        "u_wrap: 1 if the height map tiles (REPEAT), 0 if it clamps.",
    ],
    "exact": [
        "rk_pyramid: R32F 2-D array texture, layer L = the min-max pyramid's maxima at level L "
        "(reliefkit.materials.pyramid.min_max_pyramid(field).maxima), read with texelFetch.",
        "u_wrap: 1 if the height map tiles (REPEAT), 0 if it clamps (cells are indexed by "
        "hand).",
    ],
}

_HEIGHT = "Height map: h in [0, 1], 1 = highest, in the red channel of rk_height_map."
_DEPTH = ("Depth map: the red channel of rk_height_map holds depth in [0, 1], 1 = deepest; it "
          "is read as h = 1 − depth (RK_DEPTH_MAP).")


def export(method: str, target: str = "glsl330", *, depth_map: bool = False) -> str:
    """The standalone GLSL of ``method`` for ``target`` (see :data:`TARGETS`).

    Parameters
    ----------
    method : str
        A registered method with a shader.
    target : {"glsl330", "gles300"}
        The GLSL dialect the snippet is written for (it has no ``#version`` line of its own, so
        it can be pasted into a shader).
    depth_map : bool
        Read the texture as a depth map (1 = deepest) instead of a height map.

    Returns
    -------
    str
        GLSL source: header comment, ``#define`` lines, the method's function and a
        ``rk_<method>_defaults(RkRay)`` wrapper with the registered defaults.

    Examples
    --------
    >>> from reliefkit.shaders.export import export
    >>> "RkHit rk_iterative(RkRay ray, int max_iterations, float threshold)" in export("iterative")
    True
    """
    from .. import __version__
    from .. import methods as registry

    spec = registry.get(method)
    if not has_method(method):
        raise ValueError(f"method {method!r} has no shader")
    if target not in TARGETS:
        raise ValueError(f"target must be one of {tuple(TARGETS)}, got {target!r}")
    version, dialect = TARGETS[target]
    conventions = _CONVENTIONS.format(height=_DEPTH if depth_map else _HEIGHT)
    params = [f"- {p.name} = {glsl_literal(p.default)}: {p.doc}" for p in spec.params] or [
        "- (none)"]
    arguments = ", ".join(["ray", *(glsl_literal(p.default) for p in spec.params)])
    signature = ", ".join(["RkRay ray", *(f"{_glsl_type(p)} {p.name}" for p in spec.params)])
    usage = [
        "Usage (in a fragment shader):",
        "    rk_grad_x = dFdx(uv_mesh); rk_grad_y = dFdy(uv_mesh);",
        "    RkRay ray = rk_make_ray(uv_mesh, V, s, ref_factor);",
        f"    RkHit hit = rk_{method}({arguments});",
        "    vec2 uv = ray.p0 + hit.t * ray.V.xy;  // read albedo and normal map here",
        "    // depth: the found point is (hit.t − ray.t_ref)·V (texture units) from the polygon",
        "    // toward the eye; write gl_FragDepth from it to composite with other geometry.",
    ]
    header = [
        f"reliefkit {__version__}: `{method}` ({spec.kind}), {spec.summary}.",
        f"Reference: {spec.reference}.",
        f"Target: {dialect}; written for `{version}`.",
        "",
        *conventions.splitlines(),
        "",
        *(["Other textures and uniforms it reads:",
           *(f"- {line}" for line in _EXTRA_TEXTURES[method]), ""]
          if method in _EXTRA_TEXTURES else []),
        f"RkHit rk_{method}({signature})",
        "Parameters and their defaults:",
        *params,
        "",
        *usage,
    ]
    comment = "".join(f"// {line}".rstrip() + "\n" for line in _wrap(header))
    defines = "#define RK_NO_FETCH_COUNT\n" + ("#define RK_DEPTH_MAP\n" if depth_map else "")
    wrapper = (f"\n// `{method}` with reliefkit's defaults\n"
               f"RkHit rk_{method}_defaults(RkRay ray) {{\n"
               f"    return rk_{method}({arguments});\n}}\n")
    return to_ascii(comment + "\n" + defines + "\n" + expand(f"{method}.glsl") + wrapper)


# GLSL sources are ASCII in the strictest compilers (GLSL ES 1.00 drivers reject anything else,
# even in comments), so the snippet spells the comments' symbols out
_ASCII = {"·": "*", "−": "-", "–": "-", "—": "-", "≤": "<=", "≥": ">=", "→": "->", "θ": "theta",
          "²": "^2", "Δ": "d", "§": "sec. ", "×": "x", "≈": "~", "√": "sqrt", "φ": "phi",
          "∈": "in", "ε": "eps", "τ": "tau", "…": "...", "’": "'", "“": '"', "”": '"'}


def to_ascii(text: str) -> str:
    """``text`` with the symbols used in reliefkit's comments spelled in ASCII."""
    out = "".join(_ASCII.get(ch, ch) for ch in text)
    return out.encode("ascii", "replace").decode("ascii")


def _glsl_type(param) -> str:
    from . import GLSL_TYPES

    return GLSL_TYPES[param.type]


def _wrap(lines: list[str]) -> list[str]:
    out = []
    for line in lines:
        if len(line) <= 96 or line.startswith("    "):
            out.append(line)
            continue
        indent = "  " if line.startswith("- ") else ""
        out.extend(textwrap.wrap(line, 96, subsequent_indent=indent))
    return out
