"""What the measurements read: materials by name or path (cached per process) and the grid of
start points over one tile. Shared by the sweep, its image metrics, the claims and the motion
measures, below all of them."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..materials.field import HeightField


@lru_cache(maxsize=8)
def load_material(material: str, size: int | None) -> Any:
    """The material object for a built-in name or a path (cached per process)."""
    from .. import materials

    if Path(material).exists():
        from ..materials import io as material_io

        return material_io.load_material(material)
    return materials.builtin(material, size=size) if size else materials.builtin(material)


def load_field(material: str, size: int | None) -> HeightField:
    """The height field of a material (built-in name or path)."""
    found = load_material(material, size)
    if isinstance(found, HeightField):
        return found
    return found.height


def start_points(resolution: int) -> np.ndarray:
    """A ``resolution``² grid of start points over one tile, shape (R, R, 2), row = v."""
    centres = (np.arange(resolution) + 0.5) / resolution
    u, v = np.meshgrid(centres, centres)
    return np.stack([u, v], axis=-1)
