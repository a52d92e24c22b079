"""The paper's shading: Blinn's model with Lambert diffuse reflection.

    I = albedo · ( I_a·k_a + Σ_i I_li · ( k_d·max(0, N·L_i) + k_s·max(0, N·H_i)^n ) )

with N the unit normal read bilinearly from the normal map at the found uv (or the polygon's own
normal for methods whose ``shading_normal`` is ``"geometric"``), ``H_i = normalize(L_i + V)``, and
the whole sum multiplied by the albedo read at the found uv (DESIGN §6). Each light's term is
scaled by its self-shadowing visibility in [0, 1]; a light below the polygon (``L_h ≤ 0``)
contributes nothing, and no highlight is drawn where ``N·L ≤ 0``.

References
----------
The paper (``docs/paper.md``), §normal mapping, the Blinn formula. Blinn, J. F. (1977).
Models of light reflection for computer synthesized pictures. SIGGRAPH '77.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._numba import frozen, kernel, prange
from .texture import bilinear_rgb


@dataclass(frozen=True)
class BlinnPhong:
    """Coefficients of the paper's Blinn model.

    Parameters
    ----------
    ambient : (3,) float
        Ambient intensity ``I_a`` (linear RGB).
    ka, kd, ks : float
        Ambient, diffuse and specular reflection coefficients, each in [0, 1].
    shininess : float
        The specular exponent ``n`` (> 0).
    """

    ambient: tuple[float, float, float] = (0.12, 0.12, 0.13)
    ka: float = 1.0
    kd: float = 0.85
    ks: float = 0.15
    shininess: float = 32.0

    def __post_init__(self) -> None:
        ambient = np.asarray(self.ambient, dtype=np.float64)
        if ambient.shape != (3,) or not np.all(np.isfinite(ambient)) or np.any(ambient < 0):
            raise ValueError(f"ambient must be three non-negative numbers, got {self.ambient!r}")
        object.__setattr__(self, "ambient", tuple(float(x) for x in ambient))
        for name in ("ka", "kd", "ks"):
            value = float(getattr(self, name))
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if not np.isfinite(self.shininess) or self.shininess <= 0.0:
            raise ValueError(f"shininess must be positive, got {self.shininess!r}")
        object.__setattr__(self, "shininess", float(self.shininess))


@kernel
def _shade(normals, albedo, wrap, geometric, u, v, view, light, radiance, visibility,
           ambient, ka, kd, ks, shininess, out):
    n_lights = light.shape[1]
    for k in prange(u.shape[0]):
        normal = np.empty(3)
        colour = np.empty(3)
        if geometric:
            normal[0] = 0.0
            normal[1] = 0.0
            normal[2] = 1.0
        else:
            bilinear_rgb(normals, wrap, u[k], v[k], normal)
            # bilinear filtering shortens unit vectors; the model needs a unit N
            length = math.sqrt(normal[0] ** 2 + normal[1] ** 2 + normal[2] ** 2)
            if length > 0.0:
                for c in range(3):
                    normal[c] /= length
            else:
                normal[0] = 0.0
                normal[1] = 0.0
                normal[2] = 1.0
        bilinear_rgb(albedo, wrap, u[k], v[k], colour)
        total0 = ambient[0] * ka
        total1 = ambient[1] * ka
        total2 = ambient[2] * ka
        for i in range(n_lights):
            lu = light[k, i, 0]
            lv = light[k, i, 1]
            lh = light[k, i, 2]
            if lh <= 0.0 or visibility[k, i] <= 0.0:
                continue
            n_dot_l = normal[0] * lu + normal[1] * lv + normal[2] * lh
            if n_dot_l <= 0.0:
                continue
            hu = lu + view[k, 0]
            hv = lv + view[k, 1]
            hh = lh + view[k, 2]
            h_len = math.sqrt(hu * hu + hv * hv + hh * hh)
            n_dot_h = 0.0
            if h_len > 0.0:
                n_dot_h = max(0.0, (normal[0] * hu + normal[1] * hv + normal[2] * hh) / h_len)
            term = (kd * n_dot_l + ks * n_dot_h**shininess) * visibility[k, i]
            total0 += radiance[k, i, 0] * term
            total1 += radiance[k, i, 1] * term
            total2 += radiance[k, i, 2] * term
        out[k, 0] = colour[0] * total0
        out[k, 1] = colour[1] * total1
        out[k, 2] = colour[2] * total2


def shade(
    uv: np.ndarray,
    view: np.ndarray,
    light: np.ndarray,
    radiance: np.ndarray,
    *,
    albedo: np.ndarray,
    normals: np.ndarray | None,
    wrap: bool = True,
    visibility: np.ndarray | None = None,
    model: BlinnPhong | None = None,
) -> np.ndarray:
    """Shade N hits with the paper's Blinn model.

    Parameters
    ----------
    uv : (N, 2) float
        Found texture coordinates (where albedo and N are read).
    view : (N, 3) float
        Unit tangent-space vectors toward the eye.
    light, radiance : (N, L, 3) float
        Unit tangent-space vectors toward each light, and each light's RGB radiance.
    albedo : (H, W, 3) float
        Linear RGB albedo texture.
    normals : (H, W, 3) float or None
        Tangent-space normal map (OpenGL convention); None shades with the geometric normal.
    wrap : bool
        Texture addressing (repeat or clamp), the material's.
    visibility : (N, L) float, optional
        Self-shadowing visibility of each light (default: 1).
    model : BlinnPhong, optional
        Coefficients (default :class:`BlinnPhong`).

    Returns
    -------
    (N, 3) float64
        Linear RGB.
    """
    model = BlinnPhong() if model is None else model
    uv = np.ascontiguousarray(uv, dtype=np.float64).reshape(-1, 2)
    n = uv.shape[0]
    light = np.ascontiguousarray(light, dtype=np.float64).reshape(n, -1, 3)
    radiance = np.ascontiguousarray(radiance, dtype=np.float64).reshape(light.shape)
    if visibility is None:
        visibility = np.ones(light.shape[:2])
    visibility = np.ascontiguousarray(visibility, dtype=np.float64).reshape(light.shape[:2])
    geometric = normals is None
    normal_texture = np.zeros((1, 1, 3), dtype=np.float32) if geometric else \
        np.ascontiguousarray(normals, dtype=np.float32)
    albedo = np.ascontiguousarray(albedo, dtype=np.float32)
    if albedo.ndim != 3 or albedo.shape[2] != 3:
        raise ValueError(f"albedo must have shape (H, W, 3), got {albedo.shape}")
    if normal_texture.ndim != 3 or normal_texture.shape[2] != 3:
        raise ValueError(f"a normal map must have shape (H, W, 3), got {normal_texture.shape}")
    out = np.empty((n, 3))
    _shade(frozen(normal_texture), frozen(albedo), bool(wrap), geometric, frozen(uv[:, 0]),
           frozen(uv[:, 1]), frozen(np.asarray(view, dtype=np.float64)), frozen(light),
           frozen(radiance), frozen(visibility), frozen(np.asarray(model.ambient, np.float64)),
           model.ka, model.kd, model.ks, model.shininess, out)
    return out
