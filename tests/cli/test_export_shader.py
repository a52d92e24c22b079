"""``reliefkit export-shader``: every exported snippet compiles with glslang, in both dialects."""

from __future__ import annotations

import subprocess

import pytest

import reliefkit as rk
from reliefkit.cli import main
from reliefkit.render import gl
from reliefkit.shaders.export import TARGETS

PRELUDE = {"glsl330": "#version 330 core\n", "gles300": "#version 300 es\nprecision highp float;\n"}

MAIN = """
in vec2 v_uv;
in vec3 v_view;
layout(location = 0) out vec4 colour;
void main() {
    rk_grad_x = dFdx(v_uv);
    rk_grad_y = dFdy(v_uv);
    RkRay ray = rk_make_ray(v_uv, normalize(v_view), 0.1, 0.0);
    RkHit hit = rk_METHOD_defaults(ray);
    colour = vec4(ray.p0 + hit.t * ray.V.xy, hit.t, 1.0);
}
"""


@pytest.mark.parametrize("target", list(TARGETS))
@pytest.mark.parametrize("method", gl.shader_methods())
def test_exported_shader_compiles(method, target, tmp_path):
    out = tmp_path / f"{method}.glsl"
    assert main(["export-shader", "--method", method, "--target", target, "-o", str(out)]) == 0
    text = out.read_text()
    assert text.isascii()
    spec = rk.get(method)
    for param in spec.params:  # every parameter and its default is documented in the header
        assert f"- {param.name} = " in text
    assert "TOWARD the eye" in text and "ref_factor" in text
    for sampler in ("rk_cone_map", "rk_pyramid"):  # extra textures are documented in the header
        if f"uniform sampler2D {sampler}" in text or f"sampler2DArray {sampler}" in text:
            assert f"// - {sampler}:" in text
    shader = tmp_path / f"{method}_{target}.frag"
    shader.write_text(PRELUDE[target] + text + MAIN.replace("METHOD", method))
    done = subprocess.run(["glslangValidator", str(shader)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_depth_map_export_reads_one_minus_depth(capsys):
    assert main(["export-shader", "--method", "pom", "--depth-map"]) == 0
    text = capsys.readouterr().out
    assert text.count("#define RK_DEPTH_MAP") == 1 and "1.0 - RK_READ_HEIGHT" in text
    assert "Depth map" in text


def test_defaults_wrapper_uses_registered_defaults(capsys):
    assert main(["export-shader", "--method", "iterative"]) == 0
    assert "return rk_iterative(ray, 16, 0.0001, false);" in capsys.readouterr().out


def test_unknown_target_is_exit_2(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["export-shader", "--method", "pom", "--target", "hlsl"])
    assert stop.value.code == 2
