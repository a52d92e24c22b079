"""GL vs CPU parity of the silhouettes option: the bent ray, misses, and curved scenes."""

import numpy as np
import pytest
from gl_cases import bricks, bumps, rays

import reliefkit as rk
from reliefkit.render import gl, render
from reliefkit.scene import make_scene

SUPPORTED = ("steep", "pom", "relief", "secant", "iterative", "parallax", "offset_limiting",
             "angle_offset")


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
    assert np.mean(gpu.fetches == cpu.fetches) >= 0.99


@pytest.mark.parametrize("surface", ["sphere", "torus"])
@pytest.mark.parametrize("reference", ["bottom", "top"])
def test_curved_scene_parity(surface, reference):
    material = rk.materials.builtin("bricks", size=64)
    scene = make_scene(55, 30, width=40, height=30, surface=surface)
    for method in ("pom", "iterative"):
        cpu = render(scene, material, method, reference=reference, silhouettes=True)
        gpu = render(scene, material, method, reference=reference, silhouettes=True,
                     backend="gl")
        assert np.mean(cpu.mask == gpu.mask) >= 0.995
        both = cpu.mask & gpu.mask
        close = np.abs(cpu.image[both] - gpu.image[both]).max(axis=-1) < 0.02
        depth_close = np.isclose(gpu.depth[both], cpu.depth[both], rtol=1e-4)
        # float32 flips a rare search step, and the paper's iteration is chaotic (DESIGN §4)
        share = 0.995 if method == "pom" else 0.98  # pom: a rare search step flips
        assert close.mean() >= share and depth_close.mean() >= share
        assert np.all(np.isinf(gpu.depth[~gpu.mask]))
