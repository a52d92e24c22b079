"""Helpers shared by the rendering subcommands: output checks, method parameters, scenes,
materials, lights and progress bars."""

from __future__ import annotations

import argparse
import contextlib
import os
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import _progress
from .. import methods as registry
from ..methods.rays import REFERENCE_PLANES
from ..scene import (
    DEFAULT_AZIMUTH,
    DEFAULT_VIEW,
    SURFACES,
    DirectionalLight,
    PointLight,
    generate_rays,
    make_scene,
)
from ..scene.scene import Scene
from ..shading import SHADOW_MODES
from . import CLIError, say

#: the exceptions a broken or unreadable input file raises in the image readers
READ_ERRORS = (ValueError, OSError, SyntaxError, EOFError, zlib.error)
#: the smallest height map the command line accepts (a 1×1 map is a constant: no relief)
MIN_SIDE = 2
#: a relief deeper than this (texture units) is accepted with a warning: a ray then crosses
#: several tiles of relief, and every method but ``exact`` shows noise
DEEP_SCALE = 0.5


# ---------------------------------------------------------------- renamed options

class _DeprecatedAlias(argparse.Action):
    """An old spelling of an option: it sets the new one's value and warns once."""

    def __init__(self, option_strings, dest, *, new: str, **kwargs) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        say("warning", f"{option_string} is deprecated here; use {self.new}")
        setattr(namespace, self.dest, values)


def add_deprecated_alias(parser, old: str, new: str, dest: str, **kwargs) -> None:
    """Accept ``old`` as an undocumented, deprecated spelling of the option ``new``."""
    parser.add_argument(old, dest=dest, action=_DeprecatedAlias, new=new,
                        default=argparse.SUPPRESS, help=argparse.SUPPRESS, **kwargs)


# ---------------------------------------------------------------- output files

