"""Sweep grids: methods × parameters × materials × view angles × azimuths × scales × resolutions.

A grid is a :class:`SweepSpec`, built from command-line strings (:func:`spec_from_args`) or a TOML
file (:meth:`SweepSpec.from_toml`); :meth:`SweepSpec.cells` validates it and lists its cells,
each keyed by a hash of everything that determines its result (the results database's unique
key). Value lists are ``"1,2,4"``, inclusive ranges ``"30:85:5"`` or geometric ranges
``"1:128:*2"``; a parameter name ``"a+b"`` ties two parameters to the same values.

References
----------
DESIGN §7 (what is measured).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .. import methods as registry
from ..methods.rays import REFERENCE_PLANES

#: a cell's rays per side beyond this would not fit a results row's maps comfortably
MAX_RESOLUTION = 2048

# --- parsing ----------------------------------------------------------------------------------


def parse_values(text: Any, *, what: str = "value") -> list[Any]:
    """A list of values from ``"1,2,3"``, ``"30:85:5"`` (inclusive) or ``"1:128:*2"``.

    Non-string input (a number, a list from TOML) is taken as it is; ranges give floats, or ints
    when all three bounds are integers.
    """
    if isinstance(text, list | tuple):
        out: list[Any] = []
        for item in text:
            out.extend(parse_values(item, what=what) if isinstance(item, str) else [item])
        return out
    if not isinstance(text, str):
        return [text]
    values: list[Any] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            raise ValueError(f"empty item in the {what} list {text!r}")
        if ":" in part:
            values.extend(_parse_range(part, what))
        else:
            values.append(_number_or_text(part))
    return values


def _number_or_text(part: str) -> Any:
    for kind in (int, float):
        try:
            return kind(part)
        except ValueError:
            pass
    return part


def _parse_range(part: str, what: str) -> list[Any]:
    pieces = part.split(":")
    if len(pieces) != 3:
        raise ValueError(f"bad {what} range {part!r}: write start:stop:step or start:stop:*factor")
    start_s, stop_s, step_s = (p.strip() for p in pieces)
    geometric = step_s.startswith("*")
    try:
        start, stop = float(start_s), float(stop_s)
        step = float(step_s[1:] if geometric else step_s)
    except ValueError:
        raise ValueError(f"bad {what} range {part!r}: its bounds must be numbers") from None
    if not all(math.isfinite(x) for x in (start, stop, step)):
        raise ValueError(f"bad {what} range {part!r}: bounds must be finite")
    if stop < start:
        raise ValueError(f"bad {what} range {part!r}: stop is below start")
    integral = all(x.is_integer() for x in (start, stop, step))
    values: list[float] = []
    if geometric:
        if step <= 1.0 or start <= 0.0:
            raise ValueError(f"bad {what} range {part!r}: need start > 0 and factor > 1")
        x = start
        while x <= stop * (1 + 1e-12):
            values.append(x)
            x *= step
    else:
        if step <= 0.0:
            raise ValueError(f"bad {what} range {part!r}: the step must be positive")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > 100_000:
            raise ValueError(f"bad {what} range {part!r}: {count} values is too many")
        values = [start + i * step for i in range(count)]
    return [round(x) if integral else round(x, 12) for x in values]


@dataclass(frozen=True)
class MethodGrid:
    """One method and the grid of its parameters (each name → the values it takes).

    A name ``"a+b"`` ties parameters ``a`` and ``b`` to the same value (e.g. a fixed layer count
    ``n_min+n_max``), instead of taking all their combinations.
    """

    name: str
    params: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    @classmethod
    def parse(cls, text: str) -> MethodGrid:
        """``"pom n_min+n_max=1:128:*2 other=0.5"``: a name, then ``key=values`` words."""
        words = text.split()
        if not words:
            raise ValueError("empty method specification")
        params = []
        for word in words[1:]:
            key, sep, values = word.partition("=")
            if not sep or not key or not values:
                raise ValueError(f"bad parameter {word!r} for method {words[0]!r}: "
                                 "write name=values")
            params.append((key, tuple(parse_values(values, what=f"{key} value"))))
        return cls(words[0], tuple(params))

    def settings(self) -> list[dict[str, Any]]:
        """Every parameter combination, each resolved against the method's defaults."""
        method = registry.get(self.name)  # a ValueError listing the valid methods
        axes = []
        for key, values in self.params:
            if not values:
                raise ValueError(f"empty grid: parameter {key!r} of {self.name!r} has no values")
            names = key.split("+")
            axes.append([{n: v for n in names} for v in values])
        out = []
        for combo in itertools.product(*axes):
            merged: dict[str, Any] = {}
            for part in combo:
                merged.update(part)
            out.append(method.resolve(merged))
        return out


