"""The MSL target (Metal 2.0 and up), written by SPIRV-Cross from the same SPIR-V as HLSL.

Metal has no global textures and no mutable globals: SPIRV-Cross passes each function the
textures, samplers, uniforms and private globals (``rk_fetches``, ``rk_grad_x``, ``rk_grad_y``) it
uses as extra arguments, so the signatures in the header are longer than the GLSL ones. The
samplers are renamed ``<texture>_sampler``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from . import header, tools
from .source import compiled, drop_stub

MSL_VERSION = "20000"  # 2.0: every Mac since 2017 and iOS 11

_SAMPLING = [
    "- Sampling: sample() with gradient2d(rk_grad_x, rk_grad_y), the pixel's footprint; "
    "rk_METHOD_uv sets them from dfdx/dfdy(uv_mesh).",
    "- Metal has no global textures or mutable globals: each function takes the textures, "
    "samplers, uniforms and the private variables rk_fetches, rk_grad_x, rk_grad_y it uses as "
    "trailing arguments (see the signatures below); declare those variables as locals of your "
    "fragment function and pass them.",
]


def _usage(method: str) -> list[str]:
    return [
        "Usage (in a fragment function whose arguments bind the textures and samplers):",
        "    float2 rk_grad_x, rk_grad_y; int rk_fetches = 0; float2 uv; float t;",
        f"    rk_{method}_uv(uv_mesh, V, s, ref_factor, uv, t, <the trailing arguments of its "
        "signature, by name>);",
        "No Metal compiler runs where reliefkit is tested: the SPIR-V this is translated from is",
        "validated (spirv-val) and the translation checked for its structure only.",
    ]


def _parameter(text: str, name: str) -> str | None:
    """How the functions of ``text`` declare the argument ``name`` (None: not used)."""
    match = re.search(rf"[(,]\s*([^(),]*?\b{re.escape(name)})\s*[,)]", text)
    return " ".join(match.group(1).split()) if match else None


def write(method: str, *, depth_map: bool = False,
          params: Mapping[str, Any] | None = None) -> str:
    """``method`` as MSL functions (no entry point)."""
    source = compiled(method, depth_map=depth_map, params=params)
    found, what = source.found, source.what
    text = tools.spirv_cross(tools.spirv(source.program, what=what),
                             ["--msl", "--msl-version", MSL_VERSION], what=what)
    text = drop_stub(text)
    declared = {}
    for resource in found:
        text = re.sub(rf"\b{resource.name}Smplr\b", f"{resource.name}_sampler", text)
    for resource in found:
        argument = _parameter(text, resource.name)
        if argument is None:
            continue
        sampler = _parameter(text, f"{resource.name}_sampler") if resource.is_texture else None
        declared[resource.name] = (f"argument {argument}"
                                   + (f" + {sampler}" if sampler else ""))
    sampling = [line.replace("METHOD", method) for line in _SAMPLING]
    lines = header.block(
        method,
        target_line=("Target: Metal Shading Language 2.0 and up (macOS, iOS), translated from "
                     f"reliefkit's GLSL by glslang {tools.version('glslangValidator')} (SPIR-V) "
                     f"and SPIRV-Cross ({tools.version('spirv-cross')})."),
        depth_map=depth_map, found=found, declared=declared, params=params,
        signatures=header.api(text, method), usage=_usage(method), sampling=sampling)
    return header.comment(lines) + "\n" + text
