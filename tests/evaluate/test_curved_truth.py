"""The curved ground truth: against `exact` on a plane, a dense reference on a sphere, and the
tessellated mesh truth; the silhouette measure."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

import reliefkit as rk
from reliefkit.evaluate.curved import (
    curved_errors,
    outline,
    render_curved_truth,
    silhouette_error,
    trace_curved,
)
from reliefkit.render import render
from reliefkit.scene import Mesh, Scene, Sphere, generate_rays, make_scene

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scene"))
from mesh_cases import sphere_mesh


def smooth(size=32, seed=0):
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.standard_normal((size, size)), 2.0, mode="wrap")
    return rk.HeightField((noise - noise.min()) / (noise.max() - noise.min()))


@pytest.mark.parametrize("reference", ["bottom", "top"])
def test_on_a_plane_the_curved_truth_is_exact(reference):
    field = smooth()
    scene = make_scene(65, 30, width=24, height=18)
    truth = trace_curved(scene, field, scale=0.08, reference=reference)
    rays = generate_rays(scene)
    exact = rk.trace("exact", field, rays.uv, rays.view, scale=0.08, reference=reference)
    found = truth.uv.reshape(-1, 2)[rays.pixel]
    both = np.isfinite(found[:, 0])
    assert both.mean() > 0.95
    assert field.distance_texels(exact.uv[both], found[both]).max() < 1e-6


def dense_reference(scene, field, s, k, steps_per_texel=64):
    """The first crossing by brute force: fine samples along each ray, scipy's sampler, and
    the sphere's formulas written out here."""
    sphere = scene.surface
    radius, tiling = sphere.radius, sphere.tiling
    w_eq = 2 * np.pi * radius / tiling
    origin = np.asarray(scene.camera.position)
    directions = scene.camera.directions()
    outer = radius + (1 - k) * s * w_eq
    b = directions @ origin
    c = origin @ origin - outer**2
    disc = b * b - c
    enter = -b - np.sqrt(np.maximum(disc, 0))
    leave = -b + np.sqrt(np.maximum(disc, 0))
    step = w_eq * np.cos(np.radians(sphere.cap)) / field.shape[0] / steps_per_texel
    heights = field.heights.astype(np.float64)
    hit = np.zeros(directions.shape[0], dtype=bool)
    uv_out = np.full((directions.shape[0], 2), np.nan)

    def relief_gap(points):
        rho = np.linalg.norm(points, axis=-1)
        lam = np.arctan2(points[:, 0], points[:, 2])
        phi = np.arcsin(points[:, 1] / rho)
        uv = np.stack([(lam / (2 * np.pi) + 0.5) * tiling,
                       np.log(np.tan(np.pi / 4 + phi / 2)) * tiling / (2 * np.pi)], -1)
        h = ndimage.map_coordinates(heights, [uv[:, 1] * field.shape[0] - 0.5,
                                              uv[:, 0] * field.shape[1] - 0.5],
                                    order=1, mode="grid-wrap")
        gap = rho - radius - (h - k) * s * w_eq * np.cos(phi)
        return np.where(np.abs(phi) <= np.radians(sphere.cap), gap, 1.0), uv

    for i in np.flatnonzero(disc > 0):
        lam = np.arange(enter[i], leave[i], step)
        gaps, _ = relief_gap(origin + lam[:, None] * directions[i])
        under = np.flatnonzero(gaps <= 0)
        if under.size == 0:
            continue
        j = under[0]
        if j == 0:
            crossing = lam[0]
        else:  # linear interpolation between the two samples around the crossing
            crossing = lam[j - 1] + step * gaps[j - 1] / (gaps[j - 1] - gaps[j])
        hit[i] = True
        uv_out[i] = relief_gap((origin + crossing * directions[i])[None])[1][0]
    return hit.reshape(scene.camera.shape), uv_out.reshape(*scene.camera.shape, 2)


@pytest.mark.parametrize("reference", ["top", "bottom"])
def test_on_a_sphere_the_curved_truth_matches_a_dense_reference(reference):
    field = smooth(size=32, seed=1)
    scene = make_scene(30, 10, width=22, height=22, surface=Sphere(radius=0.5, tiling=4.0))
    s = 0.08
    k = rk.methods.REFERENCE_PLANES[reference]
    truth = trace_curved(scene, field, scale=s, reference=reference)
    hit, uv = dense_reference(scene, field, s, k)
    assert hit.sum() > 120
    # coverage: at most a grazing pixel differs on the outline
    assert np.count_nonzero(hit != truth.hit) <= 1
    both = hit & truth.hit
    error = field.distance_texels(uv[both], truth.uv[both])
    assert np.percentile(error, 99) < 0.02
    assert error.max() < 0.1


