import numba
import numpy as np
import pytest

from reliefkit import materials
from reliefkit import methods as registry
from reliefkit.materials import HeightField, Material
from reliefkit.render import BACKENDS, render
from reliefkit.scene import DirectionalLight, Plane, Scene, generate_rays, make_scene
from reliefkit.scene.camera import Camera
from reliefkit.shading import BlinnPhong

LIGHTS = (DirectionalLight.from_angles(40, 120), DirectionalLight.from_angles(65, -30,
                                                                              intensity=0.3))


@pytest.fixture(scope="module")
def bricks():
    return materials.builtin("bricks", size=64)


def test_render_is_deterministic(bricks):
    scene = make_scene(70, 30, width=48, height=32)
    a = render(scene, bricks, "iterative", shadows="soft", with_error=True)
    b = render(scene, bricks, "iterative", shadows="soft", with_error=True)
    for name in ("image", "uv", "depth", "fetches", "iterations", "shadow_fetches", "error"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name


def test_render_does_not_depend_on_the_thread_count(bricks):
    scene = make_scene(75, 30, width=32, height=24)
    many = render(scene, bricks, "iterative", shadows="soft")
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = render(scene, bricks, "iterative", shadows="soft")
    finally:
        numba.set_num_threads(threads)
    assert np.array_equal(many.image, one.image)
    assert np.array_equal(many.uv, one.uv, equal_nan=True)


def test_aovs_have_image_shape_and_background_outside(bricks):
    scene = make_scene(80, 0, width=40, height=30)
    result = render(scene, bricks, "parallax")
    assert result.image.shape == (30, 40, 3) and result.image.dtype == np.float32
    assert (~result.covered).any() and result.covered.any()  # the far edge of the plane shows
    outside = ~result.mask
    np.testing.assert_array_equal(result.image[outside],
                                  np.broadcast_to(np.float32(scene.background), (outside.sum(), 3)))
    assert np.isinf(result.depth[outside]).all() and np.isnan(result.uv[~result.covered]).all()
    assert (result.fetches[result.covered] == 1).all() and (result.fetches[outside] == 0).all()


def test_constant_height_renders_identically_under_every_method_exact_for_it():
    """On h = const the visible root is t = s·h/V_h; these methods find it exactly."""
    field = HeightField(np.full((16, 16), 0.6, dtype=np.float32))
    albedo = np.random.default_rng(3).random((16, 16, 3)).astype(np.float32)
    material = Material("constant", field, albedo, default_scale=0.08)
    scene = Scene(Camera.orbit(70, 25, 1.6, width=48, height=36), surface=Plane(), lights=LIGHTS)
    reference = render(scene, material, "parallax", with_error=True)
    assert np.nanmax(reference.error) < 1e-3
    for method in ("exact", "pom", "secant"):
        other = render(scene, material, method)
        np.testing.assert_allclose(other.uv, reference.uv, atol=1e-7, err_msg=method)
        np.testing.assert_allclose(other.image, reference.image, atol=2e-5, err_msg=method)


@pytest.mark.parametrize(("reference", "lift"), [("top", 1.0), ("middle", 0.5)])
def test_reference_plane_top_equals_bottom_on_the_surface_moved_up_by_s(bricks, reference, lift):
    """The same physical relief: polygon at the top, or at the bottom s lower (DESIGN §2)."""
    s = 0.06
    plane = Plane(size=8.0, tiling=8.0)
    camera = Camera.orbit(65, 40, 1.5, width=48, height=36)
    bottom = render(Scene(camera, surface=plane, lights=LIGHTS), bricks, "exact", scale=s,
                    reference="bottom")
    top = render(Scene(camera, surface=plane.moved(lift * s * plane.world_per_uv),
                       lights=LIGHTS), bricks, "exact", scale=s, reference=reference)
    both = bottom.covered & top.covered
    assert both.mean() > 0.95
    np.testing.assert_allclose(top.uv[both], bottom.uv[both], atol=2e-4)  # ≤ 1/80 texel
    np.testing.assert_allclose(top.depth[both], bottom.depth[both], rtol=1e-5)
    close = np.abs(top.image[both] - bottom.image[both]).max(axis=-1) < 1e-3
    assert close.mean() > 0.995


def test_flat_depth_is_the_polygon_and_displacement_brings_points_nearer(bricks):
    scene = make_scene(60, 30, width=32, height=24)
    rays = generate_rays(scene)
    forward, _, _ = scene.camera.basis()
    polygon = ((rays.position - np.asarray(scene.camera.position)) @ forward)
    flat = render(scene, bricks, "flat")
    np.testing.assert_allclose(flat.depth.reshape(-1)[rays.pixel], polygon)
    raised = render(scene, bricks, "exact")  # bumps rise above the bottom plane, toward the eye
    assert np.all(raised.depth[raised.mask] <= flat.depth[raised.mask] + 1e-12)
    assert (raised.depth[raised.mask] < flat.depth[raised.mask]).mean() > 0.9


def test_bordered_plane_cuts_hits_that_leave_it(bricks):
    scene = make_scene(78, 0, width=48, height=36, borders=True, tiling=1.0, distance=3.5)
    cut = render(scene, bricks, "exact", scale=0.1)
    tiled = render(make_scene(78, 0, width=48, height=36, tiling=1.0, distance=3.5), bricks,
                   "exact", scale=0.1)
    assert tiled.valid[tiled.covered].all()
    gone = cut.covered & ~cut.valid
    assert gone.any()
    uv = cut.uv[gone]
    assert np.all((uv < 0) | (uv > 1.0), axis=-1).any() or np.any((uv < 0) | (uv > 1))
    np.testing.assert_array_equal(cut.image[gone][:, 0], np.float32(scene.background[0]))
    assert np.isinf(cut.depth[gone]).all()


def test_error_aov_is_zero_for_exact_and_the_summary_reads_it(bricks):
    scene = make_scene(75, 30, width=32, height=24)
    exact = render(scene, bricks, "exact", with_error=True)
    assert np.nanmax(exact.error) == 0.0
    iterative = render(scene, bricks, "iterative", with_error=True)
    stats = iterative.summary()
    assert stats["mean_error"] == pytest.approx(np.nanmean(iterative.error))
    assert stats["share_over_1"] > 0.05  # the paper's iteration lands on hidden roots at 75°
    assert stats["mean_fetches"] == pytest.approx(iterative.fetches[iterative.covered].mean())


def test_shadows_darken_and_count_apart(bricks):
    scene = make_scene(50, 30, width=32, height=24)
    lit = render(scene, bricks, "exact")
    hard = render(scene, bricks, "exact", shadows="hard")
    soft = render(scene, bricks, "exact", shadows="soft")
    assert np.array_equal(lit.fetches, hard.fetches)
    assert lit.shadow_fetches.max() == 0 and hard.shadow_fetches[hard.covered].min() >= 1
    assert np.all(hard.image <= lit.image + 1e-6) and (hard.image < lit.image - 1e-3).any()
    assert np.all(soft.image >= hard.image - 1e-6)


def test_cylinder_renders_and_flat_uses_the_geometric_normal(bricks):
    scene = make_scene(30, 0, width=40, height=30, surface="cylinder")
    result = render(scene, bricks, "exact")
    assert 0.2 < result.covered.mean() < 0.95
    flat, normal = render(scene, bricks, "flat"), render(scene, bricks, "normal")
    assert np.array_equal(flat.uv, normal.uv, equal_nan=True)
    assert not np.array_equal(flat.image, normal.image)


def test_a_bare_height_field_is_shaded_grey():
    field = HeightField(np.random.default_rng(0).random((16, 16)))
    scene = make_scene(40, 0, width=16, height=12, lights=LIGHTS,
                       shading=BlinnPhong(ambient=(0.1, 0.1, 0.1)))
    result = render(scene, field, "relief", scale=0.05)
    shown = result.image[result.mask]
    np.testing.assert_array_equal(shown[:, 0], shown[:, 1])
    np.testing.assert_array_equal(shown[:, 0], shown[:, 2])
    assert shown.std() > 0.01  # shaded by the baked normals, not uniform


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(method="nope"), "unknown method"),
    (dict(backend="vulkan"), "unknown backend"),
    (dict(scale=0.0), "scale"),
    (dict(scale=float("nan")), "scale"),
    (dict(shadows="dark"), "shadows"),
    (dict(reference="side"), "reference"),
    (dict(max_iterations=0), "max_iterations"),
    (dict(layers=8), "no parameter"),
])
def test_bad_arguments_are_value_errors(bricks, kwargs, match):
    args = dict(method="iterative") | kwargs
    with pytest.raises(ValueError, match=match):
        render(make_scene(45, 0, width=8, height=8), bricks, **args)


