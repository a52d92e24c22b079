"""Helpers shared by the rendering subcommands: output checks, method parameters, scenes,
materials, lights and progress bars."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings
import zlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from .. import methods as registry
from ..methods.rays import REFERENCE_PLANES
from ..scene import SURFACES, DirectionalLight, PointLight, make_scene
from ..scene.mesh_io import SUFFIXES as MESH_SUFFIXES
from ..scene.scene import Scene
from ..shading import SHADOW_MODES
from . import CLIError

#: the exceptions a broken or unreadable input file raises in the image readers
READ_ERRORS = (ValueError, OSError, SyntaxError, EOFError, zlib.error)
#: the smallest height map the command line accepts (a 1×1 map is a constant: no relief)
MIN_SIDE = 2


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
    owners: dict[str, list[str]] = {}
    docs: dict[str, str] = {}
    for name in registry.names():
        for param in registry.get(name).params:
            owners.setdefault(param.name, []).append(name)
            docs.setdefault(param.name, param.doc)
    taken = {option for action in parser._actions for option in action.option_strings}
    for pname, methods in owners.items():
        flag = _param_flag(pname)
        if flag in taken:  # a scene option already uses the name: --param still sets it
            continue
        group.add_argument(flag, dest=f"param__{pname}", default=argparse.SUPPRESS,
                           metavar="VALUE", help=f"{docs[pname]} ({', '.join(methods)})")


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
                      view: float | None = 45.0) -> None:
    group = parser.add_argument_group("scene")
    if view is not None:
        group.add_argument("--view", type=float, default=view, metavar="DEG",
                           help=f"view angle θ from the surface normal, [0, 90) (default {view:g})")
    group.add_argument("--azimuth", type=float, default=30.0, metavar="DEG",
                       help="view azimuth φ (default 30)")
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
    group.add_argument("--fov", type=float, default=40.0, help="vertical field of view (deg)")
    group.add_argument("--lights", nargs="+", default=None, metavar="SPEC",
                       help="lights: dir:THETA,PHI[,INTENSITY[,RRGGBB]] or "
                       "point:X,Y,Z[,INTENSITY[,RRGGBB]] (default: a key and a fill light)")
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
            print(f"reliefkit: warning: {item.message}", file=sys.stderr)
    args._surface_mesh = mesh
    return mesh


def scene_from_args(args: argparse.Namespace, view: float | None = None) -> Scene:
    width, height = parse_size(args.size)
    lights = None if args.lights is None else tuple(parse_light(s) for s in args.lights)
    return make_scene(args.view if view is None else view, args.azimuth, width=width,
                      height=height, surface=surface_from_args(args), distance=args.distance,
                      fov=args.fov, tiling=args.tiling, borders=args.borders, lights=lights)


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
    group.add_argument("--addressing", choices=("wrap", "clamp"), default="wrap",
                       help="texture addressing of a loaded height map (default wrap)")
    group.add_argument("--scale", type=float, default=None, metavar="S",
                       help="relief depth s in texture units (default: the material's)")


def load_material(args: argparse.Namespace):
    """The material named by ``--material``: a built-in name, an image or .npy file, a folder."""
    from .. import materials
    spec = args.material
    if spec in materials.names():
        if not 2 <= args.texture_size <= materials.generators.MAX_SIDE:
            raise CLIError(f"--texture-size must lie in [2, {materials.generators.MAX_SIDE}], "
                           f"got {args.texture_size}")
        return materials.builtin(spec, size=args.texture_size)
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


# ---------------------------------------------------------------- progress

@contextlib.contextmanager
def progress_bar(description: str, total: int) -> Iterator[Any]:
    """A rich progress bar on stderr (hidden when stderr is not a terminal); yields ``advance``."""
    console = Console(stderr=True)
    bar = Progress(TextColumn("{task.description}"), BarColumn(),
                   TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                   console=console, transient=True, disable=not console.is_terminal)
    with bar:
        task = bar.add_task(description, total=total)

        def advance(label: str | None = None) -> None:
            bar.update(task, advance=1, description=label or description)

        yield advance
