"""The comment block at the top of every export: each convention a user must match.

What a method reads is not listed by hand per method: the textures and uniforms come from what its
GLSL declares (:func:`reliefkit.shaders.export.source.resources`), and what each holds, its
format and where it comes from from :data:`RESOURCE_NOTES`, keyed by name, with per-method
entries in :data:`METHOD_RESOURCE_NOTES` where one method's texture differs. When a shader's
layout changes, those two tables are the one place to update.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from .. import glsl_literal
from .source import Resource

#: what a texture or uniform holds, its format and where it comes from, by name
RESOURCE_NOTES: dict[str, str] = {
    "rk_height_map": (
        "the height map, h in [0, 1] in the red channel (1 = highest; with --depth-map the "
        "red channel is depth, 1 = deepest). Format: 8- or 16-bit unorm (R8 or R16: an 8-bit "
        "step is s*W/255 texels of height, so deep reliefs want 16 bits), with a full mip chain; "
        "trilinear filtering; wrap (repeat) addressing to tile, clamp otherwise. Your own "
        "height map, or the one written by `reliefkit bake`."),
    "rk_cone_map": (
        "the relaxed cone map: R = height (always height, as rk_height_map), G = relaxed cone "
        "ratio (horizontal texture units per unit of normalised height, in [0, 1]). Written by "
        "`reliefkit bake` (reliefkit.materials.conemap). Format: RG16 unorm, the ratio rounded "
        "down, never up (a wider cone may step past a crossing), as reliefkit's GL backend "
        "uploads it. Bilinear filtering, the height map's addressing; its mip levels average "
        "cones, which is not conservative: clamp the sampler to level 0 where every crossing "
        "matters."),
    "rk_pyramid": (
        "the min-max pyramid's maxima as a 2-D texture ARRAY, layer L = level L (the max over "
        "the (2^(L+1) - 1)^2 cells around each cell; reliefkit.materials.pyramid). Written by "
        "`reliefkit bake`. Format: FLOAT, R32F (the walk compares the ray with these maxima "
        "exactly; a quantised maximum must be rounded up, never down). Read texel by texel "
        "(no filtering, no mips)."),
    "rk_max_mip": (
        "the maximum mipmap: level 0 texel (i, j) = the max of the bilinear patch of cell "
        "(i, j), level k = the max over 2x2 texels of level k - 1 (reliefkit.materials.maxmip). "
        "Written by `reliefkit bake`. Format: R16 unorm with these EXPLICIT mip levels (not "
        "box-filtered mips: upload each level as given), values rounded up, never down, so a "
        "node is never below the relief under it. Read texel by texel at an explicit level "
        "(no filtering)."),
    "u_relief_floor": (
        "float: the bottom of the relief volume, in normalised height: one 16-bit code below "
        "the lowest height of the map (reliefkit.methods.iterative_robust.relief_floor), so a "
        "ray below it is under the surface everywhere and the method stops descending there. "
        "Written by `reliefkit bake` into the sidecar's uniforms; 0, the value where it is not "
        "set, is always safe (the bottom of the normalised heights), only slower on a map "
        "whose lowest point lies above 0."),
    "u_wrap": (
        "int: 1 if the height map tiles (wrap / repeat addressing), 0 if it clamps; it must "
        "match the samplers' addressing, as the cell solve and the walk index texels by hand "
        "(and a gathered cell takes its corners by the sampler's addressing)."),
}

#: entries that differ for one method: (method, name) -> note
METHOD_RESOURCE_NOTES: dict[tuple[str, str], str] = {
    ("iterative_robust", "rk_cone_map"): (
        "the conservative cone map (no relief inside any cone; each texel keeps its own cone, "
        "narrowed by 5 % for the bilinear surface between texels and no wider than the steepest "
        "rise of that surface from the texel into its own cells; the shader takes the "
        "narrowest of a cell's four, and the own cone of the corner the ray heads for; "
        "reliefkit.materials.conemap), uploaded PACKED: one "
        "R32UI texel per texel, bits 0-15 = the 16-bit height code (always height), bits 16-31 "
        "= the 16-bit code of g = c/(1 + c) of the cone ratio c (horizontal texture units per "
        "unit of normalised height; g = 1: nothing rises anywhere); the shader decodes both "
        "and interpolates them itself. Written by `reliefkit bake` as an RG16 unorm file (R "
        "to the nearest code, G rounded down, never up: a wider cone may step past a crossing); "
        "upload those 32 bits a texel unchanged as R32UI (the bytes of an RG16 texel), as "
        "reliefkit's GL backend and its three.js module do. Each fetch reads one cell's texel "
        "quad: four texelFetch here (one textureGather in reliefkit's own runtime), so it needs "
        "no filtering and no mips (a mip would average cones, which is not conservative); "
        "the height map's addressing."),
}

_READS = {
    "texture": "filtered reads",
    "textureGrad": "filtered reads with the pixel's footprint (mips)",
    "textureLod": "filtered reads at mip 0",
    "texelFetch": "exact texel reads (no filtering)",
    "textureGather": "exact reads of a cell's four texels (textureGather, where RK_GATHER or "
                     "RK_GATHER_PACKED is)",
    "textureSize": "size queries",
}

_CONVENTIONS = """\
Conventions (reliefkit docs/conventions.md):
- Tangent space: z up; T = +u, B = +v (the direction in which the texture coordinate v grows
  on the surface), N = +z, a unit frame (a surface that tiles its texture scales uv, not the
  frame). If your engine's bitangent points toward decreasing v, negate V.y.
