"""Exports with parameters of one's own (``reliefkit tune``'s): ``rk_<method>_defaults`` passes
them, the header lists them beside reliefkit's defaults, and every dialect still compiles."""

from __future__ import annotations

import re

import pytest
from shader_compilers import by_target, compile_export

from reliefkit.shaders.export import export

TUNED = {"layers": 0, "n_min": 3, "n_max": 41}


@pytest.mark.parametrize("target", by_target(("glsl330", "hlsl")))
def test_the_defaults_wrapper_passes_the_given_parameters(target, tmp_path):
    text = export("pom", target, params=TUNED)
    compile_export(text, "pom", target, tmp_path)
    code = re.sub(r"//[^\n]*", "", text)
    body = re.search(r"RkHit rk_pom_defaults\(RkRay ray\)\s*\{(.*?)\}", code, re.DOTALL).group(1)
    # pom(ray, n_min, n_max, layers, early_exit, silhouettes): the literals in the registry's
    # order, passed
    # as they are (GLSL) or through SPIRV-Cross's locals (HLSL)
    literals = (re.findall(r"return rk_pom\(ray, (.*)\);", body)[0].split(", ")
                if target == "glsl330" else re.findall(r"param_\d+ = (\w+);", body))
    assert literals == ["3", "41", "0", "true", "false"], body
    assert "// - n_min = 3 (reliefkit's default 8):" in text
    assert "// - n_max = 41 (reliefkit's default 32):" in text
    assert "// - layers = 0: a fixed layer" in text  # unchanged: no default beside it
    assert "tuned by" in text


def test_the_three_js_module_carries_them_too():
    text = export("iterative_robust", "threejs", params={"budget": 2.0})
    assert "return rk_iterative_robust(ray, 2.0, 1.3, 256, false);" in text
    assert "budget = 2.0 (reliefkit's default 1.0)" in text


def test_no_parameters_is_the_registered_defaults():
    assert export("pom") == export("pom", params={})
    assert "Parameters and their defaults" in export("pom")


@pytest.mark.parametrize("params, word", [({"layer": 3}, "no parameter 'layer'"),
                                          ({"n_min": 0}, "n_min"),
                                          ({"silhouettes": True}, "silhouettes=false")])
def test_bad_parameters_are_refused(params, word):
    with pytest.raises(ValueError, match=word):
        export("pom", params=params)
