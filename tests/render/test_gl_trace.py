"""GL vs CPU parity for every method, on the same (float32-exact) rays.

Tolerances come from measured filtering precision (tests/render/test_gl_precision.py and
docs/shaders.md): an R32F height read on llvmpipe is within 3.2e-6 of the float64 bilinear value,
which moves a single-step uv by far less than 0.01 texel, so the bound of the issue (0.05 texel
on ≥ 99.5 % of rays) leaves room only for the rare search step that a height error of that size
flips from above to below the surface.
"""

from __future__ import annotations

import numpy as np
import pytest
from gl_cases import bricks, bumps, float32_unit, rays

import reliefkit as rk
from reliefkit.render import gl

ITERATIVE = {"iterative", "iterative_robust"}
#: methods whose march approaches the surface asymptotically, so precision decides when it stops
ASYMPTOTIC = {"cone"}


def shader_methods():
    return [name for name in gl.shader_methods() if name not in ITERATIVE]


def search_methods():
    return [name for name in shader_methods()
            if "layers" in {p.name for p in rk.get(name).params}]


def test_every_method_has_a_shader_or_is_documented_as_cpu_only():
    missing = set(rk.methods.names()) - set(gl.shader_methods())
    assert missing <= set(gl.CPU_ONLY)


@pytest.mark.parametrize("method", shader_methods())
@pytest.mark.parametrize("reference", ["bottom", "top"])
@pytest.mark.parametrize("material", ["bumps", "bricks"])
def test_search_and_single_step_methods_match_the_cpu(method, reference, material):
    field = bumps() if material == "bumps" else bricks()
    uv, view = rays()
    cpu = rk.trace(method, field, uv, view, scale=0.1, reference=reference)
    gpu = gl.trace(method, field, uv, view, scale=0.1, reference=reference)
    error = field.distance_texels(gpu.uv, cpu.uv)
    assert np.mean(error <= 0.05) >= 0.995, f"{method}: max {error.max():.3g} texel"
    if method in ASYMPTOTIC:
        # float32 cone steps reach z <= h (and stop) sooner than float64 ones where the march
        # creeps up to the surface; measured: fewer fetches on the GPU, the same uv
        assert np.mean(gpu.fetches <= cpu.fetches) >= 0.99
        assert gpu.fetches.mean() >= 0.8 * cpu.fetches.mean()
        return
    assert np.mean(gpu.fetches == cpu.fetches) >= 0.995
    assert np.mean(gpu.iterations == cpu.iterations) >= 0.995
    assert np.array_equal(gpu.converged, cpu.converged)


@pytest.mark.parametrize("method", search_methods())
@pytest.mark.parametrize("params", [{"early_exit": False}, {"layers": 48}])
def test_search_variants_match_the_cpu(method, params):
    field = bricks()
    uv, view = rays(count_side=24, theta=(45.0, 80.0))
    cpu = rk.trace(method, field, uv, view, scale=0.08, **params)
    gpu = gl.trace(method, field, uv, view, scale=0.08, **params)
    assert np.mean(field.distance_texels(gpu.uv, cpu.uv) <= 0.05) >= 0.995
    assert np.mean(gpu.fetches == cpu.fetches) >= 0.995


@pytest.mark.parametrize("method", sorted(ITERATIVE & set(rk.methods.names())))
@pytest.mark.parametrize("material", ["bumps", "bricks"])
def test_iterative_methods_match_the_cpu_statistically(method, material):
    # The paper's iteration is chaotic where it oscillates (DESIGN §4), so per-pixel parity is
    # asked only where both backends converged to the same root; the rest is statistics.
    field = bumps() if material == "bumps" else bricks()
    uv, view = rays(theta=(60.0, 75.0, 85.0))
    scale = 0.1
    cpu = rk.trace(method, field, uv, view, scale=scale)
    gpu = gl.trace(method, field, uv, view, scale=scale)
    error = field.distance_texels(gpu.uv, cpu.uv)
    same_root = cpu.converged & gpu.converged & (error < 1.0)
    assert same_root.sum() > 0.2 * len(uv)
    assert np.mean(error[same_root] <= 0.05) >= 0.995
    truth_uv = rk.trace("exact", field, uv, view, scale=scale).uv
    off_cpu = np.mean(field.distance_texels(cpu.uv, truth_uv) > 1.0)
    off_gpu = np.mean(field.distance_texels(gpu.uv, truth_uv) > 1.0)
    assert abs(off_cpu - off_gpu) <= 0.01
    assert abs(gpu.fetches.mean() / cpu.fetches.mean() - 1.0) <= 0.02