@dataclass(frozen=True)
class Cell:
    """One measurement: a method with resolved parameters at one point of the grid."""

    method: str
    params: tuple[tuple[str, Any], ...]
    material: str
    size: int | None
    theta: float
    phi: float
    scale: float
    reference: str
    resolution: int
    images: bool = False

    @property
    def key(self) -> str:
        """A hash of everything that determines the result (the database's unique key)."""
        payload = json.dumps(asdict(self), sort_keys=True, default=str)
        return hashlib.sha256(payload.encode()).hexdigest()[:32]

    @property
    def params_json(self) -> str:
        return json.dumps(dict(self.params), sort_keys=True)

    @property
    def label(self) -> str:
        params = " ".join(f"{k}={v}" for k, v in self.params)
        return f"{self.method}[{params}] {self.material} θ={self.theta:g} s={self.scale:g}"


@dataclass
class SweepSpec:
    """The grid of a sweep. Every list must be non-empty; see the module docstring."""

    methods: list[MethodGrid]
    materials: list[str]
    thetas: list[float]
    phis: list[float] = field(default_factory=lambda: [30.0])
    #: relief depths; empty: each material's own ``default_scale``
    scales: list[float] = field(default_factory=list)
    references: list[str] = field(default_factory=lambda: ["bottom"])
    resolutions: list[int] = field(default_factory=lambda: [128])
    size: int | None = None
    images: bool = True

    def __post_init__(self) -> None:
        # an old built-in name is translated once, here, not in every worker
        self.materials = [_canonical_material(m) for m in self.materials]

    def validate(self) -> None:
        """A ``ValueError`` naming the first problem: unknown names, empty axes, bad ranges."""
        for name, axis in (("methods", self.methods), ("materials", self.materials),
                           ("view angles", self.thetas), ("azimuths", self.phis),
                           ("reference planes", self.references),
                           ("resolutions", self.resolutions)):
            if not axis:
                raise ValueError(f"empty grid: no {name}")
        for grid in self.methods:
            grid.settings()
        for theta in self.thetas:
            if not isinstance(theta, int | float) or not 0.0 <= theta < 90.0:
                raise ValueError(f"view angle θ must be a number in [0, 90), got {theta!r}")
        for phi in self.phis:
            if not isinstance(phi, int | float) or not math.isfinite(phi):
                raise ValueError(f"azimuth φ must be a finite number, got {phi!r}")
        for scale in self.scales:
            if not isinstance(scale, int | float) or not (math.isfinite(scale) and scale > 0):
                raise ValueError(f"scale must be a positive number, got {scale!r}")
        for reference in self.references:
            if reference not in REFERENCE_PLANES:
                raise ValueError(f"unknown reference plane {reference!r} "
                                 f"(valid: {', '.join(REFERENCE_PLANES)})")
        for resolution in self.resolutions:
            if not isinstance(resolution, int) or not 1 <= resolution <= MAX_RESOLUTION:
                raise ValueError(f"resolution must be an integer in [1, {MAX_RESOLUTION}], "
                                 f"got {resolution!r}")
        if self.images and min(self.resolutions) < 8:
            raise ValueError(f"image metrics need images of at least 8×8 pixels, got resolution "
                             f"{min(self.resolutions)} (or measure rays only: --no-images)")
        if self.size is not None and (not isinstance(self.size, int) or self.size < 2):
            raise ValueError(f"material size must be an integer ≥ 2, got {self.size!r}")
        for material in self.materials:
            check_material(material)

    def cells(self) -> list[Cell]:
        """Every cell of the grid, validated, without duplicates, grouped so neighbours share
        the same ``exact`` reference (a worker computes it once)."""
        self.validate()
        out: dict[str, Cell] = {}
        for material in self.materials:
            scales = self.scales or [material_scale(material)]
            for scale, theta, phi, resolution, reference, grid in itertools.product(
                    scales, self.thetas, self.phis, self.resolutions, self.references,
                    self.methods):
                for params in grid.settings():
                    cell = Cell(grid.name, tuple(sorted(params.items())), material, self.size,
                                float(theta), float(phi), float(scale), reference,
                                int(resolution), self.images)
                    out.setdefault(cell.key, cell)
        return list(out.values())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able form (stored with each run, shown in the report)."""
        return {
            "methods": [{"name": g.name, "params": {k: list(v) for k, v in g.params}}
                        for g in self.methods],
            "materials": self.materials, "theta": self.thetas, "phi": self.phis,
            "scale": self.scales or "each material's own", "reference": self.references,
            "resolution": self.resolutions, "size": self.size, "images": self.images,
        }

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> SweepSpec:
        """A spec from a TOML table (see the module docstring)."""
        known = {"method", "methods", "materials", "theta", "phi", "scale", "reference",
                 "resolution", "size", "images"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown sweep setting {unknown[0]!r} "
                             f"(valid: {', '.join(sorted(known))})")
        grids = []
        for entry in list(data.get("method", [])) + list(data.get("methods", [])):
            if isinstance(entry, str):
                grids.append(MethodGrid.parse(entry))
                continue
            if not isinstance(entry, Mapping) or "name" not in entry:
                raise ValueError(f"a method entry needs a name, got {entry!r}")
            params = entry.get("params", {})
            if not isinstance(params, Mapping):
                raise ValueError(f"params of method {entry['name']!r} must be a table")
            grids.append(MethodGrid(str(entry["name"]), tuple(
                (k, tuple(parse_values(v, what=f"{k} value"))) for k, v in params.items())))
        size = data.get("size")
        return cls(
            methods=grids,
            materials=_names(data.get("materials", [])),
            thetas=parse_values(data.get("theta", []), what="view angle"),
            phis=parse_values(data.get("phi", [30.0]), what="azimuth"),
            scales=parse_values(data.get("scale", []), what="scale"),
            references=_names(data.get("reference", ["bottom"])),
            resolutions=parse_values(data.get("resolution", [128]), what="resolution"),
            size=size,
            images=bool(data.get("images", True)),
        )

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> SweepSpec:
        """A spec from a TOML file (its top level, or its ``[sweep]`` table)."""
        try:
            with open(path, "rb") as handle:
                data = tomllib.load(handle)
        except tomllib.TOMLDecodeError as error:
            raise ValueError(f"{path}: not valid TOML ({error})") from None
        return cls.from_mapping(data.get("sweep", data))


def _names(items: Any) -> list[str]:
    """Names (materials, reference planes) from a comma-separated string or a list of them;
    never parsed as ranges, since a path may hold a colon."""
    if isinstance(items, str):
        items = [items]
    out = []
    for item in items:
        out.extend(p.strip() for p in str(item).split(",") if p.strip())
    return out



def _canonical_material(material: str) -> str:
    from .. import materials

    if not Path(material).exists() and materials.is_builtin(material):
        return materials.canonical(material)
    return material


def material_scale(material: str) -> float:
    """The relief depth a material is meant for: a built-in's own, a file's default."""
    from .. import materials

    if not Path(material).exists() and materials.is_builtin(material):
        return materials.builtin_scale(material)
    return materials.io.FILE_SCALE


def check_material(material: str) -> None:
    """A ``ValueError`` unless ``material`` is a built-in name or an existing file or folder."""
    from .. import materials

    if Path(material).exists():
        return
    names = list(materials.names())
    if not materials.is_builtin(material):
        raise ValueError(f"unknown material {material!r} (valid: {', '.join(names)}, "
                         "or a height-map file or material folder)")


def spec_from_args(*, methods: Sequence[str], materials: Sequence[str], theta: Sequence[str],
                   phi: Sequence[str] = (), scale: Sequence[str] = (),
                   reference: Sequence[str] = (), resolution: Sequence[str] = (),
                   size: int | None = None, images: bool = True) -> SweepSpec:
    """A spec from command-line strings (each option may be repeated and hold lists/ranges)."""

    def values(items: Sequence[str], what: str, default: list[Any]) -> list[Any]:
        out: list[Any] = []
        for item in items:
            out.extend(parse_values(item, what=what))
        return out if items else default

    return SweepSpec(
        methods=[MethodGrid.parse(m) for m in methods],
        materials=_names(materials),
        thetas=values(theta, "view angle", []),
        phis=values(phi, "azimuth", [30.0]),
        scales=values(scale, "scale", []),
        references=_names(reference) if reference else ["bottom"],
        resolutions=values(resolution, "resolution", [128]),
        size=size,
        images=images,
    )
