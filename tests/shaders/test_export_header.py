"""The comment block of every export: conventions, textures, functions, defaults, pure ASCII."""

from __future__ import annotations

import re

import pytest
from shader_compilers import by_target, exported, written

import reliefkit as rk
from reliefkit.render import gl
from reliefkit.shaders import glsl_literal
from reliefkit.shaders.export import export, header
from reliefkit.shaders.export.source import compiled, resources

METHODS = gl.shader_methods()

CONVENTIONS = ("TOWARD the eye", "V.z > 0", "ref_factor", "Texel centres and rows",
               "((j + 0.5)/W, (i + 0.5)/H)", "s (scale)", "never wrapped", "B = +v",
               "Height map: h in [0, 1], 1 = highest")

#: how each dialect declares a texture (the name is group 1)
TEXTURE_DECLARATIONS = {
    "glsl330": r"^uniform (?:highp )?u?sampler\w* (\w+);",
    "gles300": r"^uniform (?:highp )?u?sampler\w* (\w+);",
    "hlsl": r"^Texture\w*<(?:float4|uint4)> (\w+);",
    "msl": r"\btexture\w*<(?:float|uint)> (\w+)\b",
    "wgsl": r"^var (\w+): texture_\w+",
}


def _comment(text: str) -> str:
    return "".join(line for line in text.splitlines(keepends=True) if line.startswith("//"))


@pytest.mark.parametrize("target", by_target())
@pytest.mark.parametrize("method", METHODS)
def test_header_states_conventions_and_defaults(method, target):
    text = exported(method, target)
    head = _comment(text)
    flat = " ".join(line.removeprefix("//").strip() for line in head.splitlines())
    for phrase in CONVENTIONS:
        assert phrase in flat, phrase
    for param in rk.get(method).params:
        assert f"// - {param.name} = {glsl_literal(param.default)}:" in head
    for function in (f"rk_{method}(", f"rk_{method}_defaults(", f"rk_{method}_uv(",
                     "rk_make_ray("):
        assert re.search(rf"^//     .*\b{re.escape(function)}", head, re.MULTILINE), function
    assert "struct RkRay {" in head and "struct RkHit {" in head


@pytest.mark.parametrize("target", by_target())
@pytest.mark.parametrize("method", METHODS)
def test_every_texture_and_uniform_is_documented(method, target):
    text = exported(method, target)
    head, code = _comment(text), re.sub(r"//[^\n]*", "", text)
    textures = set(re.findall(TEXTURE_DECLARATIONS[target], code, re.MULTILINE))
    values = {name for name in re.findall(r"^uniform (?:int|float|bool) (\w+);",
                                          exported(method, "glsl330"), re.MULTILINE)
              if re.search(rf"\b{name}\b", code)}
    for name in textures | values:
        assert f"// - {name}: " in head, name
    if not textures:
        assert "// - none: the method reads no texture." in head


@pytest.mark.parametrize("method", METHODS)
def test_every_texture_is_described(method):
    """A texture a shader declares needs an entry in header.RESOURCE_NOTES (its format, source)."""
    for resource in resources(exported(method, "glsl330")):
        text = header.note(method, resource.name)
        assert "not described here" not in text, (
            f"add {resource.name!r} to reliefkit.shaders.export.header.RESOURCE_NOTES")
        if resource.is_texture and resource.name != "rk_height_map":
            assert "written by `reliefkit bake`" in text.replace("Written", "written")
        if resource.is_texture:
            assert re.search(r"\b(unorm|FLOAT|R32F|RG32F)\b", text)  # its format is stated


@pytest.mark.parametrize("target", by_target())
@pytest.mark.parametrize("method", METHODS)
def test_export_is_ascii_with_nothing_replaced(method, target):
    """Every non-ASCII character is spelled out, none turned into '?'."""
    raw = written(method, target)  # before the ASCII pass
    text = exported(method, target)
    assert text.isascii()
    assert text.count("?") == raw.count("?")


@pytest.mark.parametrize("target", by_target())
def test_export_is_the_writers_text_in_ascii(target):
    assert export("secant", target) == exported("secant", target)


def test_greek_letters_are_spelled_by_name():
    raw = written("iterative_robust", "glsl330")
    assert "γ" in raw  # the shader's comments use it: otherwise this test checks nothing
    text = exported("iterative_robust", "glsl330")
    assert "gamma_c = c/(c*V.z + s*sin theta)" in text


@pytest.mark.parametrize("method", METHODS)
def test_texture_notes_match_how_the_shader_declares_them(method):
    """A note written for one layout must not outlive it: an array texture is called one."""
    for resource in resources(exported(method, "glsl330")):
        text = header.note(method, resource.name)
        assert ("ARRAY" in text) == ("Array" in resource.glsl_type), resource.name


def test_a_conservative_cone_map_is_read_unfiltered_at_level_0():
    """A mip or a filter of a conservative cone map averages cones (wider than the narrowest):
    `iterative_robust` reads its texel quads packed, unfiltered, and its header says how."""
    reads = {r.name: r.reads for r in compiled("iterative_robust").found}
    assert set(reads["rk_cone_map"]) <= {"texelFetch", "textureGather", "textureSize"}
    assert "texelFetch" in reads["rk_cone_map"]
    text = re.sub(r"\s+", " ", _comment(exported("iterative_robust", "glsl330")).replace("//", ""))
    assert "uploaded PACKED: one R32UI texel per texel" in text
    assert "no filtering and no mips" in text
    assert "uniform highp usampler2D rk_cone_map;" in exported("iterative_robust", "glsl330")
    # the relaxed map of `cone` may have mips: read with the pixel's footprint
    assert {r.name: r.reads for r in compiled("cone").found}["rk_cone_map"] == ("textureGrad",)