@pytest.mark.parametrize("budget", [0.5, 1.0, 3.0])
def test_iterative_robust_budgets_match_the_cpu(budget):
    # below a texel the longer steps shorten; above one the landings pass cells taken as empty;
    # at the default, ray by ray too (the corner cones' steps and checks)
    field = bricks()
    uv, view = rays(theta=(45.0, 75.0, 85.0))
    cpu = rk.trace("iterative_robust", field, uv, view, scale=0.1, budget=budget)
    gpu = gl.trace("iterative_robust", field, uv, view, scale=0.1, budget=budget)
    error = field.distance_texels(gpu.uv, cpu.uv)
    assert np.mean(error <= 0.05) >= 0.99
    assert np.mean(gpu.fetches == cpu.fetches) >= 0.99


def test_iterative_is_exact_on_a_flat_field():
    # h constant: d shrinks by (1 − V_h) per step (DESIGN §4), so the GPU's fetch count is known.
    field = rk.HeightField(np.full((16, 16), 0.5))
    view = float32_unit(rk.view_vector(np.array([0.0, 60.0]), 0.0))
    uv = np.full((2, 2), 0.25)
    hits = gl.trace("iterative", field, uv, view, scale=0.1, threshold=1e-4)
    # θ = 0: one step lands exactly; θ = 60°: 0.5·0.5^k < 1e-4 first at k = 13
    assert hits.fetches.tolist() == [2, 14]
    assert hits.converged.all()
    # stopped with |d| < threshold: t within s·threshold/V_h of the root
    assert np.all(np.abs(hits.t - 0.05 / view[:, 2]) <= 0.1 * 1e-4 / view[:, 2])


def test_clamp_addressing_matches_the_cpu():
    field = bumps(addressing="clamp")
    uv, view = rays(count_side=16)
    uv = uv * 1.4 - 0.2  # rays that start beyond the edges
    for method in ("parallax", "angle_offset"):
        cpu = rk.trace(method, field, uv, view, scale=0.1)
        gpu = gl.trace(method, field, uv, view, scale=0.1)
        assert np.mean(field.distance_texels(gpu.uv, cpu.uv) <= 0.05) >= 0.995


def test_r16_heights_match_within_their_quantization():
    field = bumps()
    uv, view = rays(count_side=16)
    cpu = rk.trace("parallax", field, uv, view, scale=0.1)
    gpu = gl.trace("parallax", field, uv, view, scale=0.1, height_format="r16")
    # 16-bit quantization moves h by ≤ 7.7e-6 (half a step): ≤ s·7.7e-6·tan θ·W texel
    bound = 0.1 * 7.7e-6 * np.tan(np.radians(75.0)) * 64 + 1e-4
    assert field.distance_texels(gpu.uv, cpu.uv).max() <= bound


def test_parameters_reach_the_shader():
    field = bumps()
    uv, view = rays(count_side=8)
    hits = gl.trace("iterative", field, uv, view, scale=0.1, max_iterations=3, threshold=0.0)
    assert (hits.fetches == 3).all() and not hits.converged.any()


def test_bad_input_is_a_value_error():
    field = bumps()
    with pytest.raises(ValueError, match="no parameter"):
        gl.trace("parallax", field, [0.5, 0.5], [0, 0, 1.0], layers=3)
    with pytest.raises(ValueError, match="V_h > 0"):
        gl.trace("parallax", field, [0.5, 0.5], [1.0, 0, 0])
    with pytest.raises(ValueError, match="format"):
        gl.trace("parallax", field, [0.5, 0.5], [0, 0, 1.0], height_format="rgba8")


def test_no_context_is_one_clear_error(monkeypatch):
    import moderngl

    from reliefkit.render import gl_context

    def fail(**kwargs):
        raise Exception("eglGetDisplay failed\nmore detail")

    monkeypatch.setattr(gl_context, "_CONTEXT", None)
    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(gl.GLUnavailableError) as info:
        gl_context.context()
    assert "\n" not in str(info.value) and "eglGetDisplay failed" in str(info.value)


def test_the_max_mip_uploads_as_its_16_bit_codes():
    from reliefkit.materials.maps import codes
    from reliefkit.materials.maxmip import max_mip
    from reliefkit.render import gl_context

    field = rk.HeightField(np.random.default_rng(4).random((24, 40)), "clamp")
    mip, _ = max_mip(field)
    texture = gl_context.map_texture(mip.texture())
    try:
        assert texture.dtype == "nu2" and texture.components == 1
        for k, level in enumerate(mip.levels):
            # GL's own mip chain: each level's size is the max mip's
            back = np.frombuffer(texture.read(level=k, alignment=1), dtype=np.uint16)
            np.testing.assert_array_equal(back.reshape(level.shape), codes(level, "unorm16"))
    finally:
        texture.release()


