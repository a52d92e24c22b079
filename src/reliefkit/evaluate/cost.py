"""Cost per warp: every method on rays one texel apart, and each peer's cheapest setting.

A GPU runs pixels in SIMD groups of 8×4 and a group waits for its slowest lane, so the cost
that decides between methods is the mean over 8×4 blocks of each block's maximum fetches, on
rays as a frame at mip 0 has them: one texel apart (DESIGN §2, §4). :class:`WarpBench` traces
such rays — a few square patches of rays one texel apart, at seeded places on the tile, each
patch a whole number of 8×4 blocks — with any method and with ``exact``, and reports the share of
rays more than ``max_error`` texels off, the mean fetches and the block-max fetches.

:func:`cheapest` finds a peer's cheapest fixed setting that keeps the share of rays over the
error under a threshold: the error falls as the layer (step) count grows, so the smallest count
in ``1…limit`` that reaches it is found by bisection; fetches grow with the count, so that count
is the cheapest. :func:`target_rows` holds a method against the cheapest peer in every case of
DESIGN §4's target.

References
----------
DESIGN §2 (units), §4 (the target); PEERS.md §5 (why the block maximum).
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

import numpy as np

from .. import methods as registry
from ..materials.field import HeightField
from .metrics import BLOCK_SHAPE, block_max_mean

#: the peers of DESIGN §4's target, each with the parameter that fixes its layer or step count
PEER_COUNTS: dict[str, str] = {"pom": "layers", "relief": "layers", "secant": "layers",
                               "cone": "cone_steps", "qdm": "max_iterations",
                               "maxmip": "max_iterations"}
#: DESIGN §4's cases
TARGET_THETAS: tuple[float, ...] = (30.0, 45.0, 60.0, 75.0, 85.0)
TARGET_SCALES: tuple[float, ...] = (0.02, 0.05, 0.1)
#: the largest fixed count a peer is tried at
COUNT_LIMIT = 256


def texel_patches(shape: tuple[int, int], *, patches: int = 4, side: int = 64,
                  seed: int = 0) -> np.ndarray:
    """Start points of ``patches`` square patches of ``side``² rays one texel apart.

    Each patch sits at a seeded random place on the tile, at a seeded sub-texel offset (rays
    through texel centres exactly would be a special case of the bilinear field); ``side`` is
    rounded up to whole 8×4 blocks.

    Returns
    -------
    (patches, side, side, 2) float64
        uv of each ray; axis 1 is v (rows of a frame), axis 2 is u.
    """
    rows, cols = shape
    block_rows, block_cols = BLOCK_SHAPE
    side_v = -(-side // block_rows) * block_rows
    side_u = -(-side // block_cols) * block_cols
    rng = np.random.default_rng(seed)
    out = np.empty((patches, side_v, side_u, 2))
    j, i = np.meshgrid(np.arange(side_u), np.arange(side_v))
    for k in range(patches):
        oi, oj = rng.integers(0, rows), rng.integers(0, cols)
        fi, fj = rng.random(2)
        out[k, ..., 0] = (oj + j + fj) / cols
        out[k, ..., 1] = (oi + i + fi) / rows
    return out


@dataclass(frozen=True)
class Cost:
    """One method setting in one case: accuracy and cost on rays one texel apart."""

    method: str
    params: dict[str, Any]
    share_over: float  # share of rays more than max_error texels off exact
    error_p95: float
    fetches_mean: float
    fetches_block_max: float  # mean over 8×4 blocks of each block's maximum
    fetches_max: float  # the largest count (an int; NaN where a stored form did not keep it)

    def label(self) -> str:
        params = " ".join(f"{k}={v}" for k, v in self.params.items())
        return f"{self.method} {params}".strip()

    def stored(self) -> dict[str, Any]:
        """The JSON form a target case keeps of a setting (:meth:`from_stored` reads it); a
        figure not known (NaN) is left out."""
        figures = {"block_max": self.fetches_block_max, "mean": self.fetches_mean,
                   "share_over_1": self.share_over, "error_p95": self.error_p95,
                   "max": self.fetches_max}
        return {"setting": self.label(), **{k: v for k, v in figures.items() if v == v}}

    @classmethod
    def from_stored(cls, stored: dict[str, Any]) -> Cost:
        """A setting back from :meth:`stored`'s form; the method and its parameters are read
        from the label. A figure the form lacks (earlier state files kept no p95 error or
        largest count, a case's cheapest peer at the limit no share either) reads NaN."""
        method, *pairs = stored["setting"].split()
        params: dict[str, Any] = {}
        for pair in pairs:
            key, sep, text = pair.partition("=")
            if not sep:
                raise ValueError(f"not a setting's label: {stored['setting']!r}")
            try:
                params[key] = ast.literal_eval(text)
            except (ValueError, SyntaxError):
                params[key] = text  # a string parameter (labels write it bare)
        nan = float("nan")
        return cls(method, params, stored.get("share_over_1", nan), stored.get("error_p95", nan),
                   stored["mean"], stored["block_max"], stored.get("max", nan))


class WarpBench:
    """Rays one texel apart over one height field, measured against ``exact`` per view.

    Parameters
    ----------
    field : HeightField
        The height field.
    patches, side, seed
        The ray patches (:func:`texel_patches`).
    phi : float
        Azimuth of every view, degrees.
    max_error : float
        A ray is wrong when its hit is more than this many texels from the exact one.
    reference : {"bottom", "top", "middle"}
        The reference plane every method is traced with (DESIGN §2; only the local methods
        depend on it).
    """

    def __init__(self, field: HeightField, *, patches: int = 4, side: int = 64, seed: int = 0,
                 phi: float = 30.0, max_error: float = 1.0, reference: str = "bottom") -> None:
        self.field = field
        self.uv = texel_patches(field.shape, patches=patches, side=side, seed=seed)
        self.phi = phi
        self.max_error = max_error
        self.reference = reference
        self._truth = lru_cache(maxsize=32)(self._trace_truth)

    def _trace_truth(self, theta: float, scale: float):
        return registry.trace("exact", self.field, self.uv, registry.view_vector(theta, self.phi),
                              scale=scale)

    def measure(self, method: str, theta: float, scale: float, **params: Any) -> Cost:
        """One setting of ``method`` at view angle ``theta`` and relief depth ``scale``."""
        view = registry.view_vector(theta, self.phi)
        truth = self._truth(theta, scale)
        hits = registry.trace(method, self.field, self.uv, view, scale=scale,
                              reference=self.reference, **params)
        error = self.field.distance_texels(hits.uv, truth.uv)
        fetches = hits.fetches
        block = float(np.mean([block_max_mean(patch) for patch in fetches]))
        return Cost(method, dict(params), float(np.mean(error > self.max_error)),
                    float(np.percentile(error, 95)), float(fetches.mean()), block,
                    int(fetches.max()))


def cheapest(bench: WarpBench, method: str, theta: float, scale: float, *, level: float = 0.01,
             limit: int = COUNT_LIMIT, count_param: str | None = None,
             ) -> tuple[Cost | None, list[Cost]]:
    """The smallest fixed count of ``method`` in ``1…limit`` whose share over the error is
    at most ``level``, found by bisection, and every setting measured on the way.

    Returns ``(None, measured)`` when even ``limit`` does not reach ``level``.
    """
    name = count_param or PEER_COUNTS[method]
    measured: dict[int, Cost] = {}

    def at(n: int) -> Cost:
        if n not in measured:
            measured[n] = bench.measure(method, theta, scale, **{name: n})
        return measured[n]

    if at(limit).share_over > level:
        return None, [measured[n] for n in sorted(measured)]
    lo, hi = 0, limit  # share(lo) > level (or lo = 0), share(hi) ≤ level
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if at(mid).share_over <= level:
            hi = mid
        else:
            lo = mid
    return at(hi), [measured[n] for n in sorted(measured)]


@dataclass
class TargetRow:
    """DESIGN §4's target in one case: the method at its defaults against the cheapest peer."""

    material: str
    theta: float
    scale: float
    own: Cost
    peers: dict[str, Cost | None]  # each peer's cheapest setting reaching the level
    versus: Cost  # the cheapest of those by block max (or the cheapest peer at the limit)
    level: float
    reached: bool  # some peer setting reached the level
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ratio(self) -> float:
        """Block-max fetches of the method over those of the cheapest peer."""
        return self.own.fetches_block_max / max(self.versus.fetches_block_max, 1e-9)

    @property
    def ratio_mean(self) -> float:
        return self.own.fetches_mean / max(self.versus.fetches_mean, 1e-9)

    @property
    def bound(self) -> float:
        """The ratio the target allows here: 0.5 at θ ≥ 75°, else 1.0."""
        return 0.5 if self.theta >= 75.0 else 1.0

    @property
    def accurate(self) -> bool:
        return self.own.share_over <= self.level

    @property
    def met(self) -> bool:
        return self.accurate and self.ratio <= self.bound

    def as_dict(self) -> dict[str, Any]:
        return {"material": self.material, "theta": self.theta, "scale": self.scale,
                "share_over_1": self.own.share_over, "error_p95": self.own.error_p95,
                "fetches_mean": self.own.fetches_mean,
                "fetches_block_max": self.own.fetches_block_max,
                "fetches_max": self.own.fetches_max, "versus": self.versus.label(),
                "versus_block_max": self.versus.fetches_block_max,
                "versus_mean": self.versus.fetches_mean, "peer_reached": self.reached,
                "ratio": self.ratio, "ratio_mean": self.ratio_mean, "bound": self.bound,
                "met": self.met,
                "peers": {name: None if c is None else c.stored()
                          for name, c in self.peers.items()},
                **self.extra}

    @classmethod
    def from_dict(cls, row: dict[str, Any], *, method: str = "iterative_robust",
                  level: float = 0.01) -> TargetRow:
        """A case back from :meth:`as_dict`'s form (a line of a state file), ``method`` at its
        defaults; the ratios and the verdict are computed again, keys it does not know are
        kept as ``extra``."""
        nan = float("nan")
        own = Cost(method, {}, row["share_over_1"], row.get("error_p95", nan),
                   row["fetches_mean"], row["fetches_block_max"], row["fetches_max"])
        peers = {name: None if p is None else Cost.from_stored(p)
                 for name, p in row["peers"].items()}
        versus = next((c for c in peers.values() if c is not None and c.label() == row["versus"]),
                      None)
        if versus is None:  # no peer reached the level: the cheapest at the limit
            versus = Cost.from_stored({"setting": row["versus"],
                                       "block_max": row["versus_block_max"],
                                       "mean": row["versus_mean"]})
        case = cls(row["material"], row["theta"], row["scale"], own, peers, versus, level,
                   bool(row["peer_reached"]))
        known = case.as_dict()
        return replace(case, extra={k: v for k, v in row.items() if k not in known})

    def with_peers(self, peers: dict[str, Cost | None]) -> TargetRow:
        """This case with those peers' results replaced (``None``: no setting reached the
        level), compared against the cheapest peer again."""
        merged = {**self.peers, **peers}
        versus = _cheapest_of(merged.values())
        if versus is None:
            raise ValueError("no peer reaches the level here: run the case in full")
        return replace(self, peers=merged, versus=versus, reached=True)


def _cheapest_of(costs: Iterable[Cost | None]) -> Cost | None:
    """The reaching setting with the fewest block-max fetches (None where none reached)."""
    return min((c for c in costs if c is not None), key=lambda c: c.fetches_block_max,
               default=None)


def target_row(bench: WarpBench, material: str, theta: float, scale: float, *,
               method: str = "iterative_robust", peers: Iterable[str] | None = None,
               level: float = 0.01, limit: int = COUNT_LIMIT, **params: Any) -> TargetRow:
    """``method`` (its defaults, or ``params``) against each peer's cheapest setting."""
    names = [p for p in (peers if peers is not None else PEER_COUNTS)
             if p in registry.names()]
    if not names:
        raise ValueError("no peer is registered")
    own = bench.measure(method, theta, scale, **params)
    found: dict[str, Cost | None] = {}
    at_limit: list[Cost] = []
    for peer in names:
        best, measured = cheapest(bench, peer, theta, scale, level=level, limit=limit)
        found[peer] = best
        at_limit.extend(c for c in measured if c.params[PEER_COUNTS[peer]] == limit)
    versus = _cheapest_of(found.values())
    reached = versus is not None
    if versus is None:
        versus = _cheapest_of(at_limit)
    return TargetRow(material, theta, scale, own, found, versus, level, reached)


def target_rows(fields: Sequence[tuple[str, HeightField]], *,
                thetas: Sequence[float] = TARGET_THETAS,
                scales: Sequence[float] = TARGET_SCALES, method: str = "iterative_robust",
                peers: Iterable[str] | None = None, level: float = 0.01,
                limit: int = COUNT_LIMIT, bench_options: dict[str, Any] | None = None,
                tick: Callable[[TargetRow], None] | None = None,
                **params: Any) -> list[TargetRow]:
    """Every case of the target: each (name, field) × scale × θ, in that order."""
    rows = []
    peer_list = None if peers is None else list(peers)
    for name, field_ in fields:
        bench = WarpBench(field_, **(bench_options or {}))
        for scale in scales:
            for theta in thetas:
                row = target_row(bench, name, theta, scale, method=method, peers=peer_list,
                                 level=level, limit=limit, **params)
                rows.append(row)
                if tick is not None:
                    tick(row)
    return rows
