"""One method's shader as a standalone, commented file: GLSL, HLSL, MSL, WGSL or three.js.

Every target starts from the same GLSL (:mod:`.source`): the method's ``<method>.glsl`` with its
includes resolved, the fetch counter compiled out, and two wrappers, ``rk_<method>_defaults``
and ``rk_<method>_uv``. The GLSL targets write it as it is; HLSL and MSL are that GLSL compiled
to SPIR-V by glslang and translated by SPIRV-Cross (:mod:`.hlsl`, :mod:`.msl`); WGSL is
translated and validated by naga (:mod:`.wgsl`); the three.js target is an ES module that carries
it, fetch counter kept, with a loader for ``reliefkit bake`` output (:mod:`.threejs`). No dialect
is written by hand. Each file opens with a comment block (:mod:`.header`) that spells out every
convention a user must match, the textures and uniforms it reads, the functions it defines and
the defaults.

A target is a name and a writer function in :data:`TARGETS`; :func:`register_target` adds one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from . import glsl, hlsl, msl, threejs, wgsl
from .ascii import to_ascii
from .source import check

__all__ = ["TARGETS", "Target", "export", "register_target", "to_ascii"]


@dataclass(frozen=True)
class Target:
    """An export target.

    Attributes
    ----------
    name : str
        The ``--target`` choice.
    summary : str
        One line for ``--help``: the API or engine it is for.
    write : callable
        ``write(method, *, depth_map=False, params=None) -> str``, the file's text
        (``params``: what ``rk_<method>_defaults`` passes; it is only passed when given).
    suffix : str
        The usual file extension of its output.
    """

    name: str
    summary: str
    write: Callable[..., str]
    suffix: str


#: the export targets by name, in the order ``--help`` lists them
TARGETS: dict[str, Target] = {}


def register_target(target: Target) -> None:
    """Add ``target`` to :data:`TARGETS`; ``ValueError`` if its name is taken."""
    if target.name in TARGETS:
        raise ValueError(f"export target {target.name!r} is already registered")
    TARGETS[target.name] = target


for _target in (
    Target("glsl330", "OpenGL 3.3 core (GLSL 3.30)", glsl.write_glsl330, ".glsl"),
    Target("gles300", "OpenGL ES 3.0 / WebGL 2 (GLSL ES 3.00)", glsl.write_gles300, ".glsl"),
    Target("hlsl", "HLSL shader model 5.0: Direct3D 11/12, Unity, Unreal", hlsl.write, ".hlsl"),
    Target("msl", "Metal Shading Language 2.0: macOS, iOS", msl.write, ".metal"),
    Target("wgsl", "WGSL for WebGPU (validated by naga)", wgsl.write, ".wgsl"),
    Target("threejs", "an ES module for three.js (WebGL 2): the GLSL, a loader for `reliefkit "
           "bake` output and two materials", threejs.write, ".js"),
):
    register_target(_target)


def export(method: str, target: str = "glsl330", *, depth_map: bool = False,
           params: Mapping[str, Any] | None = None) -> str:
    """The standalone source of ``method`` for ``target`` (see :data:`TARGETS`).

    Parameters
    ----------
    method : str
        A registered method with a shader.
    target : str
        A key of :data:`TARGETS`: ``glsl330``, ``gles300``, ``hlsl``, ``msl``, ``wgsl``,
        ``threejs``...
    depth_map : bool
        Read the texture as a depth map (1 = deepest) instead of a height map.
    params : mapping, optional
        Parameter values for ``rk_<method>_defaults`` to pass instead of the registered
        defaults (validated by the registry; the header lists them): ``reliefkit tune``'s.

    Returns
    -------
    str
        ASCII source: the comment block, then the method's structs and functions, with no entry
        point: ``rk_<method>(RkRay, <parameters>)``, ``rk_<method>_defaults(RkRay)`` and
        ``rk_<method>_uv(uv_mesh, V, s, ref_factor, out uv, out t)`` (``threejs``: an ES module
        that holds them in its ``GLSL`` string).

    Raises
    ------
    ValueError
        An unknown method or target, a method without a shader, ``silhouettes=true`` (the
        exported shaders are the flat tangent-space methods), or a compiler that rejects it.
    OSError
        A compiler the target needs is not installed.

    Examples
    --------
    >>> from reliefkit.shaders.export import export
    >>> head = "RkHit rk_iterative(RkRay ray, int max_iterations, "
    >>> head + "float threshold, bool silhouettes)" in export("iterative")
    True
    """
    if target not in TARGETS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}; got {target!r}")
    check(method)
    from ... import methods as registry

    resolved = None if params is None else registry.get(method).resolve(params)
    if resolved is not None and resolved.get("silhouettes"):
        raise ValueError(f"{method}: silhouettes=true needs the bent ray of reliefkit's curved "
                         "renderer (RK_SILHOUETTES), which an export does not write; export "
                         "with silhouettes=false")
    extra = {} if resolved is None else {"params": resolved}
    return to_ascii(TARGETS[target].write(method, depth_map=depth_map, **extra))