def check_output(path: str | os.PathLike[str], *, force: bool,
                 suffixes: Sequence[str] = (".png",)) -> Path:
    """``path`` if a file can be written there: its folder exists and is writable, and the
    file does not exist unless ``force``; a :class:`CLIError` saying what is wrong otherwise."""
    target = Path(path)
    if suffixes and target.suffix.lower() not in suffixes:
        raise CLIError(f"output {str(target)!r} must end in {' or '.join(suffixes)}")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.exists():
        raise CLIError(f"output folder {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise CLIError(f"output folder {str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CLIError(f"output folder {str(parent)!r} is not writable")
    if target.is_dir():
        raise CLIError(f"output {str(target)!r} is a folder")
    if target.exists() and not force:
        raise CLIError(f"output {str(target)!r} exists (use --force to overwrite)")
    return target


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """A folder that outputs go into: created if missing (its parent must exist), writable."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise CLIError(f"output folder {str(folder)!r} is not a folder")
    if not folder.exists():
        parent = folder.parent if str(folder.parent) else Path(".")
        if not parent.is_dir():
            raise CLIError(f"output folder {str(parent)!r} does not exist")
        folder.mkdir()
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CLIError(f"output folder {str(folder)!r} is not writable")
    return folder


# ---------------------------------------------------------------- method parameters

def _param_flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_method_options(parser: argparse.ArgumentParser, *, default: str = "iterative") -> None:
    """``--method``, ``--param NAME=VALUE`` and one flag per parameter name in the registry."""
    parser.add_argument("--method", default=default, metavar="NAME",
                        help=f"displacement method: {', '.join(registry.names())} "
                        f"(default {default})")
    add_param_options(parser)


def add_param_options(parser: argparse.ArgumentParser) -> None:
    """``--param NAME=VALUE`` and one flag per parameter name in the registry."""
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a method parameter (repeatable); see `reliefkit methods`")
    group = parser.add_argument_group("method parameters (each applies to the methods named)")
    taken = {option for action in parser._actions for option in action.option_strings}
    for pname, text in param_help().items():
        flag = _param_flag(pname)
        if flag in taken:  # a scene option already uses the name: --param still sets it
            continue
        group.add_argument(flag, dest=f"param__{pname}", default=argparse.SUPPRESS,
                           metavar="VALUE", help=text)


def param_help() -> dict[str, str]:
    """The help of each parameter name, from the registry's docs: one text per meaning (a name
    may mean different things in different methods), with each method's default."""
    docs: dict[str, dict[str, dict[str, list[str]]]] = {}
    for name in registry.names():
        for param in registry.get(name).params:
            defaults = docs.setdefault(param.name, {}).setdefault(param.doc, {})
            defaults.setdefault(repr(param.default), []).append(name)
    out = {}
    for pname, by_doc in docs.items():
        parts = []
        for doc, defaults in by_doc.items():
            owners = [m for methods in defaults.values() for m in methods]
            lead = "" if len(by_doc) == 1 else f"{', '.join(owners)}: "
            values = ", ".join(value if lead and len(defaults) == 1
                               else f"{value} ({', '.join(methods)})"
                               for value, methods in defaults.items())
            parts.append(f"{lead}{doc}; default {values}")
        out[pname] = ". ".join(parts)
    return out


def given_params(args: argparse.Namespace) -> dict[str, str]:
    """Every method parameter given on the command line, by name (values still text)."""
    params: dict[str, str] = {}
    for item in args.param:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise CLIError(f"--param takes NAME=VALUE, got {item!r}")
        params[name.strip().replace("-", "_")] = value.strip()
    for key, value in vars(args).items():
        if key.startswith("param__"):
            params[key[len("param__"):]] = value
    return params


def method_params(args: argparse.Namespace, method: str) -> dict[str, Any]:
    """The parameters given on the command line for ``method``, validated by the registry."""
    return registry.get(method).resolve(given_params(args))


def params_by_method(args: argparse.Namespace, methods: Sequence[str]) -> dict[str, dict]:
    """Each given parameter applied to every method in ``methods`` that has it; a parameter
    that none of them has is an error."""
    given = given_params(args)
    out: dict[str, dict] = {}
    used: set[str] = set()
    for name in methods:
        own = {p.name for p in registry.get(name).params}
        mine = {k: v for k, v in given.items() if k in own}
        used |= set(mine)
        out[name] = registry.get(name).resolve(mine)
    unused = sorted(set(given) - used)
    if unused:
        raise CLIError(f"no method among {', '.join(methods)} has a parameter {unused[0]!r}")
    return out


def check_method(name: str) -> str:
    registry.get(name)  # a ValueError with the valid names
    return name


# ---------------------------------------------------------------- scene options

def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` or ``N`` (square) as (width, height)."""
    parts = text.lower().replace("×", "x").split("x")
    if len(parts) not in (1, 2):
        raise CLIError(f"--size takes WxH or N, got {text!r}")
    try:
        numbers = [int(p) for p in parts]
    except ValueError:
        raise CLIError(f"--size takes whole numbers as WxH or N, got {text!r}") from None
    width, height = (numbers[0], numbers[0]) if len(numbers) == 1 else numbers
    from ..scene import check_resolution
    return check_resolution(width, height)


def _colour(text: str) -> tuple[float, float, float]:
    value = text.lstrip("#")
    if len(value) != 6:
        raise CLIError(f"a light colour is RRGGBB hex, got {text!r}")
    try:
        rgb = [int(value[i:i + 2], 16) / 255.0 for i in (0, 2, 4)]
    except ValueError:
        raise CLIError(f"a light colour is RRGGBB hex, got {text!r}") from None
    return (rgb[0], rgb[1], rgb[2])


def parse_light(text: str) -> DirectionalLight | PointLight:
    """``dir:THETA,PHI[,INTENSITY[,RRGGBB]]`` or ``point:X,Y,Z[,INTENSITY[,RRGGBB]]``."""
    kind, sep, rest = text.partition(":")
    fields = [f.strip() for f in rest.split(",")] if sep else []
    needed = {"dir": 2, "point": 3}.get(kind)
    if needed is None or not needed <= len(fields) <= needed + 2:
        raise CLIError(f"a light is dir:THETA,PHI[,INTENSITY[,RRGGBB]] or "
                       f"point:X,Y,Z[,INTENSITY[,RRGGBB]], got {text!r}")
    try:
        numbers = [float(f) for f in fields[:needed + 1]]
    except ValueError:
        raise CLIError(f"light {text!r} has a value that is not a number") from None
    intensity = numbers[needed] if len(numbers) > needed else 1.0
    colour = _colour(fields[needed + 1]) if len(fields) > needed + 1 else (1.0, 1.0, 1.0)
    if kind == "dir":
        return DirectionalLight.from_angles(numbers[0], numbers[1], color=colour,
                                            intensity=intensity)
    return PointLight(position=tuple(numbers[:3]), color=colour, intensity=intensity)


def add_scene_options(parser: argparse.ArgumentParser, *, size: str = "320x240",
                      view: float | None = DEFAULT_VIEW) -> None:
    group = parser.add_argument_group("scene")
    if view is not None:
        group.add_argument("--view", type=float, default=view, metavar="DEG",
                           help=f"view angle θ from the surface normal, [0, 90) (default {view:g})")
    group.add_argument("--azimuth", type=float, default=DEFAULT_AZIMUTH, metavar="DEG",
                       help=f"view azimuth φ (default {DEFAULT_AZIMUTH:g})")
    group.add_argument("--size", default=size, metavar="WxH",
                       help=f"image resolution, WxH or N (default {size})")
    group.add_argument("--surface", choices=SURFACES, default="plane",
                       help="what the relief is mapped onto (default plane)")
    group.add_argument("--tiling", type=float, default=None,
                       help="texture repeats across the plane (4) or around the cylinder (2)")
    group.add_argument("--borders", action="store_true",
                       help="cut hits that leave the surface (silhouettes) instead of tiling")
    group.add_argument("--distance", type=float, default=None,
                       help="eye distance from the target (default 1.6 plane, 2.2 cylinder)")
    group.add_argument("--fov", type=float, default=40.0,
                       help="vertical field of view in degrees (default 40)")
    group.add_argument("--lights", nargs="+", default=None, metavar="SPEC",
                       help="lights: dir:THETA,PHI[,INTENSITY[,RRGGBB]] or "
                       "point:X,Y,Z[,INTENSITY[,RRGGBB]] (default: a key and a fill light); "
                       "one below the surface's horizon is accepted with a warning")
    group.add_argument("--reference-plane", choices=tuple(REFERENCE_PLANES), default="bottom",
                       help="where the polygon sits in the relief volume (default bottom, as "
                       "in the paper; engines use top)")
    group.add_argument("--shadows", choices=SHADOW_MODES, default="none",
                       help="self-shadowing toward each light (default none)")
    group.add_argument("--shadow-steps", type=int, default=32, metavar="N",
                       help="samples along each shadow ray (default 32)")
    group.add_argument("--samples", type=int, default=1, metavar="N",
                       help="anti-aliasing: N×N rays per pixel, N odd (default 1); the AOVs "
                       "and statistics are the centre ray's")


def scene_from_args(args: argparse.Namespace, view: float | None = None) -> Scene:
    width, height = parse_size(args.size)
    lights = None if args.lights is None else tuple(parse_light(s) for s in args.lights)
    scene = make_scene(args.view if view is None else view, args.azimuth, width=width,
                       height=height, surface=args.surface, distance=args.distance,
                       fov=args.fov, tiling=args.tiling, borders=args.borders, lights=lights)
    if lights is not None:
        for spec, dark in zip(args.lights, unlit_lights(scene), strict=True):
            if dark:
                say("warning", f"light {spec} is below the surface's horizon at every pixel in "
                    "view: it adds no light (only the ambient term shows)")
    return scene


def unlit_lights(scene: Scene) -> list[bool]:
    """For each light of ``scene``: whether it is below the surface's horizon (``N·L ≤ 0``) at
    every pixel the surface covers."""
    rays = generate_rays(scene)
    if rays.light.shape[0] == 0:
        return [False] * len(scene.lights)
    # tangent space: the geometric normal is +z, so L_z is N·L
    return [bool(np.all(rays.light[:, i, 2] <= 0.0)) for i in range(rays.light.shape[1])]


# ---------------------------------------------------------------- materials

def add_material_options(parser: argparse.ArgumentParser) -> None:
    from .. import materials
    group = parser.add_argument_group("material")
    group.add_argument("--material", default=materials.DEFAULT, metavar="NAME|FILE|DIR",
                       help=f"a built-in ({', '.join(materials.names())}), a height-map image "
                       f"or .npy file, or a folder of maps (default {materials.DEFAULT})")
    group.add_argument("--texture-size", type=int, default=512, metavar="N",
                       help="resolution of a built-in material (default 512)")
    group.add_argument("--depth-map", action="store_true",
                       help="the image is a depth map (1 = deepest): h = 1 − d")
    group.add_argument("--albedo", metavar="FILE",
                       help="a colour map (sRGB image, or linear float TIFF/.npy) for the "
                       "material, instead of its own")
    group.add_argument("--normal-map", metavar="FILE",
                       help="a tangent-space normal map for the shading, instead of normals "
                       "baked from the heights")
    group.add_argument("--normal-convention", choices=("opengl", "directx"), default="opengl",
                       help="the --normal-map's convention: directx stores green flipped "
                       "(default opengl)")
    group.add_argument("--addressing", choices=("wrap", "clamp"), default="wrap",
                       help="texture addressing of a loaded height map (default wrap)")
    group.add_argument("--scale", type=float, default=None, metavar="S",
                       help="relief depth s in texture units (default: the material's own); "
                       f"more than {DEEP_SCALE:g} is accepted with a warning")


def material_label(spec: str) -> str:
    """A file-name-friendly name of ``--material``: the built-in's name, or the file's stem."""
    from .. import materials
    if materials.is_builtin(spec) and not Path(spec).exists():
        return materials.ALIASES.get(spec, spec)
    path = Path(spec)
    return path.stem if path.is_file() else path.name


def load_material(args: argparse.Namespace):
    """The material named by ``--material`` (a built-in name, an image or .npy file, a folder),
    with ``--albedo`` and ``--normal-map`` in place of its own maps."""
    from .. import materials
    spec = args.material
    if args.scale is not None and np.isfinite(args.scale) and args.scale > DEEP_SCALE:
        say("warning", f"--scale {args.scale:g} is a relief deeper than {DEEP_SCALE:g} texture "
            "units: rays cross several tiles of it and every method but exact shows noise")
    if materials.is_builtin(spec) and not Path(spec).exists():
        if not 2 <= args.texture_size <= materials.generators.MAX_SIDE:
            raise CLIError(f"--texture-size must lie in [2, {materials.generators.MAX_SIDE}], "
                           f"got {args.texture_size}")
        material = materials.builtin(spec, size=args.texture_size)
    else:
        material = _load_file_material(args, spec)
    return _with_maps(material, args)


def _load_file_material(args: argparse.Namespace, spec: str):
    from .. import materials
    path = Path(spec)
    if not path.exists():
        raise CLIError(f"material {spec!r} is neither a built-in ({', '.join(materials.names())})"
                       f" nor an existing file or folder")
    from ..materials import io
    try:
        material = io.load_material(path, depth=True if args.depth_map else None,
                                    addressing=args.addressing)
    except READ_ERRORS as error:
        message = str(error) or type(error).__name__
        raise CLIError(f"cannot load material {spec!r}: {message}") from None
    rows, cols = material.height.shape
    if min(rows, cols) < MIN_SIDE:
        raise CLIError(f"material {spec!r} is {cols}x{rows} texels: a height map needs at "
                       f"least {MIN_SIDE}x{MIN_SIDE} to have any relief")
    return material


def _with_maps(material, args: argparse.Namespace):
    """``material`` with the colour and normal maps of ``--albedo`` and ``--normal-map``."""
    albedo_path = getattr(args, "albedo", None)
    normal_path = getattr(args, "normal_map", None)
    if albedo_path is None and normal_path is None:
        return material
    from ..materials import Material, io
    albedo, normal = material.albedo, material.normal
    parts = [material.description]
    try:
        if albedo_path is not None:
            albedo = io.load_image_rgb(_existing(albedo_path, "--albedo"))
            parts.append(f"albedo from {Path(albedo_path).name}")
        if normal_path is not None:
            normal = io.load_normal_map(_existing(normal_path, "--normal-map"),
                                        convention=args.normal_convention)
            parts.append(f"normals from {Path(normal_path).name}")
    except READ_ERRORS as error:
        message = str(error) or type(error).__name__
        raise CLIError(f"cannot load {message}") from None
    return Material(material.name, material.height, albedo, normal,
                    default_scale=material.default_scale,
                    description="; ".join(p for p in parts if p))


def _existing(path: str, option: str) -> Path:
    target = Path(path)
    if not target.is_file():
        raise CLIError(f"{option} {path!r} is not an existing file")
    return target


# ---------------------------------------------------------------- progress

@contextlib.contextmanager
def progress_bar(description: str, total: int, *, enabled: bool | None = None
                 ) -> Iterator[Any]:
    """A progress bar on stderr (by default only when stderr is a terminal); yields
    ``advance(label=None)``."""
    with _progress.progress(description, total, enabled=enabled) as advance:
        yield advance


def prepare_method(method: str, material, params: dict[str, Any], *,
                   enabled: bool | None = None) -> None:
    """Build ``method``'s precomputed data (cone map, pyramid) for ``material`` before it is
    rendered, under a spinner on stderr saying so: on a large map that can take minutes."""
    field = getattr(material, "height", material)
    if registry.is_prepared(method, field, **params):
        return
    rows, cols = field.shape
    with _progress.status(f"{method}: precomputing its data for the {cols}x{rows} map "
                          "(once per map; cached on disk where it can be)", enabled=enabled):
        registry.prepare(method, field, **params)
