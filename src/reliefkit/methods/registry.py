"""The method registry: every method has one name everywhere (module, shader, CLI, results)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from ..materials.field import HeightField
from ..materials.maps import TextureMap
from .hits import Hits, Precompute
from .rays import make_rays

Kind = Literal["seed", "peer", "own", "truth"]
#: what a kernel returns: t, fetches, iterations, converged (flat arrays of N rays), and with the
#: ``silhouettes`` option a fifth, ``hit`` (false where the ray left the relief volume)
KernelResult = tuple[np.ndarray, ...]
#: the option of methods that let a ray leave the relief volume (``reliefkit.methods._silhouette``)
SILHOUETTES = "silhouettes"


@dataclass(frozen=True)
class Param:
    """One documented parameter of a method, with its default and its valid range."""

    name: str
    default: Any
    doc: str
    minimum: float | None = None
    maximum: float | None = None

    @property
    def type(self) -> type:
        return type(self.default)

    def validate(self, value: Any) -> Any:
        """``value`` converted to the parameter's type; a ``ValueError`` when it does not fit."""
        kind = self.type
        if kind is bool:
            if isinstance(value, bool | np.bool_):
                return bool(value)
            if isinstance(value, str) and value.lower() in {"true", "false", "1", "0", "yes", "no"}:
                return value.lower() in {"true", "1", "yes"}
            raise ValueError(f"parameter {self.name!r} must be true or false, got {value!r}")
        try:
            if kind is int:
                number = float(value)
                if not number.is_integer():
                    raise ValueError
                converted: Any = int(number)
            else:
                converted = kind(value)
        except (TypeError, ValueError):
            raise ValueError(
                f"parameter {self.name!r} must be {kind.__name__}, got {value!r}"
            ) from None
        if kind is float and not np.isfinite(converted):
            raise ValueError(f"parameter {self.name!r} must be finite, got {value!r}")
        if self.minimum is not None and converted < self.minimum:
            raise ValueError(f"parameter {self.name!r} must be ≥ {self.minimum:g}, got {value!r}")
        if self.maximum is not None and converted > self.maximum:
            raise ValueError(f"parameter {self.name!r} must be ≤ {self.maximum:g}, got {value!r}")
        return converted


@dataclass(frozen=True)
class Method:
    """A registered displacement method.

    ``kernel(field, rays, prepared, **params)`` returns ``(t, fetches, iterations, converged)``
    for the flat rays; ``prepare(field, **params)``, when given, builds precomputed data once per
    height field and returns ``(data, Precompute)``; ``textures(field, data)`` gives the
    :class:`~reliefkit.materials.maps.TextureMap` s its shader samples besides the height map
    (uploaded by the GL backend, written by ``reliefkit bake``), and ``map_uniforms(field)`` the
    uniforms it reads that the map sets (:func:`map_uniform_values`).
    """

    name: str
    kind: Kind
    summary: str
    reference: str
    params: tuple[Param, ...]
    kernel: Callable[..., KernelResult]
    local: bool = False
    #: the normal used in shading: read from the normal map, or the polygon's own (``flat``)
    shading_normal: Literal["map", "geometric"] = "map"
    prepare: Callable[..., tuple[Any, Precompute]] | None = None
    textures: Callable[[HeightField, Any], tuple[TextureMap, ...]] | None = None
    #: ``map_uniforms(field)``: the uniforms its shader reads that the map sets (not a parameter),
    #: ``{name: value}``; the GL backend sets them and ``reliefkit bake`` writes them
    map_uniforms: Callable[[HeightField], dict[str, float]] | None = None
    #: the ``silhouettes`` option's default on a curved surface (off everywhere when false)
    curved_silhouettes: bool = False

    def defaults(self, *, curved: bool = False) -> dict[str, Any]:
        """The parameters' defaults; on a ``curved`` surface with ``curved_silhouettes``, the
        silhouettes option is on."""
        values = {p.name: p.default for p in self.params}
        if curved and self.curved_silhouettes:
            values[SILHOUETTES] = True
        return values

    def resolve(self, params: Mapping[str, Any], *, curved: bool = False) -> dict[str, Any]:
        """Defaults overridden by ``params``, each validated; unknown names are an error.

        ``silhouettes`` given to a method without the option is an error when true and dropped
        when false (so one setting can be handed to every method of a comparison). ``curved``
        says the rays are those of a curved surface: the defaults are then
        :meth:`defaults` ``(curved=True)``.
        """
        known = {p.name: p for p in self.params}
        if SILHOUETTES in params and SILHOUETTES not in known:
            if Param(SILHOUETTES, False, "").validate(params[SILHOUETTES]):
                if self.kind == "truth":
                    raise ValueError(f"method {self.name!r} does not support silhouettes: it is "
                                     "the ground truth of a flat surface (on a curved one, "
                                     "reliefkit.evaluate.curved traces the truth)")
                raise ValueError(f"method {self.name!r} does not support silhouettes yet")
            params = {k: v for k, v in params.items() if k != SILHOUETTES}
        unknown = sorted(set(params) - set(known))
        if unknown:
            valid = ", ".join(known) or "none"
            raise ValueError(
                f"method {self.name!r} has no parameter {unknown[0]!r} (valid: {valid})"
            )
        resolved = self.defaults(curved=curved)
        for key, value in params.items():
            resolved[key] = known[key].validate(value)
        return resolved