def test_backends_are_named_lazily():
    assert BACKENDS["cpu"] == "reliefkit.render.cpu:render_cpu"
    assert set(registry.names()) >= {"exact", "iterative", "pom", "secant", "iterative_robust"}


def test_supersampling_filters_the_image_and_keeps_the_centre_rays(bricks):
    scene = make_scene(78, 30, width=32, height=24)
    one = render(scene, bricks, "exact", with_error=True)
    three = render(scene, bricks, "exact", with_error=True, samples=3)
    assert three.image.shape == one.image.shape
    for name in ("covered", "mask", "fetches", "iterations"):
        assert np.array_equal(getattr(three, name), getattr(one, name)), name
    np.testing.assert_allclose(three.uv[one.covered], one.uv[one.covered], atol=1e-12)
    assert three.summary()["mean_fetches"] == one.summary()["mean_fetches"]
    # the filtered image is smoother: less pixel-to-pixel variation, same mean brightness
    assert np.abs(np.diff(three.image, axis=1)).mean() < np.abs(np.diff(one.image, axis=1)).mean()
    assert abs(three.image.mean() - one.image.mean()) < 0.02
    for bad in (2, 0, 11, 1.5):
        with pytest.raises(ValueError, match="samples"):
            render(scene, bricks, "exact", samples=bad)


