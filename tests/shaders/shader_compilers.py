"""A real compiler for each export target, fed the export and a main that calls its functions.

Each check appends an entry point that calls the three functions every export defines
(``rk_<method>_uv``, ``rk_make_ray`` + ``rk_<method>_defaults``) and compiles the whole: glslang
for both GLSL dialects and for HLSL (its HLSL front end, to SPIR-V, then spirv-val), naga's WGSL
front end and validator for WGSL. No Metal compiler exists here: MSL gets a structural check
(its SPIR-V was validated by spirv-val when it was written).
"""

from __future__ import annotations

import re
import subprocess
from functools import cache
from pathlib import Path

import pytest

from reliefkit.shaders.export import TARGETS, to_ascii, tools

GLSL_MAIN = {
    "glsl330": ("#version 330 core\n", "in vec2 v_uv;\nin vec3 v_view;\n"),
    "gles300": ("#version 300 es\nprecision highp float;\nprecision highp int;\n",
                "in vec2 v_uv;\nin vec3 v_view;\n"),
}

GLSL_BODY = """
layout(location = 0) out vec4 colour;
void main() {
    vec2 uv;
    float t;
    rk_METHOD_uv(v_uv, v_view, 0.05, 1.0, uv, t);
    rk_grad_x = dFdx(v_uv);
    rk_grad_y = dFdy(v_uv);
    RkHit hit = rk_METHOD_defaults(rk_make_ray(v_uv, normalize(v_view), 0.05, 0.0));
    colour = vec4(uv, t, hit.t);
}
"""

HLSL_MAIN = """
float4 rk_test_main(float2 uv_mesh : TEXCOORD0, float3 view : TEXCOORD1) : SV_Target
{
    float2 uv;
    float t;
    rk_METHOD_uv(uv_mesh, view, 0.05, 1.0, uv, t);
    RkHit hit = rk_METHOD_defaults(rk_make_ray(uv_mesh, normalize(view), 0.05, 0.0));
    return float4(uv, t, hit.t);
}
"""

WGSL_MAIN = """
@fragment
fn rk_test_main(@location(0) uv_mesh: vec2<f32>,
                @location(1) view: vec3<f32>) -> @location(0) vec4<f32> {
    var uv: vec2<f32>;
    var t: f32;
    rk_METHOD_uv(uv_mesh, view, 0.05, 1.0, &uv, &t);
    let hit = rk_METHOD_defaults(rk_make_ray(uv_mesh, normalize(view), 0.05, 0.0));
    return vec4<f32>(uv, t, hit.t);
}
"""


@cache
def written(method: str, target: str, depth_map: bool = False) -> str:
    """The ``target`` writer's text for ``method`` before the ASCII pass, once per session."""
    return TARGETS[target].write(method, depth_map=depth_map)


def exported(method: str, target: str, depth_map: bool = False) -> str:
    """What ``export(method, target)`` returns (its ASCII pass over :func:`written`)."""
    return to_ascii(written(method, target, depth_map))


def _run(command: list[str], *, stdin: str | None = None) -> str:
    done = subprocess.run(command, input=stdin, capture_output=True, text=True, check=False)
    assert done.returncode == 0, f"{' '.join(command)}\n{done.stdout}\n{done.stderr}"
    return done.stdout


def compile_glsl(text: str, method: str, target: str, folder: Path) -> None:
    version, inputs = GLSL_MAIN[target]
    shader = folder / f"{method}_{target}.frag"
    shader.write_text(version + text + inputs + GLSL_BODY.replace("METHOD", method))
    _run(["glslangValidator", str(shader)])


def compile_hlsl(text: str, method: str, folder: Path, *, entry: str = "rk_test_main",
                 main: str = HLSL_MAIN) -> None:
    shader = folder / f"{method}.hlsl"
    binary = folder / f"{method}.hlsl.spv"
    shader.write_text(text + main.replace("METHOD", method))
    _run(["glslangValidator", "-D", "-V", "-S", "frag", "-e", entry, str(shader),
          "-o", str(binary)])
    _run(["spirv-val", str(binary)])


def check_msl(text: str, method: str) -> None:
    code = re.sub(r"//[^\n]*", "", text)
    assert "#include <metal_stdlib>" in code and "using namespace metal;" in code
    assert code.count("{") == code.count("}") and code.count("(") == code.count(")")
    assert "[[stage_in]]" not in code and not re.search(r"^\s*(fragment|vertex|kernel)\s", code,
                                                         re.MULTILINE)
    for struct in ("RkRay", "RkHit"):
        assert re.search(rf"^struct {struct}\n\{{", code, re.MULTILINE)
    for function in (f"rk_{method}", f"rk_{method}_defaults", f"rk_{method}_uv", "rk_make_ray"):
        assert re.search(rf"^\w+ {function}\(", code, re.MULTILINE), function
    # every texture a function reads arrives as an argument with its sampler beside it
    for texture in re.findall(r"texture2d(?:_array)?<float> (\w+)", code):
        assert f"sampler {texture}_sampler" in code, texture
    # Metal has no mutable globals: none may be left at file scope
    assert not re.search(r"^static (?!inline)\w", code, re.MULTILINE)


def validate_wgsl(text: str, method: str) -> None:
    _run(["node", str(tools.NAGA_SCRIPT), str(tools.naga_module()), "validate-wgsl"],
         stdin=text + WGSL_MAIN.replace("METHOD", method))


TARGET_CHECKS = ("glsl330", "gles300", "hlsl", "msl", "wgsl")


def by_target(targets=TARGET_CHECKS) -> list:
    """``targets`` as parameters, each target's tests on one xdist worker (one translation each)."""
    return [pytest.param(t, marks=pytest.mark.xdist_group(f"export-{t}")) for t in targets]


def compile_export(text: str, method: str, target: str, folder: Path) -> None:
    """Compile (or, for MSL, check) ``text``, the ``target`` export of ``method``."""
    if target in GLSL_MAIN:
        compile_glsl(text, method, target, folder)
    elif target == "hlsl":
        compile_hlsl(text, method, folder)
    elif target == "msl":
        check_msl(text, method)
    elif target == "wgsl":
        validate_wgsl(text, method)
    else:
        raise AssertionError(f"no compiler check for target {target!r}")
