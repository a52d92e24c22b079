"""Textures a method's shader reads: the height map and the maps its method declares."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..materials.field import HeightField
from ..materials.maps import TextureMap
from ..methods.hits import Precompute
from ..methods.registry import Method, prepared_data
from . import gl_context


def method_textures(method: Method, field: HeightField, resolved: dict[str, Any],
                    height_format: str = "r32f", maps: Sequence[TextureMap] | None = None,
                    ) -> tuple[dict[str, Any], Precompute | None]:
    """``{sampler uniform: texture}`` for ``method`` on ``field``, and its precompute record.

    Besides the height map, every :class:`~reliefkit.materials.maps.TextureMap` the method
    declares (``Method.textures``) is uploaded as its encoding says; ``maps`` (e.g. read back
    from a bake) are uploaded instead when given. The caller releases the textures.
    """
    textures = {"rk_height_map": gl_context.height_texture(field, height_format)}
    precompute = None
    if maps is not None:
        for spec in maps:
            textures[spec.uniform] = gl_context.map_texture(spec)
    elif method.prepare is not None:
        data, precompute = prepared_data(method, field, resolved)
        if method.textures is None:
            raise ValueError(f"the gl backend has no texture layout for {method.name!r}'s "
                             "precomputed data")
        for spec in method.textures(field, data):
            textures[spec.uniform] = gl_context.map_texture(spec)
    return textures, precompute
