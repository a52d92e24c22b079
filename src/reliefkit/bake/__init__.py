"""Baking: the files an engine loads to run a method, written from one height map, and read back.

:func:`bake` writes a folder: the height map (16-bit PNG), the normal map (8-bit RGB PNG,
OpenGL or DirectX convention), the albedo, every texture each chosen method declares
(:class:`~reliefkit.materials.maps.TextureMap`: cone maps, max-mip chains, … as 8/16-bit PNG or
OpenEXR, one file per level) and a JSON sidecar that names each file with its uniform, encoding,
channels, decode, filtering, mips, rounding and upload, beside the scale, the conventions and each
method's parameters. :func:`load` reads such a folder back into a
:class:`~reliefkit.HeightField` and the maps, so a test (or a user) can trace the very texels an
engine samples. Both work from the TextureMap description alone: a method with new maps is baked
and loaded with no change here.

Examples
--------
>>> import numpy as np, tempfile, pathlib, reliefkit as rk
>>> from reliefkit.bake import bake, load
>>> field = rk.HeightField(np.random.default_rng(1).random((8, 8)))
>>> baked = load(bake(field, pathlib.Path(tempfile.mkdtemp()) / "out", methods=["pom"],
...                   scale=0.1))
>>> baked.methods(), baked.scale
(['pom'], 0.1)
"""

from __future__ import annotations

from .loader import Baked, load
from .writer import SIDECAR, bake, conventions, shader_methods, steps

__all__ = ["SIDECAR", "Baked", "bake", "conventions", "load", "shader_methods", "steps"]
