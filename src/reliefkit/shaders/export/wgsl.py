"""The WGSL target (WebGPU), written and validated by naga (wgpu's translator, npm naga-wasm).

naga's GLSL front end reads Vulkan GLSL, which has no combined ``sampler2D`` in naga's subset:
each sampler uniform is declared as a texture and a sampler (``<texture>_sampler``) bound at
group 0, and a macro of the texture's name rebuilds ``sampler2D(texture, sampler)`` wherever the
method reads it, so the method's source is used unchanged. The output, entry point removed, is
parsed again by naga's WGSL front end and validated (types, uniformity, bindings) as wgpu does.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping
from typing import Any

from . import header, tools
from .source import COMMENT, compiled, drop_stub, program

_UNIFORM = re.compile(
    r"^uniform\s+(?:(highp|mediump|lowp)\s+)?(\w+)\s+(\w+)\s*;", re.MULTILINE)
_TEXTURES = {"sampler2D": "texture2D", "sampler2DArray": "texture2DArray",
             "sampler3D": "texture3D", "samplerCube": "textureCube",
             "usampler2D": "utexture2D", "isampler2D": "itexture2D"}
_BINDING = re.compile(r"^@group\((\d+)\) @binding\((\d+)\)\s*\nvar(<\w+>)? (\w+): ([^;]+);",
                      re.MULTILINE)

_SAMPLING = [
    "- Sampling: textureSampleGrad with the pixel's footprint (rk_grad_x, rk_grad_y: "
    "var<private>; rk_METHOD_uv sets them from dpdx/dpdy(uv_mesh); set them yourself before "
    "calling rk_METHOD directly).",
    "- Bindings: every texture, sampler and uniform at @group(0), numbered in declaration "
    "order (see below); renumber them to fit your bind group layout.",
]


def vulkan(glsl: str) -> str:
    """``glsl`` with separate textures and samplers and explicit bindings (naga's GLSL subset)."""
    binding = itertools.count()

    def declare(match: re.Match[str]) -> str:
        precision, kind, name = match.group(1), match.group(2), match.group(3)
        layout = "layout(set = 0, binding = {})"
        if kind not in _TEXTURES:
            return f"{layout.format(next(binding))} uniform {kind} {name};"
        texture = f"{precision} {_TEXTURES[kind]}" if precision else _TEXTURES[kind]
        return (f"{layout.format(next(binding))} uniform {texture} {name};\n"
                f"{layout.format(next(binding))} uniform sampler {name}_sampler;\n"
                f"#define {name} {kind}({name}, {name}_sampler)")

    return _UNIFORM.sub(declare, glsl)


def _renamed(glsl: str, text: str) -> list[str]:
    """The struct fields naga renamed (it appends ``_`` to a name that ends in a digit)."""
    renamed = []
    for struct in ("RkRay", "RkHit"):
        bodies = [re.search(rf"\bstruct\s+{struct}\s*\{{([^}}]*)\}}", code)
                  for code in (COMMENT.sub("", glsl), text)]
        if None in bodies:
            continue
        before = re.findall(r"(\w+)\s*;", bodies[0].group(1))
        after = re.findall(r"(\w+)\s*:", bodies[1].group(1))
        renamed += [f"{struct}.{a} is {b}" for a, b in zip(before, after, strict=False) if a != b]
    return renamed


def _usage(method: str) -> list[str]:
    return [
        "Usage (in a @fragment function):",
        "    var uv: vec2<f32>; var t: f32;",
        f"    rk_{method}_uv(uv_mesh, V, s, ref_factor, &uv, &t);",
    ]


def write(method: str, *, depth_map: bool = False,
          params: Mapping[str, Any] | None = None) -> str:
    """``method`` as WGSL functions (no entry point), validated by naga."""
    # naga's GLSL front end has no textureGather: the cell solve's four texelFetch instead
    source = compiled(method, depth_map=depth_map, params=params, gather=False)
    found, what = source.found, source.what
    text = drop_stub(tools.naga("glsl-to-wgsl", program(method, vulkan(source.glsl)), what=what))
    tools.naga("validate-wgsl", text, what=f"the WGSL of {what}")
    declared: dict[str, str] = {}
    for group, index, space, name, kind in _BINDING.findall(text):
        owner = name.removesuffix("_sampler")
        line = f"@group({group}) @binding({index}) var{space} {name}: {kind.strip()}"
        declared[owner] = f"{declared[owner]} + {line}" if owner in declared else line
    sampling = [line.replace("METHOD", method) for line in _SAMPLING]
    if renamed := _renamed(source.glsl, text):
        sampling.append(f"- naga renamed fields that end in a digit: {', '.join(renamed)} here "
                        "(read ray.p0 above as the renamed field).")
    lines = header.block(
        method,
        target_line=("Target: WGSL (WebGPU), translated from reliefkit's GLSL and validated by "
                     f"{tools.version('naga')}."),
        depth_map=depth_map, found=found, declared=declared, params=params,
        signatures=header.api(text, method), usage=_usage(method), sampling=sampling)
    return header.comment(lines) + "\n" + text
