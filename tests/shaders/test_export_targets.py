"""Every export target, for every method with a shader, compiled by a real compiler.

The methods come from the registry (``gl.shader_methods()``), so a new method or a changed shader
is compiled here with no change to this file. See ``shader_compilers`` for what each target's
check runs.
"""

from __future__ import annotations

import re

import pytest
from shader_compilers import TARGET_CHECKS, by_target, compile_export, exported

from reliefkit.render import gl
from reliefkit.shaders.export import TARGETS

METHODS = gl.shader_methods()


def test_every_builtin_target_has_a_compiler_check():
    builtin = ("glsl330", "gles300", "hlsl", "msl", "wgsl")
    assert set(builtin) <= set(TARGETS) and set(TARGET_CHECKS) == set(builtin)


@pytest.mark.parametrize("target", by_target())
@pytest.mark.parametrize("method", METHODS)
def test_export_compiles(method, target, tmp_path):
    compile_export(exported(method, target), method, target, tmp_path)


@pytest.mark.parametrize("target", by_target())
def test_depth_map_export_compiles(target, tmp_path):
    text = exported("pom", target, depth_map=True)
    assert "Depth map: the red channel of rk_height_map holds depth" in text
    compile_export(text, "pom", target, tmp_path)


@pytest.mark.parametrize("target", by_target(("hlsl", "msl", "wgsl")))
@pytest.mark.parametrize("method", METHODS)
def test_translation_keeps_no_entry_point(method, target):
    code = re.sub(r"//[^\n]*", "", exported(method, target))
    assert "rk_stub" not in code
    assert not re.search(r"\b(main|frag_main|main0)\s*\(", code)
    assert not re.search(r"@fragment|SV_Target|\[\[stage_in\]\]", code)


@pytest.mark.xdist_group("export-hlsl")
@pytest.mark.parametrize("method", METHODS)
def test_hlsl_declares_textures_as_texture_and_sampler_state(method):
    text = exported(method, "hlsl")
    textures = re.findall(r"^Texture2D(?:Array)?<(?:float4|uint4)> (\w+);$", text,
                          re.MULTILINE)
    samplers = re.findall(r"^SamplerState sampler(\w+);$", text, re.MULTILINE)
    assert textures == samplers  # Unity pairs sampler<name> with the texture <name>
    assert "register(" not in text  # the engine's compiler assigns the slots
    glsl_samplers = re.findall(r"^uniform (?:highp )?u?sampler2D(?:Array)? (\w+);", exported(
        method, "glsl330"), re.MULTILINE)
    assert set(textures) <= set(glsl_samplers)


@pytest.mark.xdist_group("export-hlsl")
def test_hlsl_resource_declarations_can_be_left_to_the_engine(tmp_path):
    """With RK_NO_RESOURCE_DECLARATIONS the engine declares the textures under the same names."""
    from shader_compilers import compile_hlsl

    text = exported("exact", "hlsl")
    own = ("#define RK_NO_RESOURCE_DECLARATIONS\n"
           "Texture2D<float4> rk_height_map : register(t3);\n"
           "SamplerState samplerrk_height_map : register(s3);\n"
           "Texture2DArray<float4> rk_pyramid : register(t4);\n"
           "SamplerState samplerrk_pyramid : register(s4);\n"
           "cbuffer RkEngine : register(b2) { int u_wrap; };\n")
    compile_hlsl(own + text, "exact", tmp_path)


@pytest.mark.xdist_group("export-wgsl")
def test_wgsl_textures_are_bound_in_group_0_once_each():
    for method in METHODS:
        text = exported(method, "wgsl")
        bindings = re.findall(r"^@group\(0\) @binding\((\d+)\)", text, re.MULTILINE)
        assert len(bindings) == len(set(bindings)) and bindings, method
