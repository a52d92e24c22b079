"""The sphere and the torus: frames, conformal texture coordinates, curvature, offset shells."""

import numpy as np
import pytest

from reliefkit.methods._silhouette import bend_values
from reliefkit.scene import Sphere, Torus, generate_rays, make_scene


def rays_at(surface, count=400, seed=0, distance=3.0):
    """Rays from a camera on +z (the sphere) or above the torus toward random surface points."""
    rng = np.random.default_rng(seed)
    origin = np.array([0.3, 0.4, distance])
    reach = 0.7 * surface.bounding_radius
    targets = rng.uniform(-reach, reach, (count, 3)) * [1, 1, 0]
    directions = targets - origin
    return origin, directions / np.linalg.norm(directions, axis=-1, keepdims=True)


@pytest.mark.parametrize("surface", [Sphere(radius=0.5, tiling=4.0),
                                     Torus(tube=0.25, tiling=8.0, tube_tiling=4.0)])
def test_frames_are_right_handed_orthonormal_and_the_normal_is_the_surface_normal(surface):
    origin, directions = rays_at(surface)
    hits = surface.intersect(origin, directions)
    assert hits.hit.mean() > 0.5
    frame = hits.frame[hits.hit]
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", frame, frame),
                               np.broadcast_to(np.eye(3), frame.shape), atol=1e-12)
    np.testing.assert_allclose(np.cross(frame[:, 0], frame[:, 1]), frame[:, 2], atol=1e-12)
    # the normal is the gradient of the height above the surface (its signed distance)
    points = hits.position[hits.hit]
    eps = 1e-6
    gradient = np.stack([(surface.project(points + eps * e).height
                          - surface.project(points - eps * e).height) / (2 * eps)
                         for e in np.eye(3)], axis=-1)
    np.testing.assert_allclose(gradient, frame[:, 2], atol=1e-6)
    np.testing.assert_allclose(surface.project(points).height, 0.0, atol=1e-10)


@pytest.mark.parametrize("surface", [Sphere(radius=0.5, tiling=4.0),
                                     Torus(tube=0.25, tiling=8.0, tube_tiling=4.0)])
def test_texture_coordinates_are_conformal_with_the_reported_scale(surface):
    origin, directions = rays_at(surface, count=200, seed=1)
    hits = surface.intersect(origin, directions)
    points = hits.position[hits.hit]
    frame, scale = hits.frame[hits.hit], hits.scale[hits.hit]
    eps = 1e-6
    # moving a world distance eps along T (B) moves uv by eps/w along u (v) and not across
    for axis in (0, 1):
        step = surface.project(points + eps * frame[:, axis]).uv - \
            surface.project(points - eps * frame[:, axis]).uv
        step = step / (2 * eps)
        expected = np.zeros_like(step)
        expected[:, axis] = 1.0 / scale
        np.testing.assert_allclose(step, expected, rtol=1e-5, atol=1e-5 / scale.min())


def test_sphere_bend_is_half_the_horizontal_view_squared_over_the_radius():
    scene = make_scene(40, 20, width=24, height=24, surface=Sphere(radius=0.5, tiling=4.0))
    rays = generate_rays(scene)
    horizontal = np.sum(rays.view[:, :2] ** 2, axis=-1)
    np.testing.assert_allclose(rays.bend(), 0.5 * horizontal * rays.scale / 0.5, rtol=1e-12)
    np.testing.assert_allclose(rays.curvature, np.tile([-2.0, 0.0, -2.0], (rays.count, 1)))


