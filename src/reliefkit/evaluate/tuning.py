"""What ``reliefkit tune`` measures and picks: bands of view angles, method settings, a
setting's summary over a band, each band's pick and the whole tuning (:mod:`.tune` searches).

A setting's cost over a band is the mean over the band's measured angles of its block-max
fetches (the mean over 8×4 blocks of each block's maximum: what a SIMD group pays, DESIGN §2);
its error is its worst angle's: a setting *meets* the target in a band when its share of rays
more than the error budget off ``exact`` is at most the accepted share at every angle.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import methods as registry
from .cost import Cost
from .fronts import Front

#: the cuts between the default bands inside a range ``A:B``, degrees
BAND_CUTS: tuple[float, ...] = (30.0, 60.0, 75.0)
#: the steepest view angle accepted (V_h = cos 89° ≈ 0.017: rays 57 times the relief's depth)
MAX_ANGLE = 89.0


@dataclass(frozen=True)
class Band:
    """View angles ``low``…``high`` (degrees) and the angles they are measured at."""

    low: float
    high: float
    angles: tuple[float, ...]

    @classmethod
    def between(cls, low: float, high: float) -> Band:
        """The band ``low``…``high`` measured at both edges and in the middle."""
        if low == high:
            return cls(low, high, (low,))
        return cls(low, high, (low, (low + high) / 2, high))

    @property
    def label(self) -> str:
        return f"{self.low:g}°" if self.low == self.high else f"{self.low:g}–{self.high:g}°"


def parse_bands(text: str) -> tuple[Band, ...]:
    """The bands of an ``--angles`` value: ``A:B`` is the range A…B cut at :data:`BAND_CUTS`
    inside it, ``A:B:C…`` gives the band edges, ``A`` one angle. ``ValueError`` otherwise.

    Examples
    --------
    >>> [b.label for b in parse_bands("0:85")]
    ['0–30°', '30–60°', '60–75°', '75–85°']
    >>> [b.label for b in parse_bands("40:70:80")]
    ['40–70°', '70–80°']
    """
    usage = ("angles are A:B (a range, cut into bands at 30, 60 and 75), A:B:C... (the band "
             "edges) or A, in degrees")
    try:
        edges = [float(part) for part in str(text).split(":")]
    except ValueError:
        raise ValueError(f"{usage}; got {text!r}") from None
    if not all(math.isfinite(e) and 0.0 <= e <= MAX_ANGLE for e in edges):
        raise ValueError(f"view angles must lie in [0, {MAX_ANGLE:g}] degrees; got {text!r}")
    if any(b <= a for a, b in itertools.pairwise(edges)):
        raise ValueError(f"{usage}, increasing; got {text!r}")
    if len(edges) == 1:
        return (Band.between(edges[0], edges[0]),)
    if len(edges) == 2:
        low, high = edges
        edges = [low, *(c for c in BAND_CUTS if low < c < high), high]
    return tuple(Band.between(a, b) for a, b in itertools.pairwise(edges))


@dataclass(frozen=True, order=True)
class Setting:
    """One method with the parameters it is measured at (the rest at their defaults)."""

    method: str
    values: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def of(cls, method: str, params: Mapping[str, Any]) -> Setting:
        return cls(method, tuple(sorted(params.items())))

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.values)

    @property
    def adaptive(self) -> bool:
        return "n_min" in self.params

    def label(self) -> str:
        """``layers=24``, ``n_min=4 n_max=38`` (an adaptive count), ``budget=1``, or ``—``."""
        params = self.params
        if self.adaptive:
            return f"n_min={params['n_min']} n_max={params['n_max']}"
        return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in self.values) or "—"


@dataclass(frozen=True)
class Summary:
    """One setting over a band's angles: its worst share and error, its mean cost."""

    setting: Setting
    angles: tuple[float, ...]
    costs: tuple[Cost, ...]  # one per angle

    @property
    def method(self) -> str:
        return self.setting.method

    @property
    def label(self) -> str:
        return f"{self.method} {self.setting.label()}".removesuffix(" —")

    @property
    def share_worst(self) -> float:
        return max(c.share_over for c in self.costs)

    @property
    def error_p95_worst(self) -> float:
        return max(c.error_p95 for c in self.costs)

    @property
    def fetches_mean(self) -> float:
        return float(np.mean([c.fetches_mean for c in self.costs]))

    @property
    def block_max(self) -> float:
        """Block-max fetches (mean over 8×4 blocks of each block's maximum), mean over angles."""
        return float(np.mean([c.fetches_block_max for c in self.costs]))

    @property
    def block_max_worst(self) -> float:
        return max(c.fetches_block_max for c in self.costs)

    @property
    def fetches_max(self) -> int:
        return max(c.fetches_max for c in self.costs)

    def key(self) -> tuple:
        """The order of cheapness: block-max fetches, then mean fetches, then the share; at
        equal cost a fixed count before an adaptive pair (it reads more simply)."""
        return (self.block_max, self.fetches_mean, self.share_worst, self.setting.adaptive,
                self.setting)

    def as_cost(self) -> Cost:
        """This summary as one :class:`Cost` (worst share and error, mean costs)."""
        return Cost(self.method, self.setting.params, self.share_worst, self.error_p95_worst,
                    self.fetches_mean, self.block_max, self.fetches_max)

    def as_dict(self, *, per_angle: bool = True) -> dict[str, Any]:
        out: dict[str, Any] = {
            "method": self.method, "params": self.setting.params,
            "setting": self.setting.label(), "share_over_worst": self.share_worst,
            "error_p95_worst": self.error_p95_worst, "fetches_mean": self.fetches_mean,
            "block_max": self.block_max, "block_max_worst": self.block_max_worst,
            "fetches_max": self.fetches_max}
        if per_angle:
            out["per_angle"] = [{"theta": a, "share_over": c.share_over, "error_p95": c.error_p95,
                                 "fetches_mean": c.fetches_mean, "block_max": c.fetches_block_max,
                                 "fetches_max": c.fetches_max}
                                for a, c in zip(self.angles, self.costs, strict=True)]
        return out


