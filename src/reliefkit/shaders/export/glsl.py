"""The GLSL targets: reliefkit's own shader source, commented, for OpenGL and OpenGL ES/WebGL 2."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from . import header
from .source import library, resources

_DIALECTS = {
    "glsl330": ("#version 330 core", "OpenGL 3.3 core / GLSL 3.30"),
    "gles300": ("#version 300 es",
                "OpenGL ES 3.0 / WebGL 2 (declare precision highp float; after #version)"),
}


def _sampling(method: str) -> list[str]:
    return [
        "- Sampling: define RK_LOD0 to read mip 0 (textureLod); otherwise textureGrad with the "
        f"pixel's footprint: rk_{method}_uv sets rk_grad_x = dFdx(uv_mesh) and rk_grad_y = "
        f"dFdy(uv_mesh); set them yourself before calling rk_{method} directly.",
    ]


def _usage(method: str) -> list[str]:
    return [
        "Usage (in a fragment shader, after your #version line):",
        "    vec2 uv; float t;",
        f"    rk_{method}_uv(uv_mesh, V, s, ref_factor, uv, t);  // read albedo and normals at uv",
        "or, with your own parameters:",
        "    rk_grad_x = dFdx(uv_mesh); rk_grad_y = dFdy(uv_mesh);",
        "    RkRay ray = rk_make_ray(uv_mesh, V, s, ref_factor);",
        f"    RkHit hit = rk_{method}(ray, ...);",
        "    vec2 uv = ray.p0 + hit.t * ray.V.xy;",
    ]


def write(method: str, target: str, *, depth_map: bool = False,
          params: Mapping[str, Any] | None = None) -> str:
    """``method`` as a GLSL snippet (no ``#version`` line, so it can be pasted) for ``target``."""
    version, dialect = _DIALECTS[target]
    glsl = library(method, depth_map=depth_map, params=params)
    found = resources(glsl)
    lines = header.block(
        method, target_line=f"Target: {dialect}; written for `{version}`.",
        depth_map=depth_map, found=found,
        declared={r.name: f"uniform {r.glsl_type} {r.name}" for r in found},
        signatures=header.api(glsl, method), usage=_usage(method), sampling=_sampling(method),
        params=params)
    return header.comment(lines) + "\n" + glsl


def write_glsl330(method: str, *, depth_map: bool = False,
                  params: Mapping[str, Any] | None = None) -> str:
    return write(method, "glsl330", depth_map=depth_map, params=params)


def write_gles300(method: str, *, depth_map: bool = False,
                  params: Mapping[str, Any] | None = None) -> str:
    return write(method, "gles300", depth_map=depth_map, params=params)
