"""``bake``: the files an engine loads for the methods chosen, from one height map."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import methods as registry
from .. import shaders
from ..materials import io
from ..materials.field import HeightField
from ..materials.maps import TextureMap, quantize
from ..materials.material import Material
from ..materials.normals import CONVENTIONS, normal_map
from ..methods.rays import REFERENCE_PLANES
from ..methods.registry import prepared_data
from . import files

#: the sidecar's file name in a baked folder
SIDECAR = "reliefkit-bake.json"
#: the sidecar's format tag and version (2: each texture says how it is uploaded, ``upload``)
FORMAT, VERSION = "reliefkit-bake", 2
#: texture file names of the height, normal and albedo maps (``reliefkit render --material
#: DIR`` reads a baked folder too)
HEIGHT_FILE, ALBEDO_FILE = "height.png", "albedo.png"
NORMAL_FILES = {"opengl": "normal.png", "directx": "normal_dx.png"}

Progress = Callable[[str], None]


def shader_methods() -> list[str]:
    """The registered methods that have a shader: the ones a bake can be for."""
    return [name for name in registry.names() if shaders.has_method(name)]


def conventions(wrap: bool, reference: str, normal_convention: str) -> dict[str, str]:
    """The conventions every baked file follows, as the sidecar spells them out (DESIGN §2)."""
    return {
        "height": "height map: h in [0, 1], 1 = highest (a depth map was converted on load, "
                  "h = 1 - depth)",
        "scale": "relief depth s in texture units: the relief surface is z = s*h(u, v); one "
                 "texture spans 1 in u and v",
        "reference_plane": f"{reference}: where the mesh polygon sits in the relief volume "
                           "(bottom: bumps rise above it; top: relief carved below it; middle); "
                           f"u_ref_factor = {REFERENCE_PLANES[reference]:g}",
        "tangent_space": "T = +u, B = +v, N = +z, a unit frame; a surface that stretches or "
                         "tiles the texture scales uv, not the frame",
        "view_vector": "V: the unit tangent-space vector from the surface point toward the eye, "
                       "V.z > 0",
        "v_direction": "+v is up in every file: a file's top row is the highest v",
        "row_order": "files store the top row first (as images do); upload the file's bottom "
                     "row as texture row 0 (OpenGL's order: flip on load, e.g. three.js "
                     "flipY = true for images, or flip the rows of decoded data)",
        "texel_centres": "texel (i, j) of the uploaded texture (row i from the bottom) sits at "
                         "((j + 0.5)/W, (i + 0.5)/H)",
        "wrap": "REPEAT" if wrap else "CLAMP_TO_EDGE",
        "normal_map": (f"{normal_convention}: tangent space, RGB = (n + 1)/2, "
                       + ("green = +v (OpenGL)" if normal_convention == "opengl"
                          else "green = -v (DirectX)")),
        "displaced_uv": "uv = p0 + t*V.xy with p0 = uv_mesh - t_ref*V.xy (never wrapped: sample "
                        "with REPEAT)",
    }


def _material(source: HeightField | Material | str | os.PathLike[str], *, depth_map: bool,
              addressing: str) -> tuple[Material, bool]:
    """The material to bake and whether it has a colour of its own to write."""
    if isinstance(source, Material):
        return source, True
    if isinstance(source, HeightField):
        grey = np.full((*source.shape, 3), 0.5, dtype=np.float32)
        return Material(source.name or "height", source, grey), False
    if isinstance(source, str | os.PathLike):
        return io.load_material(source, depth=True if depth_map else None,
                                addressing=addressing), True  # type: ignore[arg-type]
    raise ValueError("bake needs a HeightField, a Material or the path of a height map, got "
                     f"{type(source).__name__}")


def _check_scale(scale: float) -> float:
    value = float(scale)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"scale must be a positive finite number, got {scale!r}")
    return value


def _digest(spec: TextureMap, level: np.ndarray) -> str:
    return hashlib.sha256(spec.encoding.encode() + str(level.shape).encode()
                          + np.ascontiguousarray(level).tobytes()).hexdigest()


class TextureFiles:
    """Writes maps into ``folder``: one file per distinct level content, named after its uniform
    (``cone_map.png``, ``max_mip-0.png`` …; a second content under one uniform gets ``-2``)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.by_digest: dict[str, str] = {}
        self.taken: set[str] = set()

    def write(self, stem: str, spec: TextureMap, level: np.ndarray) -> str:
        digest = _digest(spec, level)
        if digest in self.by_digest:
            return self.by_digest[digest]
        name, k = f"{stem}{files.SUFFIX[spec.encoding]}", 2
        while name in self.taken:  # same uniform, other content (another method's variant)
            name, k = f"{stem}-{k}{files.SUFFIX[spec.encoding]}", k + 1
        (self.folder / name).write_bytes(files.encode(level, spec.encoding))
        self.taken.add(name)
        self.by_digest[digest] = name
        return name

    def texture(self, spec: TextureMap) -> dict[str, Any]:
        """Write every level of ``spec``; its sidecar entry."""
        stem = spec.uniform.removeprefix("rk_")
        many = len(spec.levels) > 1
        names = [self.write(f"{stem}-{k}" if many else stem, spec, level)
                 for k, level in enumerate(spec.levels)]
        return _texture_entry(spec, names)


