"""The threejs target: a registered export whose header is the shared one, its GLSL the library's.

The browser's render of the module is checked against reliefkit's GL backend in
tests/web/test_threejs_proof.py; node's syntax check is in tests/cli/test_bake_cli.py.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from test_export_header import CONVENTIONS

import reliefkit as rk
from reliefkit.render import gl
from reliefkit.shaders import glsl_literal, method_glue
from reliefkit.shaders.export import TARGETS, export, threejs
from reliefkit.shaders.export.source import library, resources

PACKAGE = Path(__file__).resolve().parents[2] / "package.json"


def _glsl(module: str) -> str:
    """The module's ``GLSL`` string, decoded."""
    match = re.search(r"^export const GLSL = (\".*\");$", module, re.MULTILINE)
    assert match, "the module exports no GLSL"
    return json.loads(match.group(1))


def _head(module: str) -> str:
    lines = []
    for line in module.splitlines():
        if not line.startswith("//"):
            break
        lines.append(line.removeprefix("//").strip())
    return " ".join(lines)


def test_threejs_is_a_registered_target():
    assert TARGETS["threejs"].write is threejs.write and TARGETS["threejs"].suffix == ".js"


@pytest.mark.parametrize("method", gl.shader_methods())
def test_the_module_carries_the_library_with_its_fetch_counter(method):
    module = export(method, "threejs")
    assert module.isascii()
    glsl = _glsl(module)
    assert glsl == library(method, fetch_count=True) + method_glue(method)
    assert "#define RK_NO_FETCH_COUNT" not in glsl  # the 'fetches' output reads rk_fetches
    assert f"RkHit rk_{method}_defaults(RkRay ray)" in glsl and "#define RK_TRACE(ray)" in glsl
    # the engines' exports compile the counter out; only the define differs
    assert library(method) == "#define RK_NO_FETCH_COUNT\n" + glsl.removesuffix(
        method_glue(method))


@pytest.mark.parametrize("method", gl.shader_methods())
def test_the_header_is_the_shared_one(method):
    head = _head(export(method, "threejs"))
    for phrase in CONVENTIONS:
        assert phrase in head, phrase
    assert "compiled out" not in head and "rk_fetches counts" in head
    for param in rk.get(method).params:
        assert f"- {param.name} = {glsl_literal(param.default)}:" in head
    for resource in resources(library(method)):
        assert f"- {resource.name}: uniform {resource.glsl_type} {resource.name}" in head
    for function in (f"rk_{method}(", f"rk_{method}_defaults(", f"rk_{method}_uv("):
        assert function in head
    assert f"--method {method} --target threejs" in head


def test_depth_maps_are_refused_with_the_bake_named():
    with pytest.raises(ValueError, match=r"reliefkit bake --depth-map"):
        export("pom", "threejs", depth_map=True)


def test_the_pinned_versions_are_package_json_s():
    pinned = json.loads(PACKAGE.read_text())["dependencies"]
    assert threejs.package_versions() == {name: pinned[name] for name in threejs.IMPORTS}
    head = _head(export("pom", "threejs"))
    assert f"three.js {pinned['three']} (WebGL 2)" in head
    assert f"fast-png {pinned['fast-png']}" in head