WARM_UP_CHECK = """
import json, sys
import numba.core.registry
import reliefkit as rk
from reliefkit.render.cpu import warm_up
from reliefkit.scene import generate_rays, make_scene

def compiled():
    found = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("reliefkit."):
            for attr, value in vars(module).items():
                if isinstance(value, numba.core.registry.CPUDispatcher):
                    found[f"{name}.{attr}"] = len(value.signatures)
    return found

field = rk.materials.builtin("sine", size=32).height
rays = generate_rays(make_scene(70, 30, width=24, height=18))
out = {}
for method in sys.argv[1:]:
    params = rk.get(method).defaults()
    warm_up(method, field, rays.uv, rays.view, scale=0.05, reference="bottom", params=params)
    before = compiled()
    rk.trace(method, field, rays.uv, rays.view, scale=0.05, reference="bottom", **params)
    out[method] = {k: [before.get(k, 0), n] for k, n in compiled().items()
                   if before.get(k, 0) != n}
print(json.dumps(out))
"""


def test_the_warm_up_compiles_what_the_trace_runs():
    """In a fresh process, the timed trace compiles nothing more: the warm-up's rays give
    numba the same array types (layouts included) as the full trace's."""
    import json
    import subprocess
    import sys

    methods = ["parallax", "iterative", "pom", "cone", "iterative_robust", "exact"]
    done = subprocess.run([sys.executable, "-c", WARM_UP_CHECK, *methods], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.splitlines()[-1]) == {m: {} for m in methods}


def test_precompute_and_compile_are_timed_apart(bricks):
    result = render(make_scene(70, 30, width=24, height=18), bricks, "iterative_robust")
    seconds = result.seconds
    assert {"precompute", "compile", "trace", "shade", "total"} <= set(seconds)
    report = registry.prepare("iterative_robust", bricks.height)
    assert seconds["precompute"] == report.seconds  # the data's own build (or load) time
    assert seconds["total"] >= seconds["compile"] + seconds["trace"] + seconds["shade"]


def test_iterative_robust_has_silhouettes_by_default_on_a_sphere_only():
    from scipy import ndimage

    from reliefkit.evaluate.curved import silhouette_error, trace_curved

    material = materials.builtin("bricks", size=32)
    scene = make_scene(40, 20, width=40, height=40, surface="sphere")
    s = 0.05
    default = render(scene, material, "iterative_robust", scale=s, reference="bottom")
    off = render(scene, material, "iterative_robust", scale=s, reference="bottom",
                 silhouettes=False)
    assert default.params["silhouettes"] and not off.params["silhouettes"]
    truth = trace_curved(scene, material.height, scale=s, reference="bottom").hit
    # off: the rays meet the mesh and all of them hit (the relief above its outline is cut)
    assert np.mean(off.mask[off.covered]) >= 0.99
    # on: the rays meet the top of the relief volume; those near the outline that leave it
    # without a hit are misses, where the relief does not cover the pixel
    missed = default.covered & ~default.mask
    assert missed.sum() >= 10
    assert np.mean(~truth[missed]) >= 0.9
    # off the outline every pixel is shown
    assert default.mask[ndimage.binary_erosion(truth, iterations=2)].all()
    assert silhouette_error(default.mask, truth) < 0.5 * silhouette_error(off.mask, truth)
    plane = render(make_scene(40, 20, width=16, height=12), material, "iterative_robust")
    assert plane.params["silhouettes"] is False and plane.mask[plane.covered].all()
