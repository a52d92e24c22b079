"""The scene: a camera, a surface, lights, the shading coefficients and a background colour."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..shading.blinn import BlinnPhong
from .camera import Camera
from .curved import Sphere, Torus
from .lights import DirectionalLight, Light, PointLight
from .surfaces import Cylinder, Plane

#: the built-in surfaces by name (a loaded mesh is a :class:`reliefkit.scene.mesh.Mesh`)
SURFACES: tuple[str, ...] = ("plane", "cylinder", "sphere", "torus")
#: the view angle θ (degrees from the normal) every command starts from: oblique enough for the
#: methods to differ, not yet grazing
DEFAULT_VIEW = 60.0
#: the view azimuth φ (degrees) every command starts from
DEFAULT_AZIMUTH = 30.0


def _surface_types() -> tuple[type, ...]:
    from .mesh import Mesh

    return (Plane, Cylinder, Sphere, Torus, Mesh)


Surface = Plane | Cylinder | Sphere | Torus


def default_lights() -> tuple[Light, ...]:
    """A warm key light at 50° from the normal and a dim cool fill from the other side."""
    return (
        DirectionalLight.from_angles(50.0, 135.0, color=(1.0, 0.96, 0.9), intensity=1.0),
        DirectionalLight.from_angles(70.0, -60.0, color=(0.6, 0.7, 1.0), intensity=0.25),
    )


@dataclass(frozen=True)
class Scene:
    """What is rendered: ``camera`` looking at ``surface`` lit by ``lights``.

    Parameters
    ----------
    camera : Camera
    surface : Plane, Cylinder, Sphere, Torus or Mesh
    lights : sequence of DirectionalLight or PointLight
        At least one.
    shading : BlinnPhong
        The paper's Blinn model coefficients (k_a, k_d, k_s, n and the ambient intensity).
    background : (3,) float
        Linear RGB of pixels the surface does not cover (or whose hit was cut).
    """

    camera: Camera
    surface: Surface = field(default_factory=Plane)
    lights: tuple[Light, ...] = field(default_factory=default_lights)
    shading: BlinnPhong = field(default_factory=BlinnPhong)
    background: tuple[float, float, float] = (0.03, 0.03, 0.035)

    def __post_init__(self) -> None:
        if not isinstance(self.camera, Camera):
            raise ValueError(f"camera must be a reliefkit.scene.Camera, got {self.camera!r}")
        if not isinstance(self.surface, _surface_types()):
            raise ValueError(f"surface must be a Plane, Cylinder, Sphere, Torus or Mesh, got "
                             f"{type(self.surface).__name__}")
        lights = tuple(self.lights)
        if not lights or not all(isinstance(x, DirectionalLight | PointLight) for x in lights):
            raise ValueError("a scene needs at least one DirectionalLight or PointLight")
        object.__setattr__(self, "lights", lights)
        colour = np.asarray(self.background, dtype=np.float64)
        if colour.shape != (3,) or not np.all(np.isfinite(colour)):
            raise ValueError(f"background must be three numbers, got {self.background!r}")
        object.__setattr__(self, "background", tuple(float(x) for x in colour))


def make_scene(
    view: float = DEFAULT_VIEW,
    azimuth: float = DEFAULT_AZIMUTH,
    *,
    width: int = 320,
    height: int = 240,
    surface: str | Surface = "plane",
    distance: float | None = None,
    fov: float = 40.0,
    tiling: float | None = None,
    borders: bool = False,
    lights: npt.ArrayLike | tuple[Light, ...] | None = None,
    shading: BlinnPhong | None = None,
) -> Scene:
    """The standard scene the command line and the reports use, by view angle and azimuth.

    Parameters
    ----------
    view : float
        Angle θ of the eye from the surface normal at the image centre, degrees in [0, 90).
    azimuth : float
        Azimuth φ of the eye, degrees (DESIGN §2's V(θ, φ) at the image centre).
    width, height : int
        Resolution.
    surface : {"plane", "cylinder", "sphere", "torus"} or a surface
        A 4 × 4 plane with one texture per world unit, a cylinder of radius 0.5, a sphere of
        radius 0.5, a torus with a tube of radius 0.25, or a loaded mesh
        (:func:`reliefkit.scene.load_mesh`). The camera looks at the plane's centre, the top of
        the cylinder, and the centre of the others.
    distance : float, optional
        Eye to target (default 1.6 for the plane, 2.2 for the cylinder and the sphere, 3.2 for
        the torus: 4 times its outer radius, 4.4 times a mesh's bounding radius; the sphere,
        the torus and a mesh then fit in the image).
    fov : float
        Vertical field of view, degrees.
    tiling : float, optional
        Texture repeats across the plane (default 4), around the cylinder (2), the sphere's
        equator (4) or the torus's axis (8; half as many around its tube).
    borders : bool
        Cut hits that leave the surface (silhouettes) instead of tiling past its edges.
    lights : tuple of lights, optional
        Default: :func:`default_lights`.
    shading : BlinnPhong, optional

    Examples
    --------
    >>> scene = make_scene(75, 30, width=64, height=48)
    >>> scene.camera.shape
    (48, 64)
    """
    if isinstance(surface, str):
        surface = builtin_surface(surface, tiling=tiling, borders=borders)
    target = (0.0, 0.0, 0.0)
    if isinstance(surface, Plane):
        target = (surface.center[0], surface.center[1], surface.elevation)
        default_distance = 1.6
    elif isinstance(surface, Cylinder):
        target = (0.0, 0.0, surface.radius)
        default_distance = 2.2
    elif isinstance(surface, Sphere):
        default_distance = 4.4 * surface.radius
    elif isinstance(surface, Torus):
        default_distance = 4.0 * surface.bounding_radius
    else:
        target = tuple(surface.center)
        default_distance = 4.4 * surface.bounding_radius
    if distance is None:
        distance = default_distance
    camera = Camera.orbit(view, azimuth, distance, target=target, fov=fov, width=width,
                          height=height)
    return Scene(
        camera=camera,
        surface=surface,
        lights=default_lights() if lights is None else tuple(lights),
        shading=BlinnPhong() if shading is None else shading,
    )


def builtin_surface(name: str, *, tiling: float | None = None, borders: bool = False) -> Surface:
    """The built-in surface ``name`` (one of :data:`SURFACES`) with its default size."""
    if name == "plane":
        return Plane(size=4.0, tiling=4.0 if tiling is None else tiling, tiles=not borders)
    if name == "cylinder":
        return Cylinder(radius=0.5, length=2.0, tiling=2.0 if tiling is None else tiling,
                        tiles=not borders)
    if name == "sphere":
        return Sphere(radius=0.5, tiling=4.0 if tiling is None else tiling)
    if name == "torus":
        repeats = 8.0 if tiling is None else tiling
        return Torus(tube=0.25, tiling=repeats, tube_tiling=repeats / 2.0)
    raise ValueError(f"unknown surface {name!r} (valid: {', '.join(SURFACES)}, or a mesh file)")
