"""Render the image sets of a study: one set per material and view, one image per method.

Every image of a set shows the same scene (camera, lights, material, relief scale) and differs
only in the displacement method, as in the paper's figure 5 (the proposed iteration beside
traditional parallax mapping); the raters rank the images of each set by realism.
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Sequence
from datetime import UTC, datetime

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from .study import Study, write_study

__all__ = ["create_study", "parse_view"]

#: the image side the page is designed for, and the limits `create` accepts
DEFAULT_SIZE = 256
MIN_SIZE, MAX_SIZE = 16, 1024


def parse_view(text: str) -> tuple[float, float]:
    """``"THETA/PHI"`` (or ``"THETA"``, azimuth 0) in degrees → (θ, φ), θ in [0, 90).

    Raises
    ------
    ValueError
        Not two numbers, or θ outside [0, 90).
    """
    parts = str(text).split("/")
    try:
        if len(parts) not in (1, 2):
            raise ValueError
        theta = float(parts[0])
        phi = float(parts[1]) if len(parts) == 2 else 0.0
    except ValueError:
        raise ValueError(f"a view is THETA/PHI in degrees (e.g. 60/30), got {text!r}") from None
    if not (0.0 <= theta < 90.0) or not abs(phi) < 1e6:
        raise ValueError(f"view angle θ must lie in [0, 90) degrees, got {text!r}")
    return theta, phi


#: what a broken height-map file raises in the image readers
_READ_ERRORS = (ValueError, OSError, SyntaxError, EOFError, zlib.error)


def _material(name: str, texture_size: int):
    """A built-in material by name, else the height map (file or folder) at that path."""
    from .. import materials

    if name in materials.names():
        return materials.builtin(name, size=texture_size)
    if not os.path.exists(name):
        raise ValueError(f"unknown material {name!r}: neither a built-in ("
                         + ", ".join(materials.names()) + ") nor a height-map file or folder")
    try:
        material = materials.load_material(name)
    except _READ_ERRORS as error:
        raise ValueError(f"cannot load material {name!r}: {error or type(error).__name__}") \
            from None
    if min(material.height.shape) < 2:
        raise ValueError(f"material {name!r} is {material.height.shape[1]}x"
                         f"{material.height.shape[0]} texels: a height map needs at least 2x2")
    return material


def _distinct(values: Sequence[str], what: str, minimum: int) -> list[str]:
    out = list(dict.fromkeys(values))
    if len(out) != len(values):
        raise ValueError(f"{what} repeat: {', '.join(values)}")
    if len(out) < minimum:
        raise ValueError(f"a study needs at least {minimum} {what}, got {len(out)}")
    return out


def create_study(
    path: str | os.PathLike[str],
    *,
    methods: Sequence[str],
    materials: Sequence[str],
    views: Sequence[tuple[float, float]] = ((60.0, 0.0),),
    size: int = DEFAULT_SIZE,
    texture_size: int = 512,
    backend: str = "cpu",
    title: str | None = None,
    progress: bool = True,
) -> Study:
    """Render and write a new study directory.

    Parameters
    ----------
    path : path-like
        The new study directory (must not exist).
    methods : sequence of str
        At least two registered methods (``reliefkit methods``); each set shows one image each.
    materials : sequence of str
        Built-in materials (``reliefkit.materials.names()``) or the paths of height maps (an
        image or ``.npy`` file, or a folder of maps, read by
        :func:`reliefkit.materials.load_material`), each at its default relief scale.
    views : sequence of (θ, φ)
        Eye directions in degrees (polar angle from the normal, azimuth); one set per material
        and view.
    size : int
        Image width and height in pixels.
    texture_size : int
        Side of the materials' textures in texels.
    backend : str
        The renderer backend (``"cpu"``, the reference, or ``"gl"``).
    title : str, optional
        The page title.
    progress : bool
        Show a progress bar on a terminal.

    Returns
    -------
    Study
        The written study (its sets in material-major order).

    Raises
    ------
    ValueError
        An unknown method or material, a height map that cannot be read, fewer than two
        methods, a bad view or size, an existing ``path``.

    References
    ----------
    The paper (PAPER.md, "How the paper evaluated it"): the same relief rendered by each method,
    ranked for realism by 40 people; agreement measured with Kendall's W.
    """
    from .. import methods as registry
    from ..render import render
    from ..render.output import encode_png, quantize
    from ..scene import make_scene

    methods = _distinct([str(m) for m in methods], "methods", 2)
    materials = _distinct([str(m) for m in materials], "materials", 1)
    views = [(float(theta), float(phi)) for theta, phi in views]
    if not views:
        raise ValueError("a study needs at least one view")
    for theta, phi in views:
        parse_view(f"{theta}/{phi}")
    if len(set(views)) != len(views):
        raise ValueError("views repeat")
    if int(size) != size or not MIN_SIZE <= size <= MAX_SIZE:
        raise ValueError(f"size must be a whole number in {MIN_SIZE} … {MAX_SIZE}, got {size!r}")
    for name in methods:
        registry.get(name)  # a ValueError naming the valid methods
    if os.path.exists(path):
        raise ValueError(f"{path} already exists; choose a new study directory")
    loaded = {name: _material(name, texture_size) for name in materials}

    console = Console(stderr=True)
    bar = Progress(TextColumn("{task.description}"), BarColumn(),
                   TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                   console=console, transient=True,
                   disable=not (progress and console.is_terminal))
    sets = []
    with bar:
        task = bar.add_task("rendering the study", total=len(materials) * len(views) * len(methods))
        for material_name, material in loaded.items():
            for theta, phi in views:
                scene = make_scene(theta, phi, width=int(size), height=int(size))
                images = {}
                for method in methods:
                    bar.update(task, description=f"{material_name}, θ = {theta:g}°: {method}")
                    result = render(scene, material, method, backend=backend)
                    images[method] = encode_png(quantize(result.image, 8))
                    bar.advance(task)
                sets.append((images, {"material": material_name, "view": theta,
                                      "azimuth": phi, "scale": result.scale}))
    from .. import __version__

    return write_study(
        path, sets,
        title=title or "Which relief looks most realistic?",
        meta={
            "methods": methods,
            "materials": materials,
            "views": [list(view) for view in views],
            "size": int(size),
            "texture_size": int(texture_size),
            "backend": backend,
            "reliefkit": __version__,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
        },
    )
