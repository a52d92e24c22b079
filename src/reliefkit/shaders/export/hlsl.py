"""The HLSL target (shader model 5.0: Direct3D 11/12, Unity, Unreal), written by SPIRV-Cross.

reliefkit's GLSL is compiled to SPIR-V by glslang and translated by SPIRV-Cross, which splits
each ``sampler2D`` into a ``Texture2D`` and a ``SamplerState``. The sampler is renamed
``sampler<texture>`` (Unity pairs a sampler so named with its texture's import settings), the
``register()`` bindings are dropped (the engine's compiler assigns slots) and the declarations
are put under one ``#ifndef RK_NO_RESOURCE_DECLARATIONS`` for engines that declare them.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from . import header, tools
from .source import compiled, drop_stub

SHADER_MODEL = "50"

_DECLARATION = re.compile(r"^(?:Texture\w*<[^>\n]*>|SamplerState|uniform \w+) (\w+);$", re.M)

_SAMPLING = [
    "- Sampling: SampleGrad with the pixel's footprint (rk_grad_x, rk_grad_y: static globals; "
    "rk_METHOD_uv sets them from ddx/ddy(uv_mesh); set them yourself before calling "
    "rk_METHOD directly).",
]


def _usage(method: str) -> list[str]:
    return [
        "Usage (pixel shader; bind the textures above by name, or define "
        "RK_NO_RESOURCE_DECLARATIONS and declare them yourself under these names):",
        "    float2 uv; float t;",
        f"    rk_{method}_uv(uv_mesh, V, s, ref_factor, uv, t);  // sample albedo, normals at uv",
        f"Unity Shader Graph: a Custom Function node, Type File (this file), Name rk_{method}_uv,",
        "inputs uv_mesh (Vector2), V (Vector3: View Direction, Tangent space), s (Float),",
        "ref_factor (Float); outputs uv (Vector2), t (Float): the file defines",
        f"rk_{method}_uv_float. Set the textures from a script (Material.SetTexture) under the",
        "names above; do not add them as graph properties (the graph would declare them twice).",
        "Unreal and DirectX: see docs/shaders.md.",
    ]


def _resource_block(text: str) -> str:
    """``text`` with every resource declaration moved under one ``#ifndef``, where the first was."""
    declarations = [match.group(0) for match in _DECLARATION.finditer(text)]
    if not declarations:
        return text
    guarded = ("#ifndef RK_NO_RESOURCE_DECLARATIONS\n" + "\n".join(declarations)
               + "\n#endif")
    first = text.index(declarations[0])
    body = _DECLARATION.sub("", text[first:])
    return re.sub(r"\n{3,}", "\n\n", text[:first] + guarded + body)


def write(method: str, *, depth_map: bool = False,
          params: Mapping[str, Any] | None = None) -> str:
    """``method`` as HLSL functions (no entry point) with their textures and uniforms."""
    source = compiled(method, depth_map=depth_map, params=params)
    found, what = source.found, source.what
    text = tools.spirv_cross(tools.spirv(source.program, what=what),
                             ["--hlsl", "--shader-model", SHADER_MODEL], what=what)
    text = drop_stub(text)
    text = re.sub(r"\s*:\s*register\(\w+\)", "", text)
    for resource in found:
        if resource.is_texture:
            text = re.sub(rf"\b_{resource.name}_sampler\b", f"sampler{resource.name}", text)
    text = _resource_block(text)
    declared = {}
    for match in _DECLARATION.finditer(text):
        name = match.group(1)
        owner = name.removeprefix("sampler")  # samplerX belongs to the texture X
        line = match.group(0).rstrip(";")
        declared[owner] = f"{declared[owner]} + {line}" if owner in declared else line
    sampling = [line.replace("METHOD", method) for line in _SAMPLING]
    lines = header.block(
        method,
        target_line=(f"Target: HLSL, shader model {SHADER_MODEL[0]}.{SHADER_MODEL[1]} and up "
                     "(Direct3D 11/12, Unity, Unreal), translated from reliefkit's GLSL by "
                     f"glslang {tools.version('glslangValidator')} (SPIR-V) and SPIRV-Cross "
                     f"({tools.version('spirv-cross')})."),
        depth_map=depth_map, found=found, declared=declared, params=params,
        signatures=header.api(text, method), usage=_usage(method), sampling=sampling)
    alias = (f"\n// Unity's Custom Function node calls the function's name with _float\n"
             f"#define rk_{method}_uv_float rk_{method}_uv\n")
    return header.comment(lines) + "\n" + text + alias
