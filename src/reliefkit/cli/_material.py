"""The material options of the rendering subcommands: a built-in, a file or a folder, with its
own colour and normal maps in place of the material's."""

from __future__ import annotations

import argparse
import zlib
from pathlib import Path

import numpy as np

from . import CLIError, say

#: the exceptions a broken or unreadable input file raises in the image readers
READ_ERRORS = (ValueError, OSError, SyntaxError, EOFError, zlib.error)
#: the smallest height map the command line accepts (a 1×1 map is a constant: no relief)
MIN_SIDE = 2
#: a relief deeper than this (texture units) is accepted with a warning: a ray then crosses
#: several tiles of relief, and every method but ``exact`` shows noise
DEEP_SCALE = 0.5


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


def add_map_options(parser: argparse.ArgumentParser, *, texture_size: int = 512) -> None:
    """The options of a command that takes its height map as ``MAP`` (``bake``, ``tune``,
    ``web``): a built-in's resolution, a depth map, the addressing."""
    parser.add_argument("--texture-size", type=int, default=texture_size, metavar="N",
                        help=f"resolution of a built-in material (default {texture_size})")
    parser.add_argument("--depth-map", action="store_true",
                        help="the image is a depth map (1 = deepest): h = 1 - d")
    parser.add_argument("--addressing", choices=("wrap", "clamp"), default="wrap",
                        help="texture addressing of the height map (default wrap)")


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
