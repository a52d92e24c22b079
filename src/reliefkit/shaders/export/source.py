"""The GLSL every export starts from: one method's function, its two wrappers, what it declares.

The library is the method's ``<method>.glsl`` with its includes resolved and the fetch counter
compiled out, then two wrappers written the same way for every method from its registered
parameters: ``rk_<method>_defaults(RkRay)`` (the method at reliefkit's defaults) and
``rk_<method>_uv(uv_mesh, V, s, ref_factor, out uv, out t)`` (from the mesh's texture coordinate
to the displaced one, the pixel footprint taken from screen-space derivatives). The GLSL targets
write it as it is; the other dialects compile it, with :data:`STUB` as the entry point, and keep
everything but that entry point.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .. import expand, glsl_literal, has_method
from .ascii import to_ascii

#: every identifier of the compile-only entry point starts with this (and nothing else does)
STUB_PREFIX = "rk_stub"

#: the entry point the translated dialects are compiled with, removed from their output
STUB = """
layout(location = 0) in vec2 rk_stub_uv;
layout(location = 1) in vec3 rk_stub_view;
layout(location = 0) out vec4 rk_stub_colour;
void main() {
    vec2 rk_stub_hit_uv;
    float rk_stub_t;
    rk_METHOD_uv(rk_stub_uv, rk_stub_view, 0.05, 0.0, rk_stub_hit_uv, rk_stub_t);
    rk_stub_colour = vec4(rk_stub_hit_uv, rk_stub_t, 1.0);
}
"""

_WRAPPERS = """
// `{method}` with reliefkit's defaults
RkHit rk_{method}_defaults(RkRay ray) {{
    return rk_{method}({arguments});
}}

