"""What a method builds from a height field before tracing, reported apart from its fetches."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Precompute:
    """Data a method built from the height field before tracing (reported apart from fetches).

    Attributes
    ----------
    name : str
        What was built (``"conservative cone map"``).
    seconds : float
        Wall time of the build (or of the load, when ``cached``).
    nbytes : int
        Bytes as the method's textures hold them (what an engine's memory holds).
    cached : bool
        Loaded from a cache rather than built.
    """

    name: str
    seconds: float
    nbytes: int
    cached: bool = False