def test_tessellated_mesh_truth_matches_the_analytic_sphere():
    field = smooth(size=16, seed=2)
    positions, faces, uvs = sphere_mesh(lon=128, lat=64)
    mesh = Mesh.from_arrays(positions, faces, uvs)
    camera = make_scene(20, 10, width=24, height=24, surface="sphere").camera
    s = 0.06
    analytic = trace_curved(Scene(camera, surface=Sphere(radius=0.5, tiling=4.0, cap=80.0)),
                            field, scale=s, reference="top")
    meshed = trace_curved(Scene(camera, surface=mesh), field, scale=s, reference="top")
    assert np.count_nonzero(analytic.hit != meshed.hit) <= 2
    both = analytic.hit & meshed.hit
    error = field.distance_texels(analytic.uv[both], meshed.uv[both])
    # the base mesh is a polyhedron: its chords sit up to R(1 − cos(π/128)) inside the sphere
    assert np.median(error) < 0.05
    assert np.percentile(error, 95) < 0.2
    np.testing.assert_allclose(meshed.frame[both][:, 2], analytic.frame[both][:, 2], atol=0.05)


def test_silhouette_error_counts_pixels_against_the_outline():
    yy, xx = np.mgrid[:40, :40]
    truth = (xx - 20) ** 2 + (yy - 20) ** 2 <= 100
    assert silhouette_error(truth, truth) == 0.0
    length = int(outline(truth).sum())
    assert 40 < length < 80  # about the circumference of a radius-10 disk in 4-connected pixels
    shifted = np.roll(truth, 1, axis=1)
    wrong = int(np.count_nonzero(shifted != truth))
    assert silhouette_error(shifted, truth) == pytest.approx(wrong / length)
    grown = ndimage.binary_dilation(truth)
    assert silhouette_error(grown, truth) == pytest.approx(
        np.count_nonzero(grown & ~truth) / length)


def test_silhouettes_bring_the_outline_to_the_truth():
    material = rk.materials.builtin("bricks", size=64)
    scene = make_scene(40, 20, width=48, height=48, surface="sphere")
    s = 0.05
    truth = trace_curved(scene, material.height, scale=s, reference="bottom")
    plain = curved_errors(render(scene, material, "relief", scale=s, reference="bottom"),
                          truth, material.height)
    bent = curved_errors(render(scene, material, "relief", scale=s, reference="bottom",
                                silhouettes=True), truth, material.height)
    # without the option the relief above the sphere is cut at the mesh's outline
    assert plain["wrongly_uncovered"] > plain["outline"] // 2
    assert bent["silhouette_error"] < 0.25 * plain["silhouette_error"]
    assert bent["share_over_1"] < plain["share_over_1"]


def test_render_with_error_on_a_curved_surface_uses_the_curved_truth():
    material = rk.materials.builtin("bricks", size=32)
    scene = make_scene(40, 20, width=24, height=24, surface="sphere")
    result = render(scene, material, "pom", scale=0.05, reference="top", with_error=True)
    truth = render_curved_truth(scene, material, scale=0.05, reference="top")
    both = result.mask & truth.mask
    np.testing.assert_allclose(result.error[both],
                               material.height.distance_texels(result.uv[both], truth.uv[both]))
    assert np.isnan(result.error[~both]).all()
    stats = result.summary()
    assert 0.0 <= stats["share_over_1"] < 0.2
    assert truth.image[truth.mask].mean() > 0.01


def test_bad_inputs():
    scene = make_scene(40, 20, width=8, height=8, surface="sphere")
    with pytest.raises(ValueError, match="scale"):
        trace_curved(scene, smooth(8), scale=-1.0)
    with pytest.raises(ValueError, match="reference"):
        trace_curved(scene, smooth(8), scale=0.1, reference="side")
    with pytest.raises(ValueError, match="HeightField"):
        trace_curved(scene, np.zeros((4, 4)), scale=0.1)
