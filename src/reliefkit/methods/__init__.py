"""Displacement methods, one module each, registered by name; ``exact`` is the ground truth.

``reliefkit.methods()`` (this module is callable) lists the registered names.
"""

from __future__ import annotations

import sys
import types

from . import registry
from .hits import Hits, Precompute
from .rays import REFERENCE_PLANES, Rays, make_rays, view_vector
from .registry import (Method, Param, get, is_prepared, map_uniform_values, names, prepare,
                       register, trace)

# The explicit list of method modules, in the order of DESIGN §4; each registers itself on import.
from . import flat
from . import normal
from . import parallax
from . import offset_limiting
from . import angle_offset
from . import iterative
from . import steep
from . import pom
from . import relief
from . import secant
from . import cone
from . import qdm
from . import maxmip
from . import iterative_robust
from . import exact


class _CallableModule(types.ModuleType):
    def __call__(self) -> list[str]:
        """The registered method names."""
        return names()


sys.modules[__name__].__class__ = _CallableModule

__all__ = [
    "REFERENCE_PLANES",
    "Hits",
    "Method",
    "Param",
    "Precompute",
    "Rays",
    "get",
    "is_prepared",
    "make_rays",
    "map_uniform_values",
    "names",
    "prepare",
    "register",
    "registry",
    "trace",
    "view_vector",
]