- V: the unit tangent-space vector from the surface point TOWARD the eye, V.z > 0 (the negated
  eye-to-surface direction many engines pass).
- {height}
- Texel centres and rows: texel (i, j) (row i, column j of an H x W map) is centred at
  uv = ((j + 0.5)/W, (i + 0.5)/H): row 0 is the first row in texture memory, at v ~ 0. Load
  every map exactly as the albedo is loaded, so that the heights sit under the same uv as the
  colour; reliefkit and `reliefkit bake` treat an image file's top row as the highest v, as
  OpenGL and Unity load images.
- s (scale): the relief depth in texture units (1 = one texture width); the relief surface is
  z = s*h(u, v), so s*W is the depth in texels of a W-texel map.
- ref_factor: where the mesh polygon sits in the relief volume: 0.0 bottom (bumps rise above
  it, the paper's convention), 1.0 top (relief carved below it, as most engines), 0.5 middle.
- The ray: P(t) = p0 + t*V.xy at height t*V.z, t in [0, s/V.z]; the displaced texture
  coordinate is uv = ray.p0 + hit.t*ray.V.xy. It is never wrapped: sample the albedo and normal
  map at it with wrap (repeat) addressing, never frac() it (that breaks mip selection).
- Depth: the found point is (hit.t - ray.t_ref)*V (texture units) from the polygon toward the
  eye; write the fragment depth from it to composite with other geometry.
- {counter}
"""

_COUNTER_OFF = ("RkHit.iterations and .converged are diagnostics; the fetch counter is compiled "
                "out here (RK_NO_FETCH_COUNT), so a method that counts its steps by fetches "
                "reports 0 steps.")
_COUNTER_ON = ("RkHit.iterations and .converged are diagnostics; rk_fetches counts the pixel's "
               "height fetches (one per rk_height() call, DESIGN sec. 2).")
_HEIGHT = "Height map: h in [0, 1], 1 = highest, in the red channel of rk_height_map."
_DEPTH = ("Depth map: the red channel of rk_height_map holds depth in [0, 1], 1 = deepest; it "
          "is read as h = 1 - depth.")


def note(method: str, name: str) -> str:
    """What ``name`` holds for ``method`` (its format and source), or a pointer to the docs."""
    text = METHOD_RESOURCE_NOTES.get((method, name)) or RESOURCE_NOTES.get(name)
    return text or "not described here: see docs/shaders.md and the method's shader file."


def resource_lines(method: str, found: Sequence[Resource],
                   declared: dict[str, str]) -> list[str]:
    """One header entry per resource: how this dialect declares it, how it is read, its note.

    ``declared`` maps a resource's name to its declaration in the dialect (a texture's may name
    its sampler too); a resource the dialect's output does not use is left out.
    """
    lines = []
    for resource in found:
        if resource.name not in declared:
            continue
        reads = (", ".join(_READS.get(r, r) for r in resource.reads) if resource.is_texture
                 else "a uniform value") or "declared, not read"
        lines.append(f"- {resource.name}: {declared[resource.name]} ({reads}); "
                     f"{note(method, resource.name)}")
    return lines or ["- none: the method reads no texture."]


def block(method: str, *, target_line: str, depth_map: bool, found: Sequence[Resource],
          declared: dict[str, str], signatures: Iterable[str], usage: Iterable[str],
          sampling: Iterable[str], fetch_count: bool = False,
          params: Mapping[str, Any] | None = None) -> list[str]:
    """The header's lines (without comment markers), ASCII conversion left to the caller.

    ``fetch_count``: the export keeps the fetch counter (:func:`.source.library`); ``params``:
    the values ``rk_<method>_defaults`` passes where they are not the registered defaults.
    """
    from ... import __version__
    from ... import methods as registry

    spec = registry.get(method)
    values = spec.resolve(params or {})
    changed = any(values[p.name] != p.default for p in spec.params)
    lines = []
    for p in spec.params:
        was = (f" (reliefkit's default {glsl_literal(p.default)})"
               if values[p.name] != p.default else "")
        note = (" (this export is compiled without RK_SILHOUETTES, so the flat method runs "
                "whatever is passed; the curved renderer's bent ray is reliefkit's own)"
                if p.name == "silhouettes" else "")
        lines.append(f"- {p.name} = {glsl_literal(values[p.name])}{was}: {p.doc}{note}")
    title = (f"Parameters (rk_{method}_defaults passes these; given to the export, e.g. tuned "
             "by `reliefkit tune`):" if changed
             else f"Parameters and their defaults (rk_{method}_defaults passes these):")
    return [
        f"reliefkit {__version__}: `{method}` ({spec.kind}), {spec.summary}.",
        f"Reference: {spec.reference}.",
        target_line,
        "",
        *_CONVENTIONS.format(height=_DEPTH if depth_map else _HEIGHT,
                             counter=_COUNTER_ON if fetch_count else _COUNTER_OFF).splitlines(),
        *sampling,
        "",
        "Textures and uniforms it reads:",
        *resource_lines(method, found, declared),
        "",
        "Functions (callable by name):",
        *(f"    {line}" for line in signatures),
        "",
        title,
        *(lines or ["- (none)"]),
        "",
        *usage,
    ]


def comment(lines: Iterable[str], width: int = 96) -> str:
    """``lines`` as ``//`` comment lines, long ones wrapped (indented lines kept as they are)."""
    out = []
    for line in lines:
        if len(line) <= width or line.startswith("    "):
            out.append(line)
            continue
        indent = "  " if line.startswith("- ") else ""
        out.extend(textwrap.wrap(line, width, subsequent_indent=indent))
    return "".join(f"// {line}".rstrip() + "\n" for line in out)


def api(text: str, method: str) -> list[str]:
    """The structs and function declarations of ``method``'s export, as ``text`` writes them."""
    import re

    from .source import COMMENT, signature

    text = COMMENT.sub("", text)
    lines = []
    for struct in ("RkRay", "RkHit"):
        match = re.search(rf"\bstruct\s+{struct}\s*\{{([^}}]*)\}}", text)
        if match is None:
            raise ValueError(f"the translated shader has no struct {struct}")
        lines.append(f"struct {struct} {{ {' '.join(match.group(1).split())} }}")
    for function in ("rk_make_ray", f"rk_{method}", f"rk_{method}_defaults", f"rk_{method}_uv"):
        lines.append(signature(text, function))
    return lines
