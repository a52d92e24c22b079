"""GL vs CPU parity of the silhouettes option: the bent ray, misses, and curved scenes."""

import numpy as np
import pytest
from gl_cases import bricks, bumps, rays

import reliefkit as rk
from reliefkit.render import gl, render
from reliefkit.scene import make_scene

SUPPORTED = ("steep", "pom", "relief", "secant", "iterative", "parallax", "offset_limiting",
             "angle_offset", "cone", "qdm", "maxmip", "iterative_robust")
#: methods whose march approaches the surface asymptotically, so precision decides when it stops
ASYMPTOTIC = {"cone"}


@pytest.mark.parametrize("method", SUPPORTED)
@pytest.mark.parametrize("reference", ["bottom", "top"])
@pytest.mark.parametrize("material", ["bumps", "bricks"])
def test_bent_rays_match_the_cpu(method, reference, material):
    field = bumps() if material == "bumps" else bricks()
    uv, view = rays()
    bend = np.random.default_rng(5).uniform(-1.0, 4.0, uv.shape[0])
    bend = bend.astype(np.float32).astype(np.float64)
    cpu = rk.trace(method, field, uv, view, scale=0.1, reference=reference, bend=bend,
                   silhouettes=True)
    gpu = gl.trace(method, field, uv, view, scale=0.1, reference=reference, bend=bend,
                   silhouettes=True)
    assert (~cpu.valid).any()  # the bends make some rays miss
    assert np.mean(cpu.valid == gpu.valid) >= 0.995
    both = cpu.valid & gpu.valid
    error = field.distance_texels(gpu.uv[both], cpu.uv[both])
    assert np.mean(error <= 0.05) >= 0.995, f"{method}: max {error.max():.3g} texel"
    if method in ASYMPTOTIC:
        # as on the plane (test_gl_trace): float32 cone steps stop sooner, the same uv
        assert np.mean(gpu.fetches <= cpu.fetches) >= 0.99
        assert gpu.fetches.mean() >= 0.8 * cpu.fetches.mean()
        return
    assert np.mean(gpu.fetches == cpu.fetches) >= 0.99


@pytest.mark.parametrize("surface", ["sphere", "torus"])
@pytest.mark.parametrize("reference", ["bottom", "top"])
def test_curved_scene_parity(surface, reference):
    material = rk.materials.builtin("bricks", size=64)
    scene = make_scene(55, 30, width=40, height=30, surface=surface)
    for method in ("pom", "iterative", "iterative_robust"):
        cpu = render(scene, material, method, reference=reference, silhouettes=True)
        gpu = render(scene, material, method, reference=reference, silhouettes=True,
                     backend="gl")
        assert np.mean(cpu.mask == gpu.mask) >= 0.995
        both = cpu.mask & gpu.mask
        close = np.abs(cpu.image[both] - gpu.image[both]).max(axis=-1) < 0.02
        depth_close = np.isclose(gpu.depth[both], cpu.depth[both], rtol=1e-4)
        # float32 flips a rare search step, and the paper's iteration is chaotic (DESIGN §4)
        share = 0.98 if method == "iterative" else 0.995  # pom: a rare search step flips
        assert close.mean() >= share and depth_close.mean() >= share
        assert np.all(np.isinf(gpu.depth[~gpu.mask]))


def test_iterative_robust_default_is_on_on_a_sphere_on_both_backends():
    material = rk.materials.builtin("bricks", size=32)
    scene = make_scene(40, 20, width=32, height=24, surface="sphere")
    cpu = render(scene, material, "iterative_robust", reference="bottom")
    gpu = render(scene, material, "iterative_robust", reference="bottom", backend="gl")
    assert cpu.params["silhouettes"] and gpu.params["silhouettes"]
    assert (cpu.covered & ~cpu.mask).any()  # rays that left the relief volume
    assert np.mean(cpu.mask == gpu.mask) >= 0.99
