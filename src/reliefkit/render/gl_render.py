"""The ``gl`` backend's scene renderer: the scene's rays, traced, shaded and depth-written in GLSL.

The rays are :func:`reliefkit.scene.generate_rays`'s, computed once on the CPU and uploaded as
float textures, so both backends trace exactly the same rays; one full-screen pass then runs the
method's shader, the self-shadowing march and the paper's Blinn shading per pixel, writes
``gl_FragDepth`` from the found t, and returns the image and the AOVs through float render
targets. The found uv and the view depth are then recomputed from the GPU's t in float64, as the
CPU backend computes them. A method run with ``silhouettes`` gets the rays of the top of the
relief volume with their bend (:func:`reliefkit.render.cpu.silhouette_rays`), as on the CPU.

References
----------
The paper (``docs/paper.md``): the Blinn shading and formulas (1)–(5). Tatarchuk, N.
(2006). Dynamic parallax occlusion mapping with approximate soft shadows. I3D 2006 (the soft
shadows and the fade to normal mapping with the mip level).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import methods as registry
from ..materials.field import HeightField
from ..materials.material import Material
from ..scene import Scene, generate_rays
from ..shading import SHADOW_MODES
from . import gl_context
from .cpu import as_material, check_scale, silhouette_rays, with_curved_error
from .gl_textures import method_textures
from .result import RenderResult

_SHADOW_CODES = {"none": 0, "hard": 1, "soft": 2}
#: lights the pass shades at most (a #define of the shader)
MAX_LIGHTS = 8
#: clip planes of the perspective depth written to gl_FragDepth (world units)
NEAR, FAR = 0.01, 100.0


@dataclass
class Frame:
    """The raw outputs of one scene pass, rows top-down, plus the rays it traced."""

    colour: np.ndarray  # (H, W, 4): rgb, shown
    hit: np.ndarray  # (H, W, 4): t, fetches, iterations, converged
    extra: np.ndarray  # (H, W, 4): view depth, shadow fetches, valid, covered
    depth_buffer: np.ndarray  # (H, W): what gl_FragDepth wrote
    rays: Any
    seconds: float  # GPU pass, uploads and read-back included
    uv_mesh: np.ndarray | None = None  # the anchor uv each ray was traced from


def _pixel_inputs(rays, shape: tuple[int, int], uv_mesh: np.ndarray,
                  bend: np.ndarray | None) -> dict[str, np.ndarray]:
    """Per-pixel float arrays (rows bottom-up, as GL stores them) of the scene's rays."""
    height, width = shape
    n_lights = rays.light.shape[1]
    uv = np.zeros((height * width, 4), dtype=np.float32)
    uv[rays.pixel, :2] = uv_mesh
    uv[rays.pixel, 2] = 1.0
    if bend is not None:
        uv[rays.pixel, 3] = bend
    view = np.zeros((height * width, 4), dtype=np.float32)
    view[:, 2] = 1.0
    view[rays.pixel, :3] = rays.view
    depth = np.zeros((height * width, 4), dtype=np.float32)
    depth[rays.pixel, 0] = rays.distance
    depth[rays.pixel, 1] = rays.axial
    depth[rays.pixel, 2] = rays.scale
    light = np.zeros((max(n_lights, 1), height * width, 4), dtype=np.float32)
    radiance = np.zeros_like(light)
    for i in range(n_lights):
        light[i, rays.pixel, :3] = rays.light[:, i]
        radiance[i, rays.pixel, :3] = rays.radiance[:, i]

    def gl_rows(array: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(array.reshape(height, width, -1)[::-1])

    return {
        "rk_px_uv": gl_rows(uv),
        "rk_px_view": gl_rows(view),
        "rk_px_depth": gl_rows(depth),
        # light i of a pixel sits i image heights above it
        "rk_px_light": np.concatenate([gl_rows(layer) for layer in light], axis=0),
        "rk_px_radiance": np.concatenate([gl_rows(layer) for layer in radiance], axis=0),
    }


def pass_defines(mipmaps: bool, fade_lod: tuple[float, float] | None,
                 silhouettes: bool = False, wrap: bool | None = None) -> dict[str, Any]:
    """The ``#define``s of the scene pass's program (``wrap``: the field's addressing, built in).

    A program built for a field's addressing (``RK_WRAP``) folds the tests of the other one
    away: the frame costs less, and a field of the other addressing gets its own program.
    """
    defines: dict[str, Any] = {"RK_MAX_LIGHTS": MAX_LIGHTS}
    if wrap is not None:
        defines["RK_WRAP"] = int(bool(wrap))
    if not mipmaps:
        defines["RK_LOD0"] = True
    if fade_lod is not None:
        defines["RK_FADE"] = True
    if silhouettes:  # the bent ray's code is compiled only where it is used
        defines["RK_SILHOUETTES"] = True
    return defines


class ScenePass:
    """The scene pass set up for one frame: textures uploaded, program bound, targets made.

    ``draw()`` runs the pass (again and again, for timing); ``read()`` returns the
    :class:`Frame`; ``release()`` (or leaving a ``with`` block) frees the GL objects.
    ``trace_glue`` replaces the method's call in the shader (the benchmark's fetch-only
    baseline uses it). With a method's ``silhouettes`` on, the pass traces the rays of the top of
    the relief volume (``rays`` given are used as they are).
    """

    def __init__(self, scene: Scene, material: Material, method: str,
                 resolved: dict[str, Any], *, scale: float, reference: str,
                 shadows: str = "none", shadow_steps: int = 32, shadow_bias: float = 1e-3,
                 penumbra: float = 0.25, mipmaps: bool = False,
                 fade_lod: tuple[float, float] | None = None, height_format: str = "r32f",
                 rays=None, shader: str | None = None, trace_glue: str | None = None,
                 extra_textures: dict[str, np.ndarray] | None = None) -> None:
        self.ctx = ctx = gl_context.context()
        self.start = time.perf_counter()
        silhouettes = bool(resolved.get("silhouettes", False))
        bend = None
        if rays is None and silhouettes:
            rays, uv_mesh, bend, _ = silhouette_rays(scene, scale, reference)
        else:
            rays = generate_rays(scene) if rays is None else rays
            uv_mesh = rays.uv
        self.rays = rays
        self.uv_mesh = uv_mesh
        self.point_factor = 1.0 if silhouettes else registry.REFERENCE_PLANES[reference]
        if rays.light.shape[1] > MAX_LIGHTS:
            raise ValueError(f"the gl backend shades at most {MAX_LIGHTS} lights, "
                             f"got {rays.light.shape[1]}")
        self.shape = height, width = rays.shape
        field = material.height
        spec = registry.get(method)
        prog = gl_context.program("passes/render.frag", shader or method,
                                  pass_defines(mipmaps, fade_lod, silhouettes, field.wrap),
                                  glue=trace_glue)
        textures, _ = method_textures(spec, field, resolved, height_format)
        geometric = spec.shading_normal == "geometric"
        normals = np.zeros((1, 1, 3), np.float32) if geometric else material.normal_map(scale)
        textures["rk_normal_map"] = gl_context.rgb_texture(normals, field.wrap, mipmaps=mipmaps)
        textures["rk_albedo_map"] = gl_context.rgb_texture(material.albedo, field.wrap,
                                                           mipmaps=mipmaps)
        inputs = _pixel_inputs(rays, (height, width), uv_mesh, bend)
        for name, array in {**inputs, **(extra_textures or {})}.items():
            textures[name] = gl_context.float_texture(array)
        model = scene.shading
        bounds = rays.uv_bounds
        uniforms = {
            "u_lights": int(rays.light.shape[1]), "u_image_height": height, "u_scale": scale,
            "u_ref_factor": registry.REFERENCE_PLANES[reference], "u_wrap": int(field.wrap),
            "u_geometric_normal": int(geometric), "u_bounded": int(bounds is not None),
            "u_uv_bounds": (0.0, 0.0, 0.0, 0.0) if bounds is None else (*bounds[0], *bounds[1]),
            "u_background": tuple(float(c) for c in scene.background),
            "u_point_factor": self.point_factor, "u_near": NEAR, "u_far": FAR,
            "u_height_size": (float(field.shape[1]), float(field.shape[0])),
            "u_fade_lod": (0.0, 1.0) if fade_lod is None else tuple(map(float, fade_lod)),
            "u_ambient": tuple(model.ambient), "u_ka": model.ka, "u_kd": model.kd,
            "u_ks": model.ks, "u_shininess": model.shininess,
            "u_shadow_mode": _SHADOW_CODES[shadows], "u_shadow_steps": int(shadow_steps),
            "u_shadow_bias": float(shadow_bias), "u_penumbra": float(penumbra),
        }
        from .gl import method_uniforms

        uniforms.update(method_uniforms(method, resolved, field))
        self.background = scene.background
        self.colour_t = ctx.texture((width, height), 4, dtype="f4")
        self.hit_t = ctx.texture((width, height), 4, dtype="f4")
        self.extra_t = ctx.texture((width, height), 4, dtype="f4")
        self.depth_t = ctx.depth_texture((width, height))
        self.fbo = ctx.framebuffer(color_attachments=[self.colour_t, self.hit_t, self.extra_t],
                                   depth_attachment=self.depth_t)
        self.vao = ctx.vertex_array(prog, [])
        self.textures = textures
        for unit, (name, texture) in enumerate(textures.items()):
            texture.use(unit)
            uniforms[name] = unit
        gl_context.set_uniforms(prog, uniforms)

    def draw(self) -> None:
        """Run the pass once into the offscreen targets."""
        ctx = self.ctx
        height, width = self.shape
        for unit, texture in enumerate(self.textures.values()):
            texture.use(unit)
        ctx.enable(ctx.DEPTH_TEST)
        self.fbo.use()
        self.fbo.viewport = (0, 0, width, height)
        self.fbo.clear(*self.background, 0.0, depth=1.0)
        self.vao.render(mode=ctx.TRIANGLES, vertices=3)
        ctx.disable(ctx.DEPTH_TEST)

    def read(self) -> Frame:
        """The outputs of the last draw, rows top-down."""
        height, width = self.shape

        def read(attachment: int) -> np.ndarray:
            data = np.frombuffer(self.fbo.read(components=4, dtype="f4", attachment=attachment),
                                 dtype=np.float32)
            return data.reshape(height, width, 4)[::-1].copy()

        colour, hit, extra = read(0), read(1), read(2)
        depth_buffer = np.frombuffer(self.depth_t.read(), dtype=np.float32).reshape(
            height, width)[::-1].copy()
        return Frame(colour=colour, hit=hit, extra=extra, depth_buffer=depth_buffer,
                     rays=self.rays, seconds=time.perf_counter() - self.start,
                     uv_mesh=self.uv_mesh)

    def release(self) -> None:
        for resource in (self.vao, self.fbo, self.colour_t, self.hit_t, self.extra_t,
                         self.depth_t, *self.textures.values()):
            resource.release()

    def __enter__(self) -> ScenePass:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def run_pass(scene: Scene, material: Material, method: str, resolved: dict[str, Any],
             **options: Any) -> Frame:
    """Render one frame of ``scene`` with the scene pass (see :class:`ScenePass`)."""
    with ScenePass(scene, material, method, resolved, **options) as scene_pass:
        scene_pass.draw()
        return scene_pass.read()


def render_gl(
    scene: Scene,
    material: Material | HeightField,
    method: str,
    *,
    reference: str = "bottom",
    scale: float | None = None,
    shadows: str | None = None,
    shadow_steps: int = 32,
    penumbra: float = 0.25,
    with_error: bool = False,
    mipmaps: bool = False,
    fade_lod: tuple[float, float] | None = None,
    height_format: str = "r32f",
    **params: Any,
) -> RenderResult:
    """Render ``scene`` with ``material`` displaced by ``method`` on the GPU.

    The parameters are those of :func:`reliefkit.render.render`, and:

    Parameters
    ----------
    mipmaps : bool
        Sample every texture mip-mapped with the pixel's footprint (``textureGrad``); the
        default, mip 0, is what the CPU reference computes.
    fade_lod : (float, float), optional
        Fade from the method to normal mapping between these mip levels of the height map
        (Tatarchuk 2006); None keeps the method everywhere.
    height_format : {"r32f", "r16", "r8"}
        The height texture's format.

    Raises
    ------
    GLUnavailableError
        When no OpenGL 3.3 context can be made.
    """
    start = time.perf_counter()
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be a reliefkit.scene.Scene, got {type(scene).__name__}")
    material = as_material(material)
    spec = registry.get(method)
    resolved = spec.resolve(params, curved=scene.surface.curved)  # as render_cpu
    s = material.default_scale if scale is None else check_scale(scale)
    mode = "none" if shadows is None else shadows
    if mode not in SHADOW_MODES:
        raise ValueError(f"shadows must be one of {SHADOW_MODES}, got {shadows!r}")
    if reference not in registry.REFERENCE_PLANES:
        raise ValueError(f"reference must be one of {tuple(registry.REFERENCE_PLANES)}, "
                         f"got {reference!r}")
    if isinstance(shadow_steps, bool) or int(shadow_steps) != shadow_steps or not (
            1 <= int(shadow_steps) <= 4096):
        raise ValueError(f"shadow steps must be a whole number in [1, 4096], got {shadow_steps!r}")
    if not np.isfinite(penumbra) or penumbra <= 0.0:
        raise ValueError(f"penumbra must be positive, got {penumbra!r}")
    # the method's precomputed data and the program's compilation, timed apart from the pass
    report = registry.prepare(method, material.height, **resolved)
    tic = time.perf_counter()
    gl_context.program("passes/render.frag", method,
                       pass_defines(mipmaps, fade_lod, bool(resolved.get("silhouettes", False)),
                                    material.height.wrap))
    compile_seconds = time.perf_counter() - tic
    frame = run_pass(scene, material, method, resolved, scale=s, reference=reference,
                     shadows=mode, shadow_steps=int(shadow_steps), penumbra=float(penumbra),
                     mipmaps=mipmaps, fade_lod=fade_lod, height_format=height_format)
    rays = frame.rays
    flat = frame.hit.reshape(-1, 4)[rays.pixel].astype(np.float64)
    extra = frame.extra.reshape(-1, 4)[rays.pixel]
    t = flat[:, 0]
    t_max = s / rays.view[:, 2]
    t_ref = registry.REFERENCE_PLANES[reference] * t_max
    uv_mesh = frame.uv_mesh
    p0 = uv_mesh - t_ref[:, None] * rays.view[:, :2]
    uv = p0 + t[:, None] * rays.view[:, :2]
    valid = extra[:, 2] > 0.5
    seconds = {"precompute": report.seconds if report is not None else 0.0,
               "compile": compile_seconds, "trace": frame.seconds, "gpu": frame.seconds}
    error = None
    curved_truth = with_error and scene.surface.curved
    if with_error and not curved_truth:
        tic = time.perf_counter()
        truth = registry.trace("exact", material.height, uv_mesh, rays.view, scale=s,
                               reference=reference).uv
        error = rays.scatter(material.height.distance_texels(uv, truth), np.nan)
        seconds["exact"] = time.perf_counter() - tic
    t_point = (1.0 if resolved.get("silhouettes", False) else
               registry.REFERENCE_PLANES[reference]) * t_max
    depth = np.where(valid, rays.depth(t, t_point), np.inf)
    image = np.ascontiguousarray(frame.colour[..., :3])
    seconds["total"] = time.perf_counter() - start
    result = RenderResult(
        image=image,
        mask=rays.scatter(valid, False),
        covered=rays.mask.copy(),
        uv=rays.scatter(uv, np.nan),
        t=rays.scatter(t, np.nan),
        depth=rays.scatter(depth, np.inf),
        fetches=rays.scatter(np.rint(flat[:, 1]).astype(np.int32), 0),
        iterations=rays.scatter(np.rint(flat[:, 2]).astype(np.int32), 0),
        converged=rays.scatter(flat[:, 3] > 0.5, False),
        valid=rays.scatter(valid, False),
        shadow_fetches=rays.scatter(np.rint(extra[:, 1]).astype(np.int32), 0),
        error=error,
        method=method,
        material=material.name,
        backend="gl",
        reference=reference,
        scale=s,
        params=resolved,
        seconds=seconds,
    )
    if curved_truth:
        result = with_curved_error(result, scene, material.height, scale=s, reference=reference)
    return result
