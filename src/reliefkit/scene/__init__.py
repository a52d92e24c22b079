"""Scenes: a perspective camera, a surface (plane, cylinder, sphere, torus or a loaded mesh),
lights, and per-pixel ray generation.

>>> from reliefkit.scene import make_scene, generate_rays
>>> rays = generate_rays(make_scene(60, 30, width=32, height=24))
>>> rays.uv.shape[1]
2
"""

from __future__ import annotations

from .camera import MAX_PIXELS, MAX_RESOLUTION, Camera, check_resolution
from .curved import Sphere, Torus
from .lights import DirectionalLight, Light, PointLight
from .mesh import Mesh, MeshArrays, MeshWarning, load_mesh, mesh_arrays
from .rays import PixelRays, generate_rays
from .scene import (
    DEFAULT_AZIMUTH,
    DEFAULT_VIEW,
    SURFACES,
    Scene,
    Surface,
    builtin_surface,
    default_lights,
    make_scene,
)
from .surfaces import Cylinder, Plane, Projection, SurfaceHits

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
    "Mesh",
    "MeshArrays",
    "MeshWarning",
    "PixelRays",
    "Plane",
    "PointLight",
    "Projection",
    "Scene",
    "Sphere",
    "Surface",
    "SurfaceHits",
    "Torus",
    "builtin_surface",
    "check_resolution",
    "default_lights",
    "generate_rays",
    "load_mesh",
    "make_scene",
    "mesh_arrays",
]