@pytest.mark.parametrize("method", ["qdm", "maxmip"])
@pytest.mark.parametrize("params", [{}, {"max_iterations": 6}])
def test_max_mip_peers_match_the_cpu_on_a_clamped_odd_field(method, params):
    # sizes that are no powers of two (levels fold an odd row and column) and rays that start
    # beyond the clamped edges; capped, the walks stop at the same step
    u = (np.arange(50) + 0.5) / 50
    v = (np.arange(36) + 0.5) / 36
    x, y = np.meshgrid(u, v)
    heights = 0.5 + 0.3 * np.sin(5 * x + 1.3) * np.cos(7 * y) + 0.2 * np.cos(17 * x * y)
    field = rk.HeightField(np.clip(heights, 0, 1), "clamp")
    uv, view = rays(count_side=24, theta=(40.0, 70.0, 84.0), seed=3)
    uv = uv * 1.4 - 0.2
    cpu = rk.trace(method, field, uv, view, scale=0.1, **params)
    gpu = gl.trace(method, field, uv, view, scale=0.1, **params)
    assert np.mean(field.distance_texels(gpu.uv, cpu.uv) <= 0.05) >= 0.995
    assert np.mean(gpu.fetches == cpu.fetches) >= 0.995
    assert np.mean(gpu.iterations == cpu.iterations) >= 0.995
    assert np.mean(gpu.converged == cpu.converged) >= 0.995
    if params:
        assert 0.05 < np.mean(~cpu.converged) < 0.95  # both kinds of ray are compared


@pytest.mark.parametrize("method", ["exact", "maxmip", "iterative_robust"])
@pytest.mark.parametrize("addressing", ["wrap", "clamp"])
def test_a_gathered_cell_is_the_four_fetched_texels(monkeypatch, method, addressing):
    # the cell solve reads a cell's corners with one textureGather where the driver has it; the
    # sampler's addressing then wraps or clamps them, as texelFetch's indices do by hand
    from reliefkit.render import gl_context

    if "GL_ARB_texture_gather" not in gl_context.context().extensions:
        pytest.skip("this driver has no GL_ARB_texture_gather")
    field = bumps(addressing=addressing)
    uv, view = rays(count_side=16, theta=(40.0, 70.0, 84.0), seed=5)
    uv = uv * 1.4 - 0.2  # rays that start beyond the edges
    gathered = gl.trace(method, field, uv, view, scale=0.1)
    program = gl_context.program

    def fetched(fragment, method_name, defines=None, **kwargs):
        return program(fragment, method_name, {**(defines or {}), "RK_GATHER": False}, **kwargs)

    monkeypatch.setattr(gl_context, "program", fetched)
    four = gl.trace(method, field, uv, view, scale=0.1)
    assert np.array_equal(gathered.t, four.t)
    assert np.array_equal(gathered.fetches, four.fetches)


@pytest.mark.parametrize("method", ["exact", "maxmip", "qdm", "iterative_robust"])
@pytest.mark.parametrize("addressing", ["wrap", "clamp"])
def test_the_addressing_built_in_traces_as_the_uniform_says(monkeypatch, method, addressing):
    # the runtime builds each program for its field's addressing (RK_WRAP), folding the other
    # addressing's tests away; an exported shader reads it from u_wrap: the hits are the same
    from reliefkit.render import gl_context

    field = bumps(addressing=addressing)
    uv, view = rays(count_side=16, theta=(40.0, 70.0, 84.0), seed=7)
    uv = uv * 1.4 - 0.2  # rays that start beyond the edges
    built_in = gl.trace(method, field, uv, view, scale=0.1)
    program = gl_context.program
    seen = []

    def uniform(fragment, method_name, defines=None, **kwargs):
        seen.append((defines or {}).get("RK_WRAP"))
        rest = {k: v for k, v in (defines or {}).items() if k != "RK_WRAP"}
        return program(fragment, method_name, rest, **kwargs)

    monkeypatch.setattr(gl_context, "program", uniform)
    from_uniform = gl.trace(method, field, uv, view, scale=0.1)
    assert seen == [int(addressing == "wrap")]
    assert np.array_equal(built_in.t, from_uniform.t)
    assert np.array_equal(built_in.fetches, from_uniform.fetches)
