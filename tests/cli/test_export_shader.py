"""``reliefkit export-shader``: every target written through the command line, and bad input.

The compilers' checks of every method and target are in tests/shaders/test_export_targets.py;
here each target goes through the command once, every method's GLSL snippet is compiled as the
command writes it, and bad input gives one line and exit 2.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import reliefkit as rk
from reliefkit.cli import main
from reliefkit.render import gl
from reliefkit.shaders.export import TARGETS, tools

# the compiler checks live beside the shader tests
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "shaders"))
from shader_compilers import TARGET_CHECKS, compile_export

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


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as stop:  # argparse's own errors
        return stop.code


@pytest.mark.parametrize("target", TARGET_CHECKS)
def test_export_to_a_file_compiles(target, tmp_path, capsys):
    out = tmp_path / f"rk_relief.{target}"
    assert main(["export-shader", "--method", "relief", "--target", target, "-o", str(out)]) == 0
    assert capsys.readouterr().err == f"wrote {out}\n"
    compile_export(out.read_text(encoding="ascii"), "relief", target, tmp_path)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_standard_output_by_default(capsys):
    assert main(["export-shader", "--method", "iterative"]) == 0
    out = capsys.readouterr().out
    # the registered defaults, in the registry's order; the silhouettes option (off) is a
    # trailing bool where the method has it
    names = [p.name for p in rk.get("iterative").params]
    assert names[:2] == ["max_iterations", "threshold"] and set(names[2:]) <= {"silhouettes"}
    tail = ", false" if "silhouettes" in names else ""
    assert f"return rk_iterative(ray, 16, 0.0001{tail});" in out
    assert out.startswith("// reliefkit ") and "\n#version" not in out


@pytest.mark.parametrize("target", list(PRELUDE))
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
    # extra textures are documented in the header
    for sampler in ("rk_cone_map", "rk_pyramid", "rk_max_mip"):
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


@pytest.mark.parametrize("argv", [
    ["--method", "pom", "--target", "vulkan"],
    ["--method", "no_such_method"],
    ["--target", "hlsl"],
])
def test_unknown_target_or_method_is_one_line_exit_2(argv, capsys):
    assert _exit_code(["export-shader", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and "error:" in captured.err


def test_output_in_a_missing_folder_is_one_line_naming_no_temporary_file(tmp_path, capsys):
    out = tmp_path / "missing" / "rk_pom.hlsl"
    assert _exit_code(["export-shader", "--method", "pom", "--target", "hlsl",
                       "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == (f"reliefkit: error: cannot write {out}: folder {str(out.parent)!r} does not "
                   "exist\n")
    assert not (tmp_path / "missing").exists()


def test_output_that_is_a_folder_is_refused(tmp_path, capsys):
    assert _exit_code(["export-shader", "--method", "pom", "-o", str(tmp_path)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_a_missing_compiler_leaves_the_old_file(tmp_path, capsys, monkeypatch):
    out = tmp_path / "rk_pom.metal"
    out.write_text("keep me")
    real = tools.shutil.which
    monkeypatch.setattr(tools.shutil, "which", lambda name: None if name == "spirv-cross"
                        else real(name))
    assert _exit_code(["export-shader", "--method", "pom", "--target", "msl",
                       "-o", str(out)]) == 2
    assert capsys.readouterr().err == ("reliefkit: error: spirv-cross not found; install the "
                                       "Debian package spirv-cross\n")
    assert out.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rk_pom.metal"]


def test_a_failed_write_names_the_file_not_the_temporary(tmp_path, capsys, monkeypatch):
    from reliefkit.cli import export_shader

    out = tmp_path / "rk_pom.glsl"

    def full_disk(path, text):
        raise OSError(28, "No space left on device", str(tmp_path / ".rk_pom.glsl.x1y2.glsl"))

    monkeypatch.setattr(export_shader, "write_text", full_disk)
    assert _exit_code(["export-shader", "--method", "pom", "-o", str(out)]) == 2
    assert capsys.readouterr().err == (f"reliefkit: error: cannot write {out}: No space left "
                                       "on device\n")


def test_help_lists_every_target(capsys):
    with pytest.raises(SystemExit):
        main(["export-shader", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for target in (*TARGET_CHECKS, "threejs"):
        assert f"{target}:" in text
    assert set(TARGETS) == {*TARGET_CHECKS, "threejs"}
