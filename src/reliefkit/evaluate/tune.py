"""Tuning: the cheapest method and setting that keeps one height map's error under a target, per
band of view angles.

A technical artist's question is *which method, at which setting, for this texture, at the
angles my camera sees, within the error I accept — and what does it cost?* :func:`tune` answers
it on the user's map by measurement: rays one texel apart in whole 8×4 blocks
(:class:`~reliefkit.evaluate.cost.WarpBench`, seeded, so the same map gives the same answer),
traced with every method and setting against ``exact`` at each measured angle of each band
(its edges and its middle). In each band the pick is the setting with the fewest block-max
fetches (what a SIMD group pays; the mean over the band's angles) among those whose share of
rays more than ``max_error`` texels off is at most ``share`` at *every* angle of the band; the
whole range is tuned the same way, for the one shader to export.

How each method's settings are searched:

- a fixed count (``layers`` of the linear searches, ``cone_steps``, the ``max_iterations`` of
  ``qdm`` and ``maxmip``): the smallest count that reaches the share at each angle, bracketed
  from the previous angle's and bisected (:func:`smallest_count`); a band's count is the
  largest of its angles', verified at every angle of the band and raised (bisection) where one
  misses; the count of every band is measured at every angle, so each band also sees the
  others';
- the linear searches also as an engine runs them, ``n = round(mix(n_max, n_min, V_h))``: for
  each band and for the whole range, the integer pair whose counts meet each of its angles'
  smallest count with the fewest layers summed over those angles, verified at each of them (an
  angle that misses gets one more layer, and the pair is solved again);
- ``iterative_robust``: each error budget given (texels), at every angle;
- ``iterative``: the counts of :data:`ITERATIVE_COUNTS` (its error does not fall steadily as
  the count grows, so there is nothing to bisect);
- the single-step methods and ``exact``: their one setting.

References
----------
DESIGN §2 (units: texels, fetches, the 8×4 block maximum), §4 (the methods and the 1 % target);
PEERS.md (engines' ``mix(n_max, n_min, V_h)`` layer counts).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import methods as registry
from ..materials.field import HeightField
from .cost import COUNT_LIMIT, PEER_COUNTS, Cost, WarpBench
from .fronts import BUDGETS
from .tuning import BAND_CUTS, MAX_ANGLE, Band, BandResult, Setting, Summary, Tuning, parse_bands

__all__ = ["ANGLES", "BAND_CUTS", "MAX_ANGLE", "RAYS", "TUNE_FILE", "Band", "BandResult",
           "Setting", "Summary", "Tuning", "adaptive_pair", "baked_heights", "check_options",
           "export_tuning", "parse_bands", "smallest_count", "steps", "tunable_methods", "tune"]

#: the default view-angle range
ANGLES = "0:85"
#: rays per measured angle: patches of :data:`PATCH_SIDE`² rays one texel apart (4 patches,
#: as DESIGN §4's target is measured: WarpBench's defaults)
RAYS = 16384
PATCH_SIDE = 64
#: the counts the paper's ``iterative`` is measured at
ITERATIVE_COUNTS: tuple[int, ...] = (1, 2, 4, 8, 16, 32, 64)
#: the parameter that fixes each counted method's cost
COUNT_PARAMS: dict[str, str] = {"steep": "layers", **PEER_COUNTS}
#: the parameters of an adaptive linear search, ``n = round(mix(n_max, n_min, V_h))``
ADAPTIVE = ("layers", "n_min", "n_max")
#: how often an adaptive pair is raised where an angle misses, before it is given up
MAX_RAISES = 8
#: the recommendation's file name in an exported folder (beside the bake's sidecar)
TUNE_FILE = "reliefkit-tune.json"

Progress = Callable[[str], None]


class _Book:
    """Every cost measured, once per (setting, angle)."""

    def __init__(self, bench: WarpBench, scale: float) -> None:
        self.bench = bench
        self.scale = scale
        self.costs: dict[tuple[Setting, float], Cost] = {}

    def cost(self, setting: Setting, theta: float) -> Cost:
        key = (setting, theta)
        if key not in self.costs:
            self.costs[key] = self.bench.measure(setting.method, theta, self.scale,
                                                 **setting.params)
        return self.costs[key]

    def add(self, theta: float, costs: Iterable[Cost]) -> None:
        for cost in costs:
            self.costs.setdefault((Setting.of(cost.method, cost.params), theta), cost)

    def passes(self, setting: Setting, angles: Sequence[float], share: float) -> bool:
        return all(self.cost(setting, a).share_over <= share for a in angles)

    def band(self, band: Band, methods: Sequence[str], share: float) -> BandResult:
        """Every setting of ``methods`` measured at every angle of ``band``."""
        order = {m: k for k, m in enumerate(methods)}
        settings = sorted({s for s, _ in self.costs if s.method in order})
        summaries = [Summary(s, band.angles, tuple(self.costs[(s, a)] for a in band.angles))
                     for s in settings if all((s, a) in self.costs for a in band.angles)]
        summaries.sort(key=lambda s: (*s.key()[:4], order[s.method], s.setting))
        return BandResult(band, tuple(summaries), share)


def count_limit(method: str) -> int:
    """The largest count a counted method is bisected over: 256, or its default if larger."""
    param = next(p for p in registry.get(method).params if p.name == COUNT_PARAMS[method])
    return int(min(param.maximum or math.inf, max(COUNT_LIMIT, param.default)))


def _lowest_passing(book: _Book, method: str, param: str, start: int, angles: Sequence[float],
                    limit: int, share: float) -> int:
    """The smallest count from ``start`` up that meets ``share`` at every angle (``limit`` does,
    as :func:`cheapest` checked at each), by bisection."""
    def setting(n: int) -> Setting:
        return Setting.of(method, {param: n})

    if book.passes(setting(start), angles, share):
        return start
    low, high = start, limit  # low misses somewhere, high meets everywhere
    while high - low > 1:
        mid = (low + high) // 2
        if book.passes(setting(mid), angles, share):
            high = mid
        else:
            low = mid
    return high


def adaptive_pair(required: Mapping[float, int], v_h: Mapping[float, float],
                  limit: int) -> tuple[int, int] | None:
    """The integer pair n_min ≤ n_max in 1…``limit`` whose layer count
    ``round(mix(n_max, n_min, V_h))`` (half up, as the shaders round) is at least
    ``required[θ]`` at every angle θ, with the fewest layers summed over the angles (ties: the
    smaller n_max); None when none is.

    Examples
    --------
    >>> adaptive_pair({0.0: 4, 60.0: 10}, {0.0: 1.0, 60.0: 0.5}, 64)
    (4, 15)
    """
    angles = sorted(required)
    need = np.array([required[a] for a in angles])
    vh = np.array([v_h[a] for a in angles])
    n = np.arange(1, limit + 1)
    n_min, n_max = n[None, :, None], n[:, None, None]  # axis 0: n_max, axis 1: n_min
    counts = np.maximum(np.floor(n_max + (n_min - n_max) * vh + 0.5), 1)
    fits = np.all(counts >= need, axis=-1) & (n_min[..., 0] <= n_max[..., 0])  # as shaders ask
    if not fits.any():
        return None
    total = np.where(fits, counts.sum(axis=-1), np.inf)
    i_max, i_min = np.unravel_index(int(np.argmin(total)), total.shape)  # n_max first: ties
    return int(n[i_min]), int(n[i_max])


def smallest_count(book: _Book, method: str, param: str, theta: float, share: float,
                   limit: int, hint: int) -> int | None:
    """The smallest count in 1…``limit`` whose share over the error at ``theta`` is at most
    ``share`` (None: not even ``limit``), searched from ``hint`` (the previous angle's).

    The error falls as the count grows (as :func:`~reliefkit.evaluate.cost.cheapest` assumes),
    so the answer is bracketed by galloping from the hint — down by halving when it meets the
    share, up by doubling when it misses — and found by bisection; like ``cheapest`` it returns
    a count that meets the share whose predecessor (measured) misses it. From a good hint (the
    counts an angle needs change little from one angle to the next) it costs a few traces
    instead of a bisection of 1…256.
    """
    def meets(n: int) -> bool:
        return book.cost(Setting.of(method, {param: n}), theta).share_over <= share

    n = min(max(hint, 1), limit)
    if meets(n):
        low, high = 0, n  # 0 stands for "no count": nothing below 1 can meet it
        probe = n - 1  # the predecessor first: the usual answer when counts change little
        while probe >= 1:
            if not meets(probe):
                low = probe
                break
            high, probe = probe, probe // 2
    else:
        low = n
        while True:
            probe = min(limit, 2 * low)
            if meets(probe):
                high = probe
                break
            if probe == limit:
                return None
            low = probe
    while high - low > 1:
        mid = (low + high) // 2
        if meets(mid):
            high = mid
        else:
            low = mid
    return high


def _search_counts(book: _Book, method: str, angles: Sequence[float], bands: Sequence[Band],
                   share: float, tick: Progress) -> None:
    """The smallest count at each angle, then each band's count, then each band's adaptive
    pair (the whole range is one of ``bands``)."""
    param, limit = COUNT_PARAMS[method], count_limit(method)
    required: dict[float, int | None] = {}
    hint = 1
    for theta in angles:
        found = smallest_count(book, method, param, theta, share, limit, hint)
        required[theta] = found
        hint = found or hint
        tick(f"{method} at {theta:g}°")
    counts = set()
    for band in bands:
        need = [required[a] for a in band.angles]
        if None in need:
            counts.add(limit)  # the closest it comes, for the table of methods that miss
        else:
            counts.add(_lowest_passing(book, method, param, max(need), band.angles, limit,
                                       share))
    for n in sorted(counts):
        for theta in angles:
            book.cost(Setting.of(method, {param: n}), theta)
    if not set(ADAPTIVE) <= {p.name for p in registry.get(method).params}:
        return
    for band in bands:  # each band's own pair, as an engine would set it for those angles
        need = {a: required[a] for a in band.angles}
        if len(need) > 1 and None not in need.values():
            _search_adaptive(book, method, {a: int(n or 0) for a, n in need.items()}, limit,
                             share)


def _search_adaptive(book: _Book, method: str, required: dict[float, int], limit: int,
                     share: float) -> None:
    """Measure the adaptive pair meeting each angle's count at every angle; raise an angle's
    count by one where the pair misses there, and solve again."""
    v_h = {a: float(registry.view_vector(a, book.bench.phi)[2]) for a in required}
    for _ in range(MAX_RAISES):
        pair = adaptive_pair(required, v_h, limit)
        if pair is None:
            return
        setting = Setting.of(method, {"layers": 0, "n_min": pair[0], "n_max": pair[1]})
        missed = [a for a in required if book.cost(setting, a).share_over > share]
        if not missed:
            return
        for a in missed:
            required[a] = _count_at(pair, v_h[a]) + 1


def _count_at(pair: tuple[int, int], v_h: float) -> int:
    n_min, n_max = pair
    return max(math.floor(n_max + (n_min - n_max) * v_h + 0.5), 1)


def _settings(method: str, budgets: Sequence[float]) -> list[Setting]:
    """The settings a method that is not bisected is measured at."""
    if method == "iterative_robust":
        return [Setting.of(method, {"budget": float(b)}) for b in budgets]
    if method == "iterative":
        return [Setting.of(method, {"max_iterations": n}) for n in ITERATIVE_COUNTS]
    return [Setting(method)]


def baked_heights(field: HeightField) -> HeightField:
    """``field`` with its heights rounded to 16 bits, as ``reliefkit bake`` writes them (the
    same field again when they are already: rounding twice changes nothing)."""
    from ..materials.maps import quantize

    return HeightField(quantize(field.heights, "unorm16"), field.addressing, name=field.name)


def tunable_methods() -> list[str]:
    """The methods :func:`tune` measures by default: every registered method with a shader."""
    from ..bake import shader_methods

    return shader_methods()


def measured_angles(bands: Sequence[Band]) -> list[float]:
    """Every angle the bands are measured at, once each, in increasing order."""
    return sorted({a for band in bands for a in band.angles})


def steps(methods: Sequence[str], bands: Sequence[Band]) -> int:
    """How many times :func:`tune` calls ``progress`` (a progress bar's total)."""
    return len(methods) * (len(measured_angles(bands)) + 1)


def _bench(field: HeightField, rays: int, **options: Any) -> WarpBench:
    if rays >= PATCH_SIDE ** 2:
        return WarpBench(field, patches=round(rays / PATCH_SIDE ** 2), side=PATCH_SIDE, **options)
    return WarpBench(field, patches=1, side=math.ceil(math.sqrt(rays)), **options)


def check_options(*, scale: float = 1.0, max_error: float = 1.0, share: float = 0.01,
                  rays: int = RAYS, budgets: Sequence[float] = BUDGETS) -> None:
    """``ValueError`` with one line for the first option of :func:`tune` out of its range."""
    if not (math.isfinite(scale) and scale > 0.0):
        raise ValueError(f"scale must be a positive finite number, got {scale!r}")
    if not (math.isfinite(max_error) and max_error > 0.0):
        raise ValueError(f"the error budget (max_error) must be positive texels, got {max_error!r}")
    if not (math.isfinite(share) and 0.0 <= share < 1.0):
        raise ValueError(f"the share of pixels over the error must lie in [0, 1), got {share!r}")
    if int(rays) != rays or rays < 32:
        raise ValueError(f"rays must be a whole number, at least 32 (one 8x4 block), "
                         f"got {rays!r}")
    if not all(math.isfinite(b) and b > 0.0 for b in budgets):
        raise ValueError(f"iterative_robust's budgets must be positive texels, got "
                         f"{', '.join(f'{b:g}' for b in budgets)}")


def tune(field: HeightField, scale: float, *, max_error: float = 1.0, share: float = 0.01,
         bands: Sequence[Band] | str = ANGLES, methods: Iterable[str] | None = None,
         budgets: Sequence[float] = BUDGETS, rays: int = RAYS, phi: float = 30.0, seed: int = 0,
         reference: str = "bottom", as_baked: bool = True,
         progress: Progress | None = None) -> Tuning:
    """Measure every method and setting on ``field`` and pick the cheapest that meets the target
    in each band of view angles and over their whole range (see the module docstring).

    Parameters
    ----------
    field : HeightField
        The user's height map.
    scale : float
        Relief depth ``s`` in texture units.
    max_error : float
        The error budget: a pixel is wrong when its hit is more than this many texels of the
        height map from the exact one.
    share : float
        The share of wrong pixels accepted at every measured angle (0.01: DESIGN §4's 1 %).
    bands : sequence of Band, or str
        The view-angle bands, or an ``--angles`` text for :func:`parse_bands` (default 0…85°
        in the bands 0–30, 30–60, 60–75 and 75–85).
    methods : iterable of str, optional
        The methods to consider (default: :func:`tunable_methods`, every one with a shader).
    budgets : sequence of float
        The error budgets (texels) ``iterative_robust``'s ``budget`` is measured at.
    rays, phi, seed : optional
        Rays per angle (patches of 64² rays one texel apart), the azimuth of every view
        (degrees) and the seed of the patches' places.
    reference : {"bottom", "top", "middle"}
        The reference plane (only the local methods depend on it).
    as_baked : bool
        Measure the heights rounded to 16 bits, as ``reliefkit bake`` writes them and the
        exported shader reads them (default); False: the heights as given.
    progress : callable, optional
        Called with a label after each step (:func:`steps` of them).

    Returns
    -------
    Tuning

    Examples
    --------
    >>> import numpy as np, reliefkit as rk
    >>> from reliefkit.evaluate.tune import tune
    >>> field = rk.HeightField(np.full((16, 16), 0.5))   # flat: one fetch finds the surface
    >>> result = tune(field, 0.05, bands="30:60", methods=["parallax", "exact"], rays=256)
    >>> result.pick.label
    'parallax'
    """
    from ..methods.rays import REFERENCE_PLANES

    if not isinstance(field, HeightField):
        raise ValueError(f"field must be a reliefkit.HeightField, got {type(field).__name__}")
    budgets = tuple(float(b) for b in budgets)
    check_options(scale=float(scale), max_error=float(max_error), share=float(share), rays=rays,
                  budgets=budgets)
    if reference not in REFERENCE_PLANES:
        raise ValueError(f"reference must be one of {tuple(REFERENCE_PLANES)}, got {reference!r}")
    band_list = parse_bands(bands) if isinstance(bands, str) else tuple(bands)
    if not band_list:
        raise ValueError("tune needs at least one band of view angles")
    names = list(dict.fromkeys(tunable_methods() if methods is None else methods))
    valid = tunable_methods()
    for name in names:
        registry.get(name)  # a ValueError naming the registered methods
        if name not in valid:
            raise ValueError(f"method {name!r} has no shader to tune for")
    if not names:
        raise ValueError("tune needs at least one method")
    if "iterative_robust" in names and not budgets:
        raise ValueError("iterative_robust needs at least one budget to be measured at")
    measured = baked_heights(field) if as_baked else field
    bench = _bench(measured, int(rays), seed=seed, phi=phi, max_error=max_error,
                   reference=reference)
    book = _Book(bench, float(scale))
    angles = measured_angles(band_list)
    whole = Band(angles[0], angles[-1], tuple(angles))
    tick = progress or (lambda label: None)
    # exact first: its traces are the truths every other method is held against
    for method in sorted(names, key=lambda m: m != "exact"):
        if method in COUNT_PARAMS:
            _search_counts(book, method, angles, (*band_list, whole), share, tick)
        else:
            for theta in angles:
                for setting in _settings(method, budgets):
                    book.cost(setting, theta)
                tick(f"{method} at {theta:g}°")
        tick(f"{method}: every band")
    return Tuning(field.name or "height", field.shape, float(scale), float(max_error),
                  float(share), float(phi), int(bench.uv[..., 0].size), seed, reference,
                  tuple(names), tuple(book.band(b, names, share) for b in band_list),
                  book.band(whole, names, share))


def export_tuning(tuning: Tuning, source: Any, out_dir: str | os.PathLike[str], *,
                  target: str = "glsl330", normal_convention: str = "opengl",
                  force: bool = False, progress: Progress | None = None) -> Path:
    """Write the bake of ``source`` for the pick with its tuned parameters, the pick's shader
    for ``target`` with them filled in, and :data:`TUNE_FILE`, into the folder ``out_dir``.

    ``source`` is what :func:`reliefkit.bake.bake` takes (the map that was tuned). The folder
    is written whole or not at all (:func:`~reliefkit.bake.bake`'s staging). The shader's
    ``rk_<method>_defaults`` passes the tuned parameters, the sidecar lists them (the three.js
    module's uniforms take them from there), and the header of the shader says which differ
    from reliefkit's defaults.

    Returns
    -------
    Path
        The folder.
    """
    from ..bake import bake
    from ..shaders.export import TARGETS, export

    if target not in TARGETS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}; got {target!r}")
    params = tuning.params()  # a ValueError saying why when nothing was picked
    method = tuning.pick.method  # type: ignore[union-attr]
    shader = export(method, target, params=params)
    report = json.dumps(tuning.as_dict(), indent=2, ensure_ascii=False) + "\n"
    return bake(source, out_dir, methods=[method], scale=tuning.scale, params={method: params},
                reference=tuning.reference, normal_convention=normal_convention, force=force,
                progress=progress,
                extra_files={f"rk_{method}{TARGETS[target].suffix}": shader, TUNE_FILE: report})
