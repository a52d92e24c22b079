"""``reliefkit web``: a local page that runs the exported three.js modules on the user's maps.

The page (``static/``) is built on three.js from npm: the relief on a plane and on a torus,
orbit controls, a method switch, sliders for the scale and the layer or step counts, the
per-pixel fetch count as a heat map, and the user's own height map by file picker or drag and
drop, baked by the server (:mod:`reliefkit.web.server`) through :func:`reliefkit.bake.bake`.
"""

from __future__ import annotations

from .server import ReliefServer, node_modules

__all__ = ["ReliefServer", "node_modules"]