def test_torus_curvature_is_its_second_fundamental_form():
    torus = Torus(tube=0.2, tiling=6.0, tube_tiling=3.0)
    ring, tube = torus.ring, torus.tube
    assert ring == pytest.approx(0.2 * np.sqrt(5.0))
    origin, directions = rays_at(torus, count=300, seed=2, distance=2.0)
    hits = torus.intersect(origin, directions)
    frame = hits.frame[hits.hit]
    points = hits.position[hits.hit]
    # second derivative of the surface along T and B, numerically, dotted with N
    eps = 1e-4
    for axis, column in ((0, 0), (1, 2)):
        def on_surface(x):
            foot = torus.project(x)
            return x - foot.height[:, None] * foot.frame[:, 2]
        ahead = on_surface(points + eps * frame[:, axis])
        behind = on_surface(points - eps * frame[:, axis])
        second = np.sum((ahead + behind - 2 * points) * frame[:, 2], axis=-1) / eps**2
        np.testing.assert_allclose(hits.curvature[hits.hit][:, column], second, atol=2e-3)
    # the closed form, a saddle on the inner side: cos β = N·(cos α, sin α, 0), T = (−sin α, cos α)
    cos_b = frame[:, 2, 0] * frame[:, 0, 1] - frame[:, 2, 1] * frame[:, 0, 0]
    assert cos_b.min() < -0.3  # the inner side is in view
    np.testing.assert_allclose(hits.curvature[hits.hit][:, 0],
                               -cos_b / (ring + tube * cos_b), atol=1e-9)


def test_torus_intersection_matches_the_quartic_roots():
    torus = Torus(tube=0.25, tiling=8.0, tube_tiling=4.0)
    origin, directions = rays_at(torus, count=60, seed=3)
    hits = torus.intersect(origin, directions)
    big, small = torus.ring, torus.tube
    for k in range(directions.shape[0]):
        o, d = origin, directions[k]
        # (|X|² + R² − r²)² − 4R²(x² + y²) along the ray, a quartic in λ
        a = d @ d
        b = 2 * o @ d
        c = o @ o + big**2 - small**2
        quadratic = np.poly1d([a, b, c])
        planar = np.poly1d([d[0]**2 + d[1]**2, 2 * (o[0] * d[0] + o[1] * d[1]),
                            o[0]**2 + o[1]**2])
        roots = (quadratic**2 - 4 * big**2 * planar).roots
        real = np.sort(roots[(np.abs(roots.imag) < 1e-9) & (roots.real > 0)].real)
        assert hits.hit[k] == (real.size > 0)
        if real.size:
            assert hits.distance[k] == pytest.approx(real[0], abs=1e-9)


@pytest.mark.parametrize("surface", [Sphere(radius=0.5, tiling=4.0),
                                     Torus(tube=0.25, tiling=8.0, tube_tiling=4.0)])
def test_offset_shell_sits_offset_times_the_local_scale_out(surface):
    origin, directions = rays_at(surface, count=200, seed=4)
    base = surface.intersect(origin, directions)
    shell = surface.intersect(origin, directions, offset=0.08)
    foot = surface.project(shell.position[shell.hit])
    np.testing.assert_allclose(foot.height, 0.08 * foot.scale, atol=1e-10)
    # the shell covers the base, and more
    assert np.all(shell.hit[base.hit])
    assert shell.hit.sum() >= base.hit.sum()
    assert np.all(shell.distance[base.hit] < base.distance[base.hit])


def test_bend_values_closed_form():
    curvature = np.array([[-2.0, 0.5, -1.0]])
    view = np.array([[0.6, 0.0, 0.8], [0.0, 0.6, 0.8], [0.6 / np.sqrt(2), 0.6 / np.sqrt(2), 0.8]])
    q = bend_values(np.repeat(curvature, 3, axis=0), view, np.array([0.5, 0.5, 0.5]))
    second = np.array([-2.0 * 0.36, -1.0 * 0.36, (-2.0 + 2 * 0.5 - 1.0) * 0.18])
    np.testing.assert_allclose(q, -0.5 * second * 0.5)


def test_make_scene_builds_every_surface_and_rejects_others():
    for name in ("sphere", "torus"):
        rays = generate_rays(make_scene(50, 30, width=32, height=24, surface=name))
        assert rays.count > 100
        assert rays.view[:, 2].min() > 0
    with pytest.raises(ValueError, match="unknown surface"):
        make_scene(surface="cube")
    with pytest.raises(ValueError):
        Sphere(cap=95.0)
    with pytest.raises(ValueError):
        Torus(tube=-1.0)
    with pytest.raises(ValueError, match="non-negative"):
        generate_rays(make_scene(surface="sphere", width=8, height=8), offset=-1.0)
