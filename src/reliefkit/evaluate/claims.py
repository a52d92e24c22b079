"""The paper's claims, measured, with a verdict each; and DESIGN §4's target for our own method.

The four claims of the paper (``docs/paper.md``) about its iterative method:

1. one iteration costs 3 multiplications and 4 additions (read from the compiled GLSL shader's
   SPIR-V by :mod:`reliefkit.ops`, under DESIGN §4's counting rule);
2. it finds an intersection of the view ray with the surface (share of pixels that converged,
   i.e. stopped on a root), though not necessarily the one nearest the eye (share of pixels on a
   hidden root);
3. it gives more realistic images than offset limiting (FLIP and SSIM of both against the
   supersampled exact-shaded reference; the swimming of both on a turntable is shown beside);
4. at equal error it is cheaper than ray-marching methods (the fewest mean fetches with which
   it, and each of ``pom``, ``relief``, ``secant``, ``cone``, ``qdm``, ``maxmip``, gets to ≤ 5 %
   and ≤ 1 % of pixels more than 1 texel off).

Every verdict follows a rule written next to it (:data:`VERDICT_RULES`), applied to numbers
measured here and printed with them; a claim the numbers do not support is reported as failing.

References
----------
The paper, "An iterative method for improving the realism of relief-surface image synthesis that
takes the occlusion of bumps (the parallax effect) into account" (``PAPER.md``); DESIGN §4, §7.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from .. import _progress
from .. import methods as registry
from . import metrics
from .cost import TARGET_SCALES, TARGET_THETAS
from .inputs import load_field, start_points

#: the ray-marching peers claim 4 is held against (DESIGN §4's six)
PEERS: tuple[str, ...] = ("pom", "relief", "secant", "cone", "qdm", "maxmip")
#: the fixed layer (or iteration) counts DESIGN §4 compares at
LAYERS: tuple[int, ...] = (1, 2, 4, 8, 16, 32, 64, 128)
CLAIM_THETAS: tuple[float, ...] = (30.0, 45.0, 60.0, 75.0, 85.0)
ERROR_LEVELS: tuple[float, ...] = (0.05, 0.01)

VERDICT_RULES: dict[int, str] = {
    1: "holds if the shader's loop body has exactly 3 multiplications and 4 additions "
       "(an FMA counts as one of each)",
    2: "holds if ≥ 95 % of pixels converge to a root over all materials and angles, partly if "
       "≥ 50 %, else fails; the admitted limitation is confirmed if any pixel sits on a hidden "
       "root",
    3: "holds if iterative has the lower FLIP and the higher SSIM in ≥ 75 % of the "
       "(material, angle) cases, partly if in ≥ 50 %, else fails",
    4: "per error level: holds if iterative reaches it with fewer mean fetches than the "
       "cheapest peer setting in ≥ 75 % of the cases a peer reaches it, partly if in ≥ 25 %, "
       "else fails",
}


@dataclass
class Claim:
    """One claim of the paper with the verdict the measurements give it."""

    number: int
    statement: str
    verdict: str  # "holds", "partly", "fails" or "not measured"
    summary: str  # the numbers behind the verdict, one or two sentences
    rule: str = ""
    rows: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"claim": self.number, "statement": self.statement, "verdict": self.verdict,
                "summary": self.summary, "rule": self.rule, "rows": self.rows}


def _grade(share: float, holds: float, partly: float) -> str:
    if share >= holds:
        return "holds"
    return "partly" if share >= partly else "fails"


def fixed_layer_params(method: str, count: int) -> dict[str, Any]:
    """Parameters that make ``method`` run a fixed ``count`` of layers (or iterations)."""
    names = {p.name for p in registry.get(method).params}
    if "layers" in names:
        return {"layers": count}
    for name in ("max_iterations", "max_steps", "steps", "cone_steps"):
        if name in names:
            return {name: count}
    raise ValueError(f"method {method!r} has no layer or iteration count parameter")


def available(names: Iterable[str]) -> tuple[list[str], list[str]]:
    """(registered, missing) among ``names``."""
    registered = set(registry.names())
    present = [n for n in names if n in registered]
    return present, [n for n in names if n not in registered]


class Bench:
    """Parallel rays over one tile per (material, θ, s), measured against ``exact`` (cached).

    Parameters
    ----------
    size : int
        Built-in materials are generated at ``size``² texels.
    resolution : int
        Rays per side of the start-point grid.
    phi : float
        Azimuth of every view, degrees.
    """

    def __init__(self, *, size: int = 128, resolution: int = 64, phi: float = 30.0) -> None:
        self.size, self.resolution, self.phi = size, resolution, phi
        self.uv = start_points(resolution)
        self._truth = lru_cache(maxsize=64)(self._trace_truth)

    def _trace_truth(self, material: str, theta: float, scale: float, reference: str):
        # the start points are mesh uv: each reference plane makes them other rays
        field_ = load_field(material, self.size)
        return registry.trace("exact", field_, self.uv, registry.view_vector(theta, self.phi),
                              scale=scale, reference=reference)

    def measure(self, material: str, theta: float, scale: float, method: str,
                reference: str = "bottom", **params: Any) -> dict[str, Any]:
        """Accuracy and cost of one method setting (a row of the claim tables)."""
        field_ = load_field(material, self.size)
        view = registry.view_vector(theta, self.phi)
        truth = self._truth(material, theta, scale, reference)
        hits = registry.trace(method, field_, self.uv, view, scale=scale, reference=reference,
                              **params)
        acc = metrics.accuracy(field_, hits, truth, view, scale)
        return {"material": material, "theta": theta, "scale": scale, "method": method,
                "reference": reference, "params": params, **acc.stats(),
                "share_visible": float(np.mean(acc.error <= 1.0)),
                "fetches_mean": float(hits.fetches.mean())}

    def cheapest(self, material: str, theta: float, scale: float, methods: Sequence[str],
                 level: float, *, reference: str = "bottom",
                 layers: Sequence[int] = LAYERS) -> tuple[dict[str, Any] | None, list[dict]]:
        """The setting with the fewest mean fetches reaching ``share_over_1 ≤ level``, and all
        the settings measured (each method at each fixed layer count)."""
        rows = [self.measure(material, theta, scale, m, reference, **fixed_layer_params(m, n))
                for m in methods for n in layers]
        reaching = [r for r in rows if r["share_over_1"] <= level]
        return (min(reaching, key=lambda r: r["fetches_mean"]) if reaching else None), rows




def _label(row: dict[str, Any] | None) -> str:
    if row is None:
        return "—"
    params = " ".join(f"{k}={v}" for k, v in row["params"].items())
    plane = "" if row["reference"] == "bottom" else f" ({row['reference']})"
    return f"{row['method']}{plane} {params}".strip()


# --- the claims -------------------------------------------------------------------------------


def claim_ops() -> Claim:
    """Claim 1, from the op counts of the compiled ``iterative`` shader."""
    statement = "one iteration costs 3 multiplications and 4 additions"
    try:
        from .. import ops

        counted = ops.method_ops("iterative")
    except (ImportError, OSError, ValueError, RuntimeError, subprocess.SubprocessError) as error:
        return Claim(1, statement, "not measured",
                     f"the shader op counts are not available here ({error})", VERDICT_RULES[1])
    if not counted.loops:
        return Claim(1, statement, "not measured", "the iterative shader has no loop to count",
                     VERDICT_RULES[1])
    ops_ = counted.loops[0].per_iteration.as_dict()
    mul = ops_["mul"] + ops_["fma"]
    add = ops_["add"] + ops_["fma"]
    verdict = "holds" if (mul, add) == (3, 4) else "fails"
    others = {k: v for k, v in ops_.items() if k not in ("mul", "add", "fma") and v}
    return Claim(1, statement, verdict,
                 f"SPIR-V loop body: {mul} multiplications, {add} additions "
                 f"({ops_['fma']} as FMA); besides: "
                 + ", ".join(f"{v} {k}" for k, v in others.items()),
                 VERDICT_RULES[1], [{"method": "iterative", **ops_}])


def claim_intersection(bench: Bench, materials: Sequence[str], thetas: Sequence[float],
                       scales: Sequence[float], tick: Callable[[], None]) -> Claim:
    """Claim 2: converged to a root (any), and how often that root is a hidden one."""
    rows = []
    for material in materials:
        for scale in scales:
            for theta in thetas:
                row = bench.measure(material, theta, scale, "iterative")
                row["share_converged"] = 1.0 - row["share_not_converged"]
                rows.append(row)
                tick()
    converged = float(np.mean([r["share_converged"] for r in rows]))
    hidden = float(np.mean([r["share_hidden"] for r in rows]))
    visible = float(np.mean([r["share_visible"] for r in rows]))
    worst = min(rows, key=lambda r: r["share_converged"])
    verdict = _grade(converged, 0.95, 0.50)
    summary = (f"{converged:.1%} of pixels converged to a root (worst: {worst['material']} at "
               f"θ = {worst['theta']:g}°, {worst['share_converged']:.1%}); {hidden:.1%} stopped "
               f"on a hidden root ({'limitation confirmed' if hidden > 0 else 'none seen'}); "
               f"{visible:.1%} within 1 texel of the visible point")
    return Claim(2, "it finds an intersection of the view ray with the surface, not "
                 "necessarily the nearest", verdict, summary, VERDICT_RULES[2], rows)


def claim_realism(materials: Sequence[str], thetas: Sequence[float], scales: Sequence[float],
                  *, size: int, image_size: int, phi: float, tick: Callable[[], None]) -> Claim:
    """Claim 3: FLIP and SSIM of iterative and offset limiting against the exact reference."""
    from .imaging import measure_images
    from .motion import swimming
    from .sweep import Cell

    rows = []
    for material in materials:
        for scale in scales:
            for theta in thetas:
                row: dict[str, Any] = {"material": material, "theta": theta, "scale": scale}
                for method in ("iterative", "offset_limiting"):
                    defaults = tuple(sorted(registry.get(method).defaults().items()))
                    cell = Cell(method, defaults, material, size, float(theta), float(phi),
                                float(scale), "bottom", image_size, True)
                    found, _ = measure_images(cell)
                    row[f"{method}_flip"] = found["flip"]
                    row[f"{method}_ssim"] = found["ssim"]
                    row[f"{method}_psnr"] = found["psnr"]
                    # the paper's complaint about offset limiting is that its texture swims
                    row[f"{method}_swimming"] = swimming(
                        material, method, theta=theta, frames=12, scale=scale, size=size,
                        resolution=32, phi0=phi).swimming
                row["iterative_better"] = bool(
                    row["iterative_flip"] < row["offset_limiting_flip"]
                    and row["iterative_ssim"] > row["offset_limiting_ssim"])
                rows.append(row)
                tick()
    wins = sum(r["iterative_better"] for r in rows)
    share = wins / len(rows)
    mean = {k: float(np.mean([r[k] for r in rows])) for k in
            ("iterative_flip", "offset_limiting_flip", "iterative_ssim", "offset_limiting_ssim",
             "iterative_swimming", "offset_limiting_swimming")}
    summary = (f"iterative better on both FLIP and SSIM in {wins} of {len(rows)} cases; mean "
               f"FLIP {mean['iterative_flip']:.4f} vs {mean['offset_limiting_flip']:.4f} "
               f"(offset limiting), mean SSIM {mean['iterative_ssim']:.4f} vs "
               f"{mean['offset_limiting_ssim']:.4f}; swimming on a turntable "
               f"{mean['iterative_swimming']:.2f} vs {mean['offset_limiting_swimming']:.2f} "
               "texels (not part of the verdict)")
    return Claim(3, "it is more realistic than offset limiting (traditional parallax mapping)",
                 _grade(share, 0.75, 0.50), summary, VERDICT_RULES[3], rows)


def claim_cost(bench: Bench, materials: Sequence[str], thetas: Sequence[float],
               scales: Sequence[float], tick: Callable[[], None]) -> Claim:
    """Claim 4: fewest mean fetches to reach ≤ 5 % and ≤ 1 % of pixels > 1 texel off."""
    peers, missing = available(PEERS)
    rows = []
    for material in materials:
        for scale in scales:
            for theta in thetas:
                _, it_rows = bench.cheapest(material, theta, scale, ["iterative"], 1.0)
                _, peer_rows = bench.cheapest(material, theta, scale, peers, 1.0)
                row: dict[str, Any] = {"material": material, "theta": theta, "scale": scale}
                for level in ERROR_LEVELS:
                    it = [r for r in it_rows if r["share_over_1"] <= level]
                    pe = [r for r in peer_rows if r["share_over_1"] <= level]
                    it_best = min(it, key=lambda r: r["fetches_mean"]) if it else None
                    pe_best = min(pe, key=lambda r: r["fetches_mean"]) if pe else None
                    tag = f"{level:.0%}"
                    row[f"iterative_{tag}"] = it_best["fetches_mean"] if it_best else None
                    row[f"peer_{tag}"] = pe_best["fetches_mean"] if pe_best else None
                    row[f"peer_setting_{tag}"] = _label(pe_best)
                rows.append(row)
                tick()
    parts, grades = [], []
    for level in ERROR_LEVELS:
        tag = f"{level:.0%}"
        decided = [r for r in rows if r[f"peer_{tag}"] is not None]
        wins = [r for r in decided if r[f"iterative_{tag}"] is not None
                and r[f"iterative_{tag}"] < r[f"peer_{tag}"]]
        reached = sum(r[f"iterative_{tag}"] is not None for r in rows)
        share = len(wins) / len(decided) if decided else 0.0
        grades.append(_grade(share, 0.75, 0.25) if decided else "not measured")
        parts.append(f"≤ {tag}: iterative reaches it in {reached} of {len(rows)} cases and is "
                     f"cheaper than the cheapest peer in {len(wins)} of the {len(decided)} "
                     "cases a peer reaches it")
    order = ["fails", "partly", "holds", "not measured"]
    verdict = min(grades, key=order.index)  # the claim is as strong as its weakest level
    summary = "; ".join(parts) + f" (peers: {', '.join(peers)}"
    summary += f"; not registered: {', '.join(missing)})" if missing else ")"
    return Claim(4, "at equal error it is cheaper than ray-marching methods", verdict, summary,
                 VERDICT_RULES[4], rows)


def evaluate_claims(materials: Sequence[str] | None = None, *,
                    thetas: Sequence[float] = CLAIM_THETAS, scales: Sequence[float] = (0.1,),
                    size: int = 128, resolution: int = 64, image_size: int = 64,
                    phi: float = 30.0, progress: bool | None = None) -> list[Claim]:
    """Measure the paper's four claims on ``materials`` (default: every built-in).

    Parameters
    ----------
    materials : sequence of str, optional
        Built-in names or material paths.
    thetas, scales : sequence of float
        View angles (degrees) and relief depths.
    size : int
        Built-in materials' size in texels.
    resolution : int
        Rays per side for claims 2 and 4.
    image_size : int
        Pixels per side of the rendered images of claim 3 (the reference is supersampled).
    phi : float
        Azimuth, degrees.
    progress : bool, optional
        Progress on stderr: None (default) only on a terminal, True always, False never.

    Returns
    -------
    list of Claim
        The four claims, in the paper's order.
    """
    from .. import materials as builtin

    names = list(materials) if materials else list(builtin.names())
    if not names or not thetas or not scales:
        raise ValueError("claims need at least one material, view angle and scale")
    from .sweep import check_material

    for name in names:
        check_material(name)
    for theta in thetas:
        if not 0.0 <= theta < 90.0:
            raise ValueError(f"view angle θ must be in [0, 90), got {theta!r}")
    for scale in scales:
        if not scale > 0.0:
            raise ValueError(f"scale must be positive, got {scale!r}")
    bench = Bench(size=size, resolution=resolution, phi=phi)
    cases = len(names) * len(thetas) * len(scales)
    with _progress.progress("claims", 3 * cases, enabled=progress) as advance:

        def tick() -> None:
            advance()

        return [
            claim_ops(),
            claim_intersection(bench, names, thetas, scales, tick),
            claim_realism(names, thetas, scales, size=size, image_size=image_size, phi=phi,
                          tick=tick),
            claim_cost(bench, names, thetas, scales, tick),
        ]


# --- DESIGN §4's target for iterative_robust ------------------------------------------------


def target_table(materials: Sequence[str] | None = None, *,
                 thetas: Sequence[float] = TARGET_THETAS,
                 scales: Sequence[float] = TARGET_SCALES, size: int = 512,
                 resolution: int = 64, patches: int = 4, phi: float = 30.0,
                 method: str = "iterative_robust",
                 progress: bool | None = None) -> list[dict[str, Any]]:
    """Per material × angle × scale: ``method`` (default ``iterative_robust``) at its defaults
    against the cheapest peer setting reaching 1 % (DESIGN §4's one target, cost per warp).

    On ``patches`` patches of ``resolution``² rays one texel apart
    (:class:`reliefkit.evaluate.cost.WarpBench`), each row holds the method's share of rays
    more than 1 texel off ``exact`` with its mean and block-max fetches, each peer's cheapest
    fixed count in 1…256 reaching ≤ 1 % (by bisection), the ratio of block maxima against the
    cheapest of them (against the peers at 256 where none reaches 1 %), the bound (1.0, or 0.5
    at θ ≥ 75°), whether the target is met, and the paper's ``iterative`` with both reference
    planes beside it.
    """
    from .. import materials as builtin
    from . import cost

    registry.get(method)
    names = list(materials) if materials else list(builtin.names())
    peers, missing = available(cost.PEER_COUNTS)
    if not peers:
        raise ValueError(f"none of the peers {', '.join(cost.PEER_COUNTS)} is registered")
    rows = []
    with _progress.progress("target", len(names) * len(thetas) * len(scales),
                            enabled=progress) as advance:
        for material in names:
            bench = cost.WarpBench(load_field(material, size), patches=patches,
                                   side=resolution, phi=phi)
            for scale in scales:
                for theta in thetas:
                    row = cost.target_row(bench, material, theta, scale, method=method,
                                          peers=peers)
                    bottom = bench.measure("iterative", theta, scale)
                    top = registry.trace("iterative", bench.field, bench.uv,
                                         registry.view_vector(theta, phi), scale=scale,
                                         reference="top")
                    # the top plane's rays are other rays: against their own exact hits
                    truth = registry.trace("exact", bench.field, bench.uv,
                                           registry.view_vector(theta, phi), scale=scale,
                                           reference="top")
                    top_share = float(np.mean(bench.field.distance_texels(top.uv, truth.uv)
                                              > 1.0))
                    rows.append({**row.as_dict(),
                                 "iterative_bottom_share": bottom.share_over,
                                 "iterative_bottom_fetches": bottom.fetches_mean,
                                 "iterative_top_share": top_share,
                                 "iterative_top_fetches": float(top.fetches.mean()),
                                 "peers_missing": ", ".join(missing)})
                    advance()
    return rows