@dataclass(frozen=True)
class BandResult:
    """Every setting measured at every angle of one band, and the pick among them."""

    band: Band
    measured: tuple[Summary, ...]  # cheapest first
    share: float

    @property
    def meeting(self) -> list[Summary]:
        """The settings whose share over the error is at most ``share`` at every angle."""
        return [s for s in self.measured if s.share_worst <= self.share]

    @property
    def ranked(self) -> list[Summary]:
        """Each method's cheapest setting that meets the share, cheapest first."""
        best: dict[str, Summary] = {}
        for summary in self.meeting:  # already cheapest first
            best.setdefault(summary.method, summary)
        return list(best.values())

    @property
    def pick(self) -> Summary | None:
        ranked = self.ranked
        return ranked[0] if ranked else None

    @property
    def missing(self) -> list[Summary]:
        """Each method that meets the share with no setting: its setting with the least share."""
        meets = {s.method for s in self.meeting}
        closest: dict[str, Summary] = {}
        for summary in self.measured:
            if summary.method in meets:
                continue
            if (summary.method not in closest
                    or summary.share_worst < closest[summary.method].share_worst):
                closest[summary.method] = summary
        return list(closest.values())

    def fronts(self) -> list[Front]:
        """Each method's measured settings, as error–cost fronts (worst share, mean cost)."""
        out = []
        for method in dict.fromkeys(s.method for s in self.measured):
            points = [s for s in self.measured if s.method == method]
            varied = sorted({k for s in points for k in s.setting.params} - {"layers"}
                            if any(s.setting.adaptive for s in points)
                            else {k for s in points for k in s.setting.params})
            param = ", ".join(["layers", "n_min/n_max"] if "n_min" in varied else varied)
            out.append(Front(method, param or "one setting",
                             tuple(s.as_cost() for s in points)))
        return out

    def as_dict(self) -> dict[str, Any]:
        pick = self.pick
        return {"band": [self.band.low, self.band.high], "angles": list(self.band.angles),
                "pick": None if pick is None else pick.as_dict(),
                "ranked": [s.as_dict() for s in self.ranked],
                "missing": [s.as_dict() for s in self.missing],
                "measured": [s.as_dict(per_angle=False) for s in self.measured]}


def _percent(share: float) -> str:
    return f"{100 * share:.2g} %"


@dataclass(frozen=True)
class Tuning:
    """What :func:`tune` measured and picked: per band, and over the whole range."""

    source: str
    shape: tuple[int, int]
    scale: float
    max_error: float
    share: float
    phi: float
    rays: int
    seed: int
    reference: str
    methods: tuple[str, ...]
    bands: tuple[BandResult, ...]
    whole: BandResult

    @property
    def pick(self) -> Summary | None:
        """The setting for one shader over the whole range (None: no setting meets it)."""
        return self.whole.pick

    def params(self) -> dict[str, Any]:
        """Every parameter of the pick, tuned or default (what an export passes)."""
        if self.pick is None:
            raise ValueError(self.why())
        return registry.get(self.pick.method).resolve(self.pick.setting.params)

    def why(self) -> str:
        """One line: why the pick won, or that nothing meets the target."""
        texels = f"{self.max_error:g} texel" + ("" if self.max_error == 1 else "s")
        where = f"{self.whole.band.label} (at {len(self.whole.band.angles)} angles)"
        pick = self.pick
        if pick is None:
            missing = sorted(self.whole.missing, key=lambda s: s.share_worst)
            closest = (f"; the closest: {missing[0].label}, {_percent(missing[0].share_worst)} "
                       "at its worst angle") if missing else ""
            return (f"no measured setting keeps the share of pixels more than {texels} off at "
                    f"or under {_percent(self.share)} at every angle of {where}{closest}.")
        ranked = self.whole.ranked
        line = (f"{pick.label} wins over {where}: {pick.block_max:.1f} block-max fetches a "
                "warp on average")
        if len(ranked) > 1:
            second = ranked[1]
            line += (f", {pick.block_max / max(second.block_max, 1e-9):.2f}x the runner-up "
                     f"{second.label} ({second.block_max:.1f})")
        else:
            line += ", the only method that meets the target"
        return (line + f", with at most {_percent(pick.share_worst)} of pixels more than "
                f"{texels} off at any angle (the target: {_percent(self.share)}).")

    def as_dict(self) -> dict[str, Any]:
        pick = self.pick
        return {"format": "reliefkit-tune", "version": 1, "source": self.source,
                "size": [self.shape[1], self.shape[0]], "scale": self.scale,
                "max_error": self.max_error, "share": self.share, "azimuth": self.phi,
                "rays": self.rays, "seed": self.seed, "reference_plane": self.reference,
                "methods": list(self.methods),
                "recommendation": None if pick is None else {
                    "method": pick.method, "setting": pick.setting.label(),
                    "tuned": pick.setting.params, "params": self.params()},
                "why": self.why(), "bands": [b.as_dict() for b in self.bands],
                "whole": self.whole.as_dict()}