def _texture_entry(spec: TextureMap, names: Sequence[str]) -> dict[str, Any]:
    return {
        "uniform": spec.uniform,
        "layout": spec.layout,
        "encoding": spec.encoding,
        "channels": list(spec.channels),
        "file_channels": files.FILE_CHANNELS[spec.components],
        "decode": spec.decode,
        "filtering": spec.filtering,
        "mipmaps": spec.mipmaps,
        "wrap": "REPEAT" if spec.wrap else "CLAMP_TO_EDGE",
        "rounding": spec.rounding,
        "upload": spec.upload,
        "levels": [{"file": name, "size": [int(level.shape[1]), int(level.shape[0])]}
                   for name, level in zip(names, spec.levels, strict=True)],
        "describe": spec.describe(),
    }


def _replace_folder(staged: Path, target: Path, force: bool) -> None:
    """Move the finished ``staged`` folder to ``target``, replacing it only when allowed."""
    if not target.exists():
        os.rename(staged, target)
        return
    if not target.is_dir():
        raise ValueError(f"output {str(target)!r} exists and is not a folder")
    if any(target.iterdir()) and not force:
        raise ValueError(f"output folder {str(target)!r} is not empty (use --force to replace "
                         "it)")
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
    os.rename(target, old / target.name)
    os.rename(staged, target)
    shutil.rmtree(old, ignore_errors=True)


