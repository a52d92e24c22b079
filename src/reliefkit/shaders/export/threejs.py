"""The threejs target: one method as an ES module for three.js (WebGL 2), with a bake loader.

The module carries the GLSL every export starts from (:func:`.source.library`, with the fetch
counter kept for the materials' heat map) and the registry's uniforms and ``RK_TRACE`` call
(:func:`reliefkit.shaders.method_glue`). The JavaScript around it (``js/threejs_runtime.js``,
package data) is the same for every method and reads everything it uploads from the bake's
sidecar (``reliefkit bake``), so a method whose textures change needs no change here. The
comment block is the one every export opens with (:mod:`.header`), with three.js's own lines.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from .. import method_glue, read
from . import header
from .source import library, resources

#: the npm packages the module imports, pinned in the repository's package.json
IMPORTS = ("three", "fast-png")


def _three_lines(method: str) -> list[str]:
    """What three.js and WebGL 2 add to the shared conventions, and how the module meets it."""
    return [
        "- In three.js: the tangent comes from the geometry's `tangent` attribute "
        "(BufferGeometry.computeTangents(), MikkTSpace or a glTF's): xyz = dP/du, w = the "
        "handedness, B = cross(N, T)*w = +v; without tangents the method cannot run. V is "
        "computed here from cameraPosition (three's eye-to-surface direction, negated). The "
        "bake's reliefkit-bake.json spells these conventions out too.",
        "- Rows: the loader decodes the baked PNGs itself and flips their rows so that texture "
        "row 0 is v = 0, with flipY = false; three's EXRLoader already returns rows bottom-up. "
        "A mesh's uv (0..1 on three's geometries) is multiplied by uvScale (the textures "
        "REPEAT).",
        "- Sampling: every read is of mip level 0 (RK_LOD0), as reliefkit's reference renders; "
        "maps with explicit mip levels get exactly the baked levels.",
        "- WebGL 2 has no 16-bit unorm textures without EXT_texture_norm16, and browsers decode "
        "PNGs to 8 bits: 16-bit PNGs are decoded with fast-png and uploaded as 32-bit float "
        "textures, which hold every 16-bit code exactly (code/65535). Linear filtering of float "
        "textures needs OES_texture_float_linear (loadBaked checks it when given the renderer). "
        "8-bit maps go up as 8-bit unorm textures, float32 maps (OpenEXR) as float textures.",
        "- No gl_FragDepth is written: the relief does not occlude other geometry per pixel.",
        "- Textures: loadBaked uploads every map the sidecar lists for the method under its "
        "uniform's name (below), and the bake's normal map and albedo as rk_normal_map and "
        "rk_albedo_map (three's normalMap and map in addRelief).",
        f"- Parameters: each is a uniform u_<name> of the materials, set to the bake's values "
        f"(the defaults below unless the bake was given others); rk_{method}_defaults passes "
        "the defaults themselves.",
    ]


def _usage(method: str) -> list[str]:
    return [
        "Use (an import map or a bundler resolves 'three', 'three/addons/' and 'fast-png'):",
        f"    import * as relief from './{method}.js';",
        "    const baked = await relief.loadBaked('baked/', { renderer });  // `reliefkit bake`",
        "    const geometry = new THREE.PlaneGeometry(4, 4); geometry.computeTangents();",
        "    // three's own material, lit by three's lights: map and normalMap at the displaced uv",
        "    const standard = relief.addRelief(new THREE.MeshStandardMaterial(), baked,",
        "                                      { uvScale: [4, 4] });",
        "    // or a ShaderMaterial: output 'lit', 'albedo' (unlit), 'fetches' (heat map) or 'uv'",
        "    const shader = relief.createReliefMaterial(baked, { uvScale: [4, 4], "
        "output: 'albedo' });",
        "    shader.uniforms.u_scale.value = 0.05;  // every parameter is a uniform u_<name>",
        "relief.GLSL holds the functions above and the uniforms u_<name>, for a ShaderMaterial "
        "of your own.",
    ]


def glsl(method: str, params: Mapping[str, Any] | None = None) -> str:
    """The GLSL the module carries: the export library with its fetch counter, and the glue."""
    return library(method, fetch_count=True, params=params) + method_glue(method)


def package_versions() -> dict[str, str]:
    """The pinned versions of :data:`IMPORTS` in the repository's package.json."""
    from importlib import resources as files

    text = files.files("reliefkit.shaders").joinpath("js", "versions.json").read_text("utf-8")
    return json.loads(text)


def write(method: str, *, depth_map: bool = False,
          params: Mapping[str, Any] | None = None) -> str:
    """The ES module of ``method`` for three.js (see the module docstring).

    ``params`` are what ``rk_<method>_defaults`` passes; the materials' uniforms take the bake's
    values.

    ``ValueError`` with ``depth_map``: the module reads a bake, which converts depth maps.

    Examples
    --------
    >>> "export async function loadBaked" in write("pom")
    True
    """
    from ... import methods as registry

    if depth_map:
        raise ValueError("--depth-map does not apply to threejs: the module reads a bake, "
                         "which converts depth maps (reliefkit bake --depth-map)")
    spec = registry.get(method)
    source = library(method, fetch_count=True, params=params)
    found = resources(source)
    versions = package_versions()
    lines = header.block(
        method,
        target_line=(f"Target: three.js {versions['three']} (WebGL 2), an ES module that "
                     f"imports three and fast-png {versions['fast-png']}; generated by "
                     f"`reliefkit export-shader --method {method} --target threejs` from "
                     "reliefkit's own GLSL."),
        depth_map=False, found=found,
        declared={r.name: f"uniform {r.glsl_type} {r.name}, set by reliefUniforms"
                  for r in found},
        signatures=header.api(source, method), usage=_usage(method),
        sampling=_three_lines(method), fetch_count=True, params=params)
    described = [{"name": p.name, "default": p.default, "type": p.type.__name__,
                  "minimum": p.minimum, "maximum": p.maximum, "doc": p.doc} for p in spec.params]
    info = {"name": method, "kind": spec.kind, "summary": spec.summary,
            "reference": spec.reference, "params": described}
    return (header.comment(lines) + "\n"
            + f"export const METHOD = {json.dumps(info, indent=2)};\n\n"
            + f"// the method's GLSL (reliefkit's {method}.glsl, includes resolved)\n"
            + f"export const GLSL = {json.dumps(glsl(method, params))};\n\n"
            + read("js/threejs_runtime.js"))