_REGISTRY: dict[str, Method] = {}


def register(method: Method) -> Method:
    """Add ``method`` to the registry; a ``ValueError`` if its name is taken."""
    if method.name in _REGISTRY:
        raise ValueError(f"a method named {method.name!r} is already registered")
    _REGISTRY[method.name] = method
    return method


def get(name: str) -> Method:
    """The registered method called ``name``; a ``ValueError`` listing the valid names."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"unknown method {name!r} (valid: {', '.join(_REGISTRY)})"
        ) from None


def names() -> list[str]:
    """The registered method names, in registration order."""
    return list(_REGISTRY)


_PREPARED: dict[tuple[str, str, tuple[Any, ...]], tuple[Any, Precompute]] = {}


def data_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters precomputed data may depend on: all but ``silhouettes`` (a property of
    the rays, not of the field)."""
    return {k: v for k, v in params.items() if k != SILHOUETTES}


def _key(method: Method, field: HeightField, params: Mapping[str, Any]) -> tuple:
    return (method.name, field.content_hash, tuple(sorted(data_params(params).items())))


def map_uniform_values(method: Method, field: HeightField) -> dict[str, float]:
    """The uniforms ``method``'s shader reads that ``field`` sets (``{}`` for most methods)."""
    return {} if method.map_uniforms is None else dict(method.map_uniforms(field))


def prepared_data(method: Method, field: HeightField,
                  params: dict[str, Any]) -> tuple[Any, Precompute]:
    """``method.prepare(field, **params)``, built once per field content and parameters."""
    if method.prepare is None:
        raise ValueError(f"method {method.name!r} precomputes nothing")
    key = _key(method, field, params)
    if key not in _PREPARED:
        if len(_PREPARED) > 32:
            _PREPARED.clear()
        _PREPARED[key] = method.prepare(field, **data_params(params))
    return _PREPARED[key]


def is_prepared(name: str, field: HeightField, **params: Any) -> bool:
    """Whether :func:`trace` would start at once: the method needs no precomputed data for
    ``field``, or it is built already (in this process)."""
    method = get(name)
    if method.prepare is None:
        return True
    return _key(method, field, method.resolve(params)) in _PREPARED


def prepare(name: str, field: HeightField, **params: Any) -> Precompute | None:
    """Build the data method ``name`` precomputes from ``field`` (cone map, pyramid) now, so
    that a later :func:`trace` only traces; returns its report (None for a method without).

    The data is kept per field and parameters, as :func:`trace` keeps it; the report's
    ``seconds`` is what building (or loading it from the disk cache) took when it was made.
    """
    method = get(name)
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    if method.prepare is None:
        return None
    return prepared_data(method, field, method.resolve(params))[1]


def trace(
    name: str,
    field: HeightField,
    uv: npt.ArrayLike,
    view: npt.ArrayLike,
    *,
    scale: float = 0.1,
    reference: str = "bottom",
    bend: npt.ArrayLike | None = None,
    **params: Any,
) -> Hits:
    """Trace view rays through a relief with the method ``name``.

    Parameters
    ----------
    name : str
        A registered method (see :func:`reliefkit.methods`).
    field : HeightField
        The height field, ``h ∈ [0, 1]``.
    uv : (..., 2) array_like
        Mesh texture coordinates, where each ray meets the polygon (``P0`` with ``bottom``).
    view : (..., 3) or (3,) array_like
        Unit tangent-space vectors toward the eye, ``V_h > 0``.
    scale : float
        Relief depth ``s`` in texture units: the relief surface is ``z = s·h(u, v)``.
    reference : {"bottom", "top", "middle"}
        Where the polygon sits in the relief volume (DESIGN §2).
    bend : (...) array_like, optional
        Per-ray bend ``q`` of a curved reference surface (texture units⁻¹; see
        ``reliefkit.methods._silhouette``), used by methods run with ``silhouettes=True``: the
        ray then enters the volume at ``t_max``, its height is ``t·V_h + q·(t_max − t)²``, and
        a ray that leaves the volume without a crossing is not ``valid``.
    **params
        The method's parameters (``reliefkit.methods.get(name).params``).

    Returns
    -------
    Hits
        Found uv and t with per-ray fetch and iteration counts.

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> field = rk.HeightField(np.full((8, 8), 0.5))
    >>> hits = rk.trace("parallax", field, [0.5, 0.5], [0.0, 0.0, 1.0], scale=0.1)
    >>> round(float(hits.t), 6)
    0.05
    """
    method = get(name)
    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    resolved = method.resolve(params)
    rays = make_rays(uv, view, scale, reference, bend)
    prepared, precompute = (None, None)
    if method.prepare is not None:
        prepared, precompute = prepared_data(method, field, resolved)
    t, fetches, iterations, converged, *rest = method.kernel(field, rays, prepared, **resolved)
    valid = rest[0].astype(bool, copy=True) if rest else np.ones(t.shape, dtype=bool)
    field.fetches += int(fetches.sum())
    uv_found = rays.p0 + t[:, None] * rays.view[:, :2]
    hits = Hits(
        uv=uv_found,
        t=t,
        fetches=fetches.astype(np.int32, copy=False),
        iterations=iterations.astype(np.int32, copy=False),
        converged=converged.astype(bool, copy=False),
        valid=valid,
        method=name,
        precompute=precompute,
    )
    return hits.reshape(rays.shape)
