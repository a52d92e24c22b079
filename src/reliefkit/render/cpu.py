"""The CPU renderer: the reference backend (NumPy and numba, float64, deterministic).

Stages: the scene's rays (:func:`reliefkit.scene.generate_rays`), the method's trace
(:func:`reliefkit.trace`) with the chosen reference plane, the cut of hits that leave a bordered
surface, optional self-shadowing toward each light, and the paper's Blinn shading with the albedo
and the normal read at the found uv. Every per-pixel loop runs on disjoint pixels, so the same
inputs give bit-identical images on any number of threads.

A method run with ``silhouettes=True`` (``reliefkit.methods._silhouette``) is handed the rays of
the top of the relief volume — the surface moved out by ``(1 − k)·s`` (:func:`silhouette_rays`),
the mesh itself with the ``top`` plane — with each ray's bend; a ray that leaves the volume
without a hit shows the background and has no depth. A method whose silhouettes are on by default
on curved surfaces (``Method.curved_silhouettes``: ``iterative_robust``) has them on where the
scene's surface is curved, unless its parameters say otherwise. On a curved surface
``with_error`` measures against the curved ground truth (:mod:`reliefkit.evaluate.curved`), not
the tangent-space one.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .. import methods as registry
from ..materials.field import HeightField
from ..materials.material import Material
from ..scene import Scene, generate_rays
from ..shading import SHADOW_MODES, shade, shadow_visibility
from .result import RenderResult

#: the albedo of a bare height field rendered without a material
PLAIN_ALBEDO = 0.7


def as_material(material: Material | HeightField) -> Material:
    """A :class:`Material`; a bare HeightField gets a uniform grey albedo and baked normals."""
    if isinstance(material, Material):
        return material
    if isinstance(material, HeightField):
        return Material(name=material.name or "height field", height=material,
                        albedo=np.full((1, 1, 3), PLAIN_ALBEDO, dtype=np.float32))
    raise ValueError(
        f"material must be a reliefkit Material or HeightField, got {type(material).__name__}"
    )


def check_scale(scale: Any) -> float:
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise ValueError(f"scale must be a positive number, got {scale!r}") from None
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"scale must be a positive number, got {scale!r}")
    return value


def warm_up(method: str, field: HeightField, uv: np.ndarray, view: np.ndarray, *, scale: float,
            reference: str, params: dict[str, Any],
            bend: np.ndarray | None = None) -> dict[str, float]:
    """Build the method's precomputed data and compile (or load) its kernel, apart from the
    trace they would otherwise be timed in.

    Returns ``precompute``: the seconds the data took to build (or to load from the disk cache)
    when it was made, 0 for a method without; and ``compile``: the seconds a one-ray trace took
    now (the kernel's compilation or cache load on the first call in a process, else next to
    nothing).

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> field = rk.HeightField(np.full((8, 8), 0.5))
    >>> uv, view = np.full((4, 2), 0.5), np.tile([0.0, 0.0, 1.0], (4, 1))
    >>> sorted(warm_up("pom", field, uv, view, scale=0.1, reference="bottom",
    ...                params=rk.get("pom").defaults()))
    ['compile', 'precompute']
    """
    report = registry.prepare(method, field, **params)
    tic = time.perf_counter()
    if uv.shape[0]:
        # a few rays give the real trace's argument types: the kernels' inputs pass read-only
        # and contiguous whatever their number (reliefkit._numba.frozen)
        registry.trace(method, field, uv[:2], view[:2], scale=scale, reference=reference,
                       bend=None if bend is None else bend[:2], **params)
    return {"precompute": report.seconds if report is not None else 0.0,
            "compile": time.perf_counter() - tic}


def silhouette_rays(scene: Scene, scale: float, reference: str):
    """The pixel rays a method with ``silhouettes`` traces, with the uv and bend it is given.

    Returns ``(rays, uv_mesh, bend, t_point)``: the rays of the top of the relief volume, the
    anchor's uv on each (``uv − (1 − k)·t_max·V_uv``), the per-ray bend, and the ray parameter
    of the point the rays met (``t_max``), for depth.
    """
    k = registry.REFERENCE_PLANES[reference]
    rays = generate_rays(scene, offset=(1.0 - k) * scale)
    t_max = scale / rays.view[:, 2]
    uv_mesh = rays.uv - ((1.0 - k) * t_max)[:, None] * rays.view[:, :2]
    return rays, uv_mesh, rays.bend(), t_max


def render_cpu(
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
    **params: Any,
) -> RenderResult:
    """Render ``scene`` with ``material`` displaced by ``method`` on the CPU.

    See :func:`reliefkit.render.render` for the parameters.
    """
    start = time.perf_counter()
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be a reliefkit.scene.Scene, got {type(scene).__name__}")
    material = as_material(material)
    spec = registry.get(method)
    # a method whose silhouettes are on by default on curved surfaces (iterative_robust) gets
    # them there unless ``params`` sets them
    resolved = spec.resolve(params, curved=scene.surface.curved)
    s = material.default_scale if scale is None else check_scale(scale)
    mode = "none" if shadows is None else shadows
    if mode not in SHADOW_MODES:
        raise ValueError(f"shadows must be one of {SHADOW_MODES}, got {shadows!r}")
    field = material.height
    if reference not in registry.REFERENCE_PLANES:
        raise ValueError(f"reference must be one of {tuple(registry.REFERENCE_PLANES)}, "
                         f"got {reference!r}")
    if resolved.get("silhouettes", False):
        rays, uv_mesh, bend, t_point = silhouette_rays(scene, s, reference)
    else:
        rays = generate_rays(scene)
        uv_mesh, bend = rays.uv, None
        t_point = registry.REFERENCE_PLANES[reference] * s / rays.view[:, 2]
    seconds: dict[str, float] = {"rays": time.perf_counter() - start}

    seconds.update(warm_up(method, field, uv_mesh, rays.view, scale=s, reference=reference,
                           params=resolved, bend=bend))
    tic = time.perf_counter()
    hits = registry.trace(method, field, uv_mesh, rays.view, scale=s, reference=reference,
                          bend=bend, **resolved)
    seconds["trace"] = time.perf_counter() - tic
    hits.valid = hits.valid & rays.inside(hits.uv)

    tic = time.perf_counter()
    visibility, shadow_fetches = shadow_visibility(field, hits.uv, rays.light, scale=s,
                                                   mode=mode, steps=shadow_steps,
                                                   penumbra=penumbra)
    normals = None if spec.shading_normal == "geometric" else material.normal_map(s)
    colour = shade(hits.uv, rays.view, rays.light, rays.radiance, albedo=material.albedo,
                   normals=normals, wrap=field.wrap, visibility=visibility, model=scene.shading)
    seconds["shade"] = time.perf_counter() - tic

    error = None
    curved_truth = with_error and scene.surface.curved
    if with_error and not curved_truth:
        tic = time.perf_counter()
        if method == "exact":
            truth_uv = hits.uv
        else:
            truth_uv = registry.trace("exact", field, uv_mesh, rays.view, scale=s,
                                      reference=reference).uv
        error = rays.scatter(field.distance_texels(hits.uv, truth_uv), np.nan)
        seconds["exact"] = time.perf_counter() - tic

    shown = hits.valid
    background = np.asarray(scene.background, dtype=np.float32)
    colour = np.where(shown[:, None], colour.astype(np.float32), background)
    depth = np.where(shown, rays.depth(hits.t, t_point), np.inf)
    height, width = rays.shape
    image = np.broadcast_to(background, (height, width, 3)).copy()
    image.reshape(-1, 3)[rays.pixel] = colour
    seconds["total"] = time.perf_counter() - start
    result = RenderResult(
        image=image,
        mask=rays.scatter(shown, False),
        covered=rays.mask.copy(),
        uv=rays.scatter(hits.uv, np.nan),
        t=rays.scatter(hits.t, np.nan),
        depth=rays.scatter(depth, np.inf),
        fetches=rays.scatter(hits.fetches.astype(np.int32), 0),
        iterations=rays.scatter(hits.iterations.astype(np.int32), 0),
        converged=rays.scatter(hits.converged, False),
        valid=rays.scatter(hits.valid, False),
        shadow_fetches=rays.scatter(shadow_fetches.astype(np.int32), 0),
        error=error,
        method=method,
        material=material.name,
        backend="cpu",
        reference=reference,
        scale=s,
        params=resolved,
        seconds=seconds,
    )
    if curved_truth:
        result = with_curved_error(result, scene, field, scale=s, reference=reference)
    return result


def with_curved_error(result: RenderResult, scene: Scene, field: HeightField, *, scale: float,
                      reference: str) -> RenderResult:
    """``result`` with its error against the curved ground truth (NaN where either misses)."""
    from ..evaluate.curved import curved_errors, trace_curved

    tic = time.perf_counter()
    truth = trace_curved(scene, field, scale=scale, reference=reference)
    result.error = curved_errors(result, truth, field)["error"]
    result.seconds["exact"] = time.perf_counter() - tic
    return result
