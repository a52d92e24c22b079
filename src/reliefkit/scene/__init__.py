"""Scenes: a perspective camera, a plane or a cylinder, lights, and per-pixel ray generation.

>>> from reliefkit.scene import make_scene, generate_rays
>>> rays = generate_rays(make_scene(60, 30, width=32, height=24))
>>> rays.uv.shape[1]
2
"""

from __future__ import annotations

from .camera import MAX_PIXELS, MAX_RESOLUTION, Camera, check_resolution
from .lights import DirectionalLight, Light, PointLight
from .rays import PixelRays, generate_rays
from .scene import DEFAULT_AZIMUTH, DEFAULT_VIEW, SURFACES, Scene, default_lights, make_scene
from .surfaces import Cylinder, Plane, Surface, SurfaceHits

__all__ = [
    "DEFAULT_AZIMUTH",
    "DEFAULT_VIEW",
    "MAX_PIXELS",
    "MAX_RESOLUTION",
    "SURFACES",
    "Camera",
    "Cylinder",
    "DirectionalLight",
    "Light",
    "PixelRays",
    "Plane",
    "PointLight",
    "Scene",
    "Surface",
    "SurfaceHits",
    "check_resolution",
    "default_lights",
    "generate_rays",
    "make_scene",
]
