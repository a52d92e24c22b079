"""Height fields, their sampling and normal maps, procedural generators and built-in materials."""

from __future__ import annotations

from . import generators, io, normals
from .builtin import (
    ALIASES,
    DEFAULT,
    builtin,
    builtin_scale,
    canonical,
    describe,
    is_builtin,
    names,
)
from .field import ADDRESSING, HeightField
from .io import load_height, load_image_rgb, load_material, load_normal_map, save_height
from .material import Material
from .normals import decode_normal_map, encode_normal_map, normal_map

__all__ = ["ADDRESSING", "ALIASES", "DEFAULT", "HeightField", "Material", "builtin",
           "builtin_scale", "canonical", "decode_normal_map", "describe", "encode_normal_map",
           "generators", "io", "is_builtin", "load_height", "load_image_rgb", "load_material",
           "load_normal_map", "names", "normal_map", "normals", "save_height"]
