"""``load``: a baked folder read back into a HeightField, the normal map and each method's maps.

Nothing here knows a method: the sidecar describes every texture file (uniform, encoding,
channels, mips, filtering, rounding), and :func:`load` rebuilds each
:class:`~reliefkit.materials.maps.TextureMap` from that description alone, as an engine's loader
would.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..materials import io
from ..materials.field import HeightField
from ..materials.maps import TextureMap
from ..materials.material import Material
from . import files
from .writer import FORMAT, SIDECAR, VERSION


@dataclass(frozen=True, eq=False)
class Baked:
    """A baked folder, loaded.

    Attributes
    ----------
    folder : Path
    sidecar : dict
        The parsed JSON.
    field : HeightField
        The heights of ``height.png`` (the 16-bit codes / 65535).
    normals : ndarray
        (H, W, 3) float32 unit normals in reliefkit's (OpenGL) convention.
    albedo : ndarray or None
        (H, W, 3) float32 linear RGB, or None when the bake wrote none.
    """

    folder: Path
    sidecar: dict[str, Any]
    field: HeightField
    normals: np.ndarray
    albedo: np.ndarray | None

    @property
    def scale(self) -> float:
        return float(self.sidecar["scale"])

    @property
    def reference(self) -> str:
        return str(self.sidecar["reference_plane"])

    def methods(self) -> list[str]:
        """The methods baked for, in the order they were asked for."""
        return list(self.sidecar["methods"])

    def _method(self, method: str) -> dict[str, Any]:
        try:
            return self.sidecar["methods"][method]
        except KeyError:
            raise ValueError(f"{self.folder} was not baked for {method!r} (baked: "
                             f"{', '.join(self.methods())})") from None

    def params(self, method: str) -> dict[str, Any]:
        """The parameters ``method`` was baked with."""
        return dict(self._method(method)["params"])

    def maps(self, method: str) -> tuple[TextureMap, ...]:
        """The textures ``method``'s shader samples besides the height map, read from the files."""
        return tuple(read_texture(self.folder, entry)
                     for entry in self._method(method)["textures"])

    def material(self) -> Material:
        """The baked maps as a :class:`~reliefkit.materials.material.Material` for rendering."""
        albedo = self.albedo if self.albedo is not None else np.full(
            (*self.field.shape, 3), 0.5, dtype=np.float32)
        return Material(self.sidecar.get("source", "baked"), self.field, albedo, self.normals,
                        default_scale=self.scale)


def read_texture(folder: Path, entry: dict[str, Any]) -> TextureMap:
    """The :class:`TextureMap` a sidecar ``entry`` describes, its levels read from ``folder``."""
    channels = tuple(entry["channels"])
    levels = tuple(files.decode(folder / level["file"], entry["encoding"], len(channels))
                   for level in entry["levels"])
    for level, described in zip(levels, entry["levels"], strict=True):
        if [level.shape[1], level.shape[0]] != described["size"]:
            raise ValueError(f"{folder / described['file']}: {level.shape[1]}x{level.shape[0]} "
                             f"texels, the sidecar says {described['size'][0]}x"
                             f"{described['size'][1]}")
    return TextureMap(entry["uniform"], levels, entry["encoding"], channels, entry["decode"],
                      filtering=entry["filtering"], mipmaps=entry["mipmaps"],
                      wrap=entry["wrap"] == "REPEAT", rounding=entry["rounding"],
                      layout=entry["layout"], upload=entry["upload"])


def load(folder: str | os.PathLike[str]) -> Baked:
    """Read a folder written by :func:`reliefkit.bake.bake`.

    Raises
    ------
    ValueError
        No sidecar, a sidecar of another format or version, or a missing or damaged file.
    """
    root = Path(folder)
    path = root / SIDECAR
    if not path.is_file():
        raise ValueError(f"{root} is not a baked folder (no {SIDECAR})")
    try:
        sidecar = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not valid JSON ({error})") from None
    if not isinstance(sidecar, dict) or sidecar.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} sidecar")
    if sidecar.get("version") != VERSION:
        raise ValueError(f"{path}: version {sidecar.get('version')!r}, this reliefkit reads "
                         f"version {VERSION}")
    addressing = "wrap" if sidecar["wrap"] else "clamp"
    heights = files.decode(root / sidecar["height_map"]["file"], "unorm16", 1)
    field = HeightField(heights, addressing, name=sidecar.get("source"))
    normal = sidecar["normal_map"]
    normals = io.load_normal_map(root / normal["file"], convention=normal["convention"])
    albedo = None
    if "albedo" in sidecar:
        albedo = io.load_image_rgb(root / sidecar["albedo"]["file"])
    return Baked(root, sidecar, field, normals, albedo)
