"""Op counts read from SPIR-V: the paper's claim, and the counting rule on hand-made loops."""

from __future__ import annotations

import pytest

import reliefkit as rk
from reliefkit import ops, shaders


def test_iterative_costs_the_papers_3_multiplications_and_4_additions():
    counted = ops.method_ops("iterative")
    assert len(counted.loops) == 1
    step = counted.loops[0].per_iteration
    assert (step.mul, step.add, step.fma, step.fetch) == (3, 4, 0, 1)
    assert (step.div, step.sqrt, step.transcendental) == (0, 0, 0)
    assert "max_iterations" in counted.loops[0].source


@pytest.mark.parametrize("method", [m for m in rk.methods.names() if shaders.has_method(m)])
def test_every_method_compiles_and_counts(method):
    counted = ops.method_ops(method)
    if rk.get(method).local and not counted.loops:
        expected = 0 if method in ("flat", "normal") else 1
        assert counted.per_pixel.fetch == expected
    for loop in counted.loops:
        assert loop.depth >= 1 and loop.line > 0


def test_the_max_mip_peers_loops():
    qdm = ops.method_ops("qdm")
    descent = [loop for loop in qdm.loops if "max_iterations" in loop.source]
    refine = [loop for loop in qdm.loops if "refinement_steps" in loop.source]
    assert len(descent) == 1 and len(refine) == 1
    assert refine[0].depth == descent[0].depth + 1  # the bisections end the descent
    step = refine[0].per_iteration
    # mid = (a + b)·0.5 (1 add, 1 mul), P = p0 + mid·V.xy (2 mul, 2 add), s·h − mid·V.z
    # (2 mul, 1 add)
    assert (step.mul, step.add, step.div, step.fetch) == (5, 4, 0, 1)
    assert descent[0].per_iteration.fetch == 2  # a node read; a height read where a cell is tested
    maxmip = ops.method_ops("maxmip")
    walk = [loop for loop in maxmip.loops if "max_iterations" in loop.source]
    # a node read, or a patch read: its four texels by texelFetch (one fetch by DESIGN §2)
    assert len(walk) == 1 and walk[0].per_iteration.fetch == 5


LOOP = """#version 400 core
uniform sampler2D tex;
uniform int n;
in vec2 uv0;
in vec3 V;
layout(location = 0) out vec4 color;
void main() {
    vec2 p = uv0;
    float h = 0.0;
    for (int i = 0; i < n; ++i) {
        float d = texture(tex, p).r - h;
        p += d * (V.xy * V.z);   // V.xy·V.z is loop-invariant: 2 mul hoisted
        h = BODY;
    }
    color = vec4(p, h, 1.0);
}
"""


def count_loop(body: str) -> ops.ShaderOps:
    source = LOOP.replace("BODY", body)
    return ops.count(ops.compile_spirv(source), "test", source)


def test_invariant_products_are_hoisted_and_fma_is_a_mul_and_an_add():
    plain = count_loop("h + d * V.z")
    step = plain.loops[0].per_iteration
    # d (1 add), p += d·w (2 mul, 2 add), h + d·V.z (1 mul, 1 add); V.xy·V.z hoisted
    assert (step.mul, step.add, step.fetch) == (3, 4, 1)
    assert plain.per_pixel.mul == 2
    fused = count_loop("fma(d, V.z, h)").loops[0].per_iteration
    assert (fused.mul, fused.add, fused.fma) == (3, 4, 1)


def test_work_that_depends_on_the_loop_is_not_hoisted():
    step = count_loop("h + d * sqrt(V.z) / (p.x + 2.0)").loops[0].per_iteration
    # sqrt(V.z) is invariant; the division by (p.x + 2) is not
    assert (step.div, step.sqrt, step.add) == (1, 0, 5)


def test_nested_loops_are_counted_apart():
    source = LOOP.replace("BODY", "h + d").replace(
        "        float d = texture(tex, p).r - h;",
        "        float d = texture(tex, p).r - h;\n"
        "        for (int j = 0; j < 4; ++j) { d = d * 0.5 + texture(tex, p * d).r; }")
    counted = ops.count(ops.compile_spirv(source), "test", source)
    assert sorted(loop.depth for loop in counted.loops) == [1, 2]
    inner = next(loop for loop in counted.loops if loop.depth == 2).per_iteration
    assert (inner.mul, inner.add, inner.fetch) == (3, 1, 1)


def test_a_shader_that_does_not_compile_is_a_value_error():
    with pytest.raises(ValueError, match="glslangValidator"):
        ops.compile_spirv("#version 330 core\nvoid main() { undefined_name = 1.0; }\n")