// From the mesh: its texture coordinate uv_mesh, the tangent-space vector V toward the eye
// (normalised here), the scale s and ref_factor; out: the displaced texture coordinate uv and
// the ray parameter t. Fragment stage only: the pixel's uv footprint comes from derivatives.
void rk_{method}_uv(vec2 uv_mesh, vec3 V, float s, float ref_factor, out vec2 uv, out float t) {{
    rk_grad_x = dFdx(uv_mesh);
    rk_grad_y = dFdy(uv_mesh);
    RkRay ray = rk_make_ray(uv_mesh, normalize(V), s, ref_factor);
    RkHit hit = rk_{method}_defaults(ray);
    uv = ray.p0 + hit.t * ray.V.xy;
    t = hit.t;
}}
"""

COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.DOTALL)
_UNIFORM = re.compile(
    r"^\s*uniform\s+(?:(?:highp|mediump|lowp)\s+)?(\w+)\s+(\w+)\s*;", re.MULTILINE)
_READ = r"\b((?:texture|texel)\w*)\s*\(\s*{name}\b"


@dataclass(frozen=True)
class Resource:
    """A texture or uniform value a method's GLSL declares.

    Attributes
    ----------
    name : str
        Its GLSL name (kept in every dialect).
    glsl_type : str
        ``sampler2D``, ``sampler2DArray``, ``int``, ...
    reads : tuple of str
        The GLSL functions that read it (``textureGrad``, ``texelFetch``, ``textureSize``...).
    """

    name: str
    glsl_type: str
    reads: tuple[str, ...]

    @property
    def is_texture(self) -> bool:
        # a float, unsigned (usampler2D) or signed (isampler2D) texture
        return self.glsl_type.lstrip("ui").startswith("sampler")


def check(method: str) -> None:
    """``ValueError`` unless ``method`` is registered and has a shader."""
    from ... import methods as registry

    registry.get(method)  # ValueError naming the registered methods
    if not has_method(method):
        raise ValueError(f"method {method!r} has no shader")


def library(method: str, *, depth_map: bool = False, fetch_count: bool = False,
            params: Mapping[str, Any] | None = None, gather: bool = True) -> str:
    """The method's GLSL function, its includes and both wrappers (no ``#version`` line).

    ``fetch_count`` keeps the fetch counter ``rk_fetches`` (the three.js module's heat map
    reads it); an engine has no use for it, so it is compiled out by default. ``params``
    (validated by the registry) are what ``rk_<method>_defaults`` passes instead of the
    registered defaults (``reliefkit tune`` fills in the tuned ones). ``gather=False`` defines
    ``RK_NO_GATHER``: the cell solve reads a cell's texels with four ``texelFetch`` even from
    GLSL 4.00 on (for a translator without ``textureGather``).
    """
    from ... import methods as registry

    check(method)
    spec = registry.get(method)
    values = spec.resolve(params or {})
    arguments = ", ".join(["ray", *(glsl_literal(values[p.name]) for p in spec.params)])
    defines = (("" if fetch_count else "#define RK_NO_FETCH_COUNT\n")
               + ("#define RK_DEPTH_MAP\n" if depth_map else "")
               + ("" if gather else "#define RK_NO_GATHER\n"))
    return (defines + "\n" + expand(f"{method}.glsl")
            + _WRAPPERS.format(method=method, arguments=arguments))


def program(method: str, glsl: str) -> str:
    """A complete GLSL 4.50 fragment shader: ``glsl`` (a library) and the stub entry point.

    In ASCII: compilers need not accept anything else, even in comments.
    """
    return to_ascii("#version 450 core\n" + glsl + STUB.replace("METHOD", method))


@dataclass(frozen=True)
class Compiled:
    """What a translated dialect starts from: the library, the program, what the program reads."""

    glsl: str  # the library (as the GLSL targets write it)
    program: str  # the library and the stub entry point, a complete GLSL 4.50 shader
    found: list[Resource]  # its uniforms, with the reads of the variant that compiles
    what: str  # the shader's name in error messages


def compiled(method: str, *, depth_map: bool = False, params: Mapping[str, Any] | None = None,
             gather: bool = True) -> Compiled:
    """:class:`Compiled` for ``method``: the reads listed are those left after preprocessing."""
    from . import tools

    glsl = library(method, depth_map=depth_map, params=params, gather=gather)
    whole = program(method, glsl)
    what = f"{method}'s shader"
    return Compiled(glsl, whole, resources(tools.preprocess(whole, what=what)), what)


def resources(glsl: str) -> list[Resource]:
    """The uniforms ``glsl`` declares (textures and values), in declaration order."""
    code = COMMENT.sub("", glsl)
    found: dict[str, Resource] = {}
    for glsl_type, name in _UNIFORM.findall(code):
        reads = tuple(dict.fromkeys(re.findall(_READ.format(name=re.escape(name)), code)))
        found.setdefault(name, Resource(name, glsl_type, reads))
    return list(found.values())


def drop_stub(text: str) -> str:
    """``text`` (a translated shader) without the top-level items that mention the stub.

    A top-level item is a preprocessor line, or the lines up to a ``;`` or ``}`` that closes
    every brace opened since the last item (a declaration, a struct, a function with its
    attributes). The translators write one statement per line, which this relies on.
    """
    items: list[list[str]] = []
    current: list[str] = []
    depth = 0
    for line in text.splitlines():
        stripped = line.strip()
        if depth == 0 and not current and (not stripped or stripped.startswith("#")):
            items.append([line])
            continue
        current.append(line)
        depth += line.count("{") - line.count("}")
        if depth == 0 and stripped.endswith((";", "}")):
            items.append(current)
            current = []
    if current:
        items.append(current)
    kept = ["\n".join(item) for item in items if STUB_PREFIX not in "\n".join(item)]
    return re.sub(r"\n{3,}", "\n\n", "\n".join(kept)).strip("\n") + "\n"


def signature(text: str, function: str) -> str:
    """The declaration line(s) of ``function`` in a translated shader, on one line."""
    match = re.search(
        rf"^[^\n;{{}}]*\b{re.escape(function)}\s*\([^)]*\)[^{{;]*(?=\{{)", text, re.MULTILINE)
    if match is None:
        raise ValueError(f"the translated shader has no function {function!r}")
    return " ".join(match.group(0).split())