def bake(
    source: HeightField | Material | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    methods: Iterable[str] | None = None,
    scale: float | None = None,
    params: Mapping[str, Mapping[str, Any]] | None = None,
    reference: str = "bottom",
    normal_convention: str = "opengl",
    depth_map: bool = False,
    addressing: str = "wrap",
    albedo: bool = True,
    force: bool = False,
    progress: Progress | None = None,
    extra_files: Mapping[str, str | bytes] | None = None,
) -> Path:
    """Write the textures and the sidecar an engine needs to run ``methods`` on ``source``.

    The heights are rounded to 16 bits first and every map is built from the rounded field,
    so the maps agree with the height file the shader reads (a cone or a maximum built from
    other heights could be passed by a crossing of these). The folder holds ``height.png``
    (16-bit grey), the normal map (8-bit RGB, ``normal.png`` or ``normal_dx.png``), the albedo
    (8-bit sRGB, ``albedo.png``), every :class:`~reliefkit.materials.maps.TextureMap` each method
    declares (one file per mip level or array layer: 8/16-bit PNG for unorm encodings,
    OpenEXR for float32) and :data:`SIDECAR`, the JSON that names every file with its uniform,
    encoding, channels, decode, filtering, mips and rounding, each method's parameters, the scale
    and every convention. It is written into a temporary folder beside ``out_dir`` and moved
    there when complete, so a failure leaves nothing behind.

    Parameters
    ----------
    source : HeightField, Material, str or os.PathLike
        The height field, a material (its albedo and loaded normal map are written too), or a
        built-in name, height-map file or folder of maps
        (:func:`reliefkit.materials.io.load_material`).
    out_dir : str or os.PathLike
        The folder to create (its parent must exist). An existing non-empty folder is replaced
        only with ``force``.
    methods : iterable of str, optional
        Methods to bake for (default: every method with a shader).
    scale : float, optional
        Relief depth ``s`` in texture units (default: the material's).
    params : mapping, optional
        ``{method: {parameter: value}}``, validated by the registry; the rest are defaults.
    reference : {"bottom", "top", "middle"}
        The reference plane the sidecar records (DESIGN §2).
    normal_convention : {"opengl", "directx"}
        Green = +v or −v in the normal map.
    depth_map, addressing : optional
        How a height-map file is read (``h = 1 − d``; wrap or clamp).
    albedo : bool
        Write the albedo (default True; a bare HeightField has none to write).
    progress : callable, optional
        Called with a label after each step (a progress bar's ``advance``).
    extra_files : mapping, optional
        ``{file name: text or bytes}`` written into the folder beside the maps, moved in with
        them (a shader, a report: ``reliefkit tune --export``); plain names not taken by a map.

    Returns
    -------
    Path
        The baked folder.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib, reliefkit as rk
    >>> from reliefkit.bake import bake, load
    >>> field = rk.HeightField(np.random.default_rng(0).random((16, 16)))
    >>> out = bake(field, pathlib.Path(tempfile.mkdtemp()) / "baked", methods=["cone"],
    ...            scale=0.05)
    >>> load(out).maps("cone")[0].uniform
    'rk_cone_map'
    """
    names = shader_methods() if methods is None else list(methods)
    if not names:
        raise ValueError("bake needs at least one method")
    valid = shader_methods()
    for name in names:
        registry.get(name)
        if name not in valid:
            raise ValueError(f"method {name!r} has no shader to bake for")
    if reference not in REFERENCE_PLANES:
        raise ValueError(f"reference must be one of {tuple(REFERENCE_PLANES)}, got {reference!r}")
    if normal_convention not in CONVENTIONS:
        raise ValueError(f"normal convention must be one of {CONVENTIONS}, "
                         f"got {normal_convention!r}")
    params = dict(params or {})
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise ValueError(f"parameters given for {unknown[0]!r}, which is not baked")
    resolved = {name: registry.get(name).resolve(params.get(name, {})) for name in names}
    extra = dict(extra_files or {})
    for name in extra:
        if Path(name).name != name or name in ("", ".", "..", SIDECAR):
            raise ValueError(f"an extra file of a bake needs a plain file name, got {name!r}")
    target = Path(out_dir)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"output folder {str(parent)!r} does not exist")
    if target.exists() and (not target.is_dir() or (any(target.iterdir()) and not force)):
        raise ValueError(f"output {str(target)!r} exists" + (
            " and is not a folder" if not target.is_dir()
            else " and is not empty (use --force to replace it)"))
    material, has_albedo = _material(source, depth_map=depth_map, addressing=addressing)
    albedo = albedo and has_albedo
    s = _check_scale(material.default_scale if scale is None else scale)
    step = progress or (lambda label: None)

    original = material.height
    field = HeightField(quantize(original.heights, "unorm16"), original.addressing,
                        name=original.name)
    staged = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=parent))
    try:
        io.save_height(staged / HEIGHT_FILE, field, bits=16)
        step("height map")
        normals = material.normal if material.normal is not None else normal_map(field, s)
        normal_file = NORMAL_FILES[normal_convention]
        io.save_normal_map(staged / normal_file, normals, bits=8, convention=normal_convention)
        step("normal map")
        sidecar: dict[str, Any] = {
            "format": FORMAT,
            "version": VERSION,
            "source": material.name,
            "scale": s,
            "reference_plane": reference,
            "ref_factor": REFERENCE_PLANES[reference],
            "size": [field.shape[1], field.shape[0]],
            "wrap": field.wrap,
            "conventions": conventions(field.wrap, reference, normal_convention),
            "height_map": {"uniform": "rk_height_map", "file": HEIGHT_FILE, "encoding": "unorm16",
                           "channels": ["height"], "file_channels": "R",
                           "decode": "h = R (1 = highest)", "filtering": "linear",
                           "mipmaps": "auto", "wrap": "REPEAT" if field.wrap else "CLAMP_TO_EDGE",
                           "rounding": "nearest 16-bit code; every map below is built from "
                                       "these rounded heights"},
            "normal_map": {"uniform": "rk_normal_map", "file": normal_file, "encoding": "unorm8",
                           "convention": normal_convention, "file_channels": "RGB",
                           "decode": "n = normalize(2*RGB - 1)"
                                     + (" with G negated" if normal_convention == "directx"
                                        else ""),
                           "filtering": "linear", "mipmaps": "auto"},
            "methods": {},
        }
        if albedo:
            io.save_image(staged / ALBEDO_FILE, material.albedo, bits=8, srgb=True)
            sidecar["albedo"] = {"uniform": "rk_albedo_map", "file": ALBEDO_FILE,
                                 "encoding": "unorm8", "colour_space": "sRGB",
                                 "file_channels": "RGB", "filtering": "linear",
                                 "mipmaps": "auto"}
        step("albedo")
        written = TextureFiles(staged)
        for name in names:
            spec = registry.get(name)
            values = resolved[name]
            entries: list[dict[str, Any]] = []
            if spec.prepare is not None:
                if spec.textures is None:
                    raise ValueError(f"method {name!r} declares no textures for its "
                                     "precomputed data")
                data, _ = prepared_data(spec, field, values)
                entries = [written.texture(texture) for texture in spec.textures(field, data)]
            sidecar["methods"][name] = {
                "kind": spec.kind,
                "summary": spec.summary,
                "reference": spec.reference,
                "params": dict(values),
                "uniforms": {"u_scale": s, "u_ref_factor": REFERENCE_PLANES[reference],
                             "u_wrap": int(field.wrap),
                             **registry.map_uniform_values(spec, field),
                             **{f"u_{p.name}": (int(values[p.name]) if p.type is bool
                                                else values[p.name]) for p in spec.params}},
                "textures": entries,
                "shader": f"reliefkit export-shader --method {name}",
            }
            step(name)
        (staged / SIDECAR).write_text(json.dumps(sidecar, indent=2) + "\n", encoding="utf-8")
        for name, content in extra.items():
            if (staged / name).exists():
                raise ValueError(f"an extra file of a bake is named {name!r}, as a baked map")
            data = content.encode("utf-8") if isinstance(content, str) else content
            (staged / name).write_bytes(data)
        os.chmod(staged, 0o777 & ~_umask())
        _replace_folder(staged, target, force)
    finally:
        if staged.exists():
            shutil.rmtree(staged, ignore_errors=True)
    return target


def steps(methods: Iterable[str] | None) -> int:
    """How many times :func:`bake` calls ``progress`` (a progress bar's total)."""
    return 3 + len(shader_methods() if methods is None else list(methods))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
