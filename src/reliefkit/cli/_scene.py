"""The scene options of the rendering subcommands: view, image size, surface, lights."""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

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
from ..scene.mesh_io import SUFFIXES as MESH_SUFFIXES
from ..scene.scene import Scene
from ..shading import SHADOW_MODES
from . import CLIError, say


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
    group.add_argument("--surface", default="plane", metavar="NAME|FILE",
                       help=f"what the relief is mapped onto: {', '.join(SURFACES)}, or a mesh "
                       "file with texture coordinates (.obj, .gltf, .glb) (default plane)")
    group.add_argument("--tiling", type=float, default=None,
                       help="texture repeats across the plane (4), around the cylinder (2), the "
                       "sphere's equator (4) or the torus (8)")
    group.add_argument("--borders", action="store_true",
                       help="cut hits that leave the plane or cylinder instead of tiling")
    group.add_argument("--distance", type=float, default=None,
                       help="eye distance from the target (default 1.6 plane, 2.2 cylinder and "
                       "sphere, 3.2 torus)")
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


def surface_from_args(args: argparse.Namespace):
    """The built-in surface named by ``--surface``, or the mesh file it names (loaded once; its
    warnings printed as ``reliefkit: warning: ...`` lines on stderr)."""
    spec = args.surface
    if spec in SURFACES:
        return spec
    cached = getattr(args, "_surface_mesh", None)
    if cached is not None:
        return cached
    path = Path(spec)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise CLIError(f"surface {spec!r} is neither a built-in ({', '.join(SURFACES)}) nor a "
                       f"mesh file ({', '.join(MESH_SUFFIXES)})")
    from ..scene import MeshWarning, load_mesh

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MeshWarning)
        try:
            mesh = load_mesh(path)
        except (ValueError, OSError) as error:
            raise CLIError(f"cannot load mesh {spec!r}: {error}") from None
    for item in caught:
        if issubclass(item.category, MeshWarning):
            say("warning", str(item.message))
    args._surface_mesh = mesh
    return mesh


def scene_from_args(args: argparse.Namespace, view: float | None = None) -> Scene:
    width, height = parse_size(args.size)
    lights = None if args.lights is None else tuple(parse_light(s) for s in args.lights)
    scene = make_scene(args.view if view is None else view, args.azimuth, width=width,
                       height=height, surface=surface_from_args(args), distance=args.distance,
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
