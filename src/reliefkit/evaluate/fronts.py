"""Error–cost fronts: how the share of rays over the error falls as a method is allowed more.

Each peer's front follows its fixed layer (step) count over a geometric series; the front of
``iterative_robust`` follows its error budget. Every point is one setting measured on rays one
texel apart (:class:`reliefkit.evaluate.cost.WarpBench`): the share of rays more than one texel
off ``exact`` against the block-max fetches (the mean over 8×4 blocks of each block's maximum,
what a SIMD group pays), with the mean beside it.

References
----------
DESIGN §4 (the target), §7 (what is measured).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .cost import PEER_COUNTS, Cost, WarpBench

#: the counts a peer's front is measured at
COUNTS: tuple[int, ...] = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256)
#: the budgets (texels) the front of ``iterative_robust`` is measured at: powers of two, and
#: between one and four texels, where a target of a texel is met or missed, steps of about √2
BUDGETS: tuple[float, ...] = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 8.0)
#: the parameter each method's front varies
FRONT_PARAMS: dict[str, str] = {**PEER_COUNTS, "iterative_robust": "budget"}


@dataclass(frozen=True)
class Front:
    """One method's settings in one case, in the order of the parameter (counts ascending,
    budgets descending)."""

    method: str
    param: str
    points: tuple[Cost, ...]

    def as_dict(self) -> dict[str, Any]:
        return {"method": self.method, "param": self.param,
                "points": [{"value": c.params[self.param], "share_over_1": c.share_over,
                            "block_max": c.fetches_block_max, "mean": c.fetches_mean}
                           for c in self.points]}


def front(bench: WarpBench, method: str, theta: float, scale: float, *,
          values: Sequence[float] | None = None) -> Front:
    """``method``'s front at ``theta`` and ``scale``: its counts (ascending), or its budgets
    (descending: from the loosest, the cheapest in intent, to the tightest)."""
    if method not in FRONT_PARAMS:
        raise ValueError(f"no front is defined for {method!r} (known: {', '.join(FRONT_PARAMS)})")
    param = FRONT_PARAMS[method]
    if values is None:
        values = BUDGETS if param == "budget" else COUNTS
    ordered = sorted(values, reverse=param == "budget")
    points = [bench.measure(method, theta, scale, **{param: v}) for v in ordered]
    return Front(method, param, tuple(points))


def fronts(bench: WarpBench, theta: float, scale: float,
           methods: Iterable[str] | None = None) -> list[Front]:
    """Every method's front (default: the peers and ``iterative_robust``) in one case."""
    from .. import methods as registry

    names = [m for m in (methods if methods is not None else FRONT_PARAMS)
             if m in registry.names()]
    return [front(bench, m, theta, scale) for m in names]


def plot_fronts(cases: Sequence[tuple[str, list[Front]]], path: str | Path, *,
                columns: int = 3, level: float = 0.01, max_error: float = 1.0,
                marks: Sequence[Cost | None] | None = None) -> Path:
    """One panel per case (its title, its fronts): share > ``max_error`` texels against
    block-max fetches.

    The horizontal line marks ``level`` (DESIGN §4's 1 %); ``marks`` (one per case, or None)
    rings a chosen point of each panel. Written atomically as PNG or SVG.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .._atomic import atomic_path

    if not cases:
        raise ValueError("no fronts to plot")
    rows = -(-len(cases) // columns)
    figure, axes = plt.subplots(rows, min(columns, len(cases)), squeeze=False,
                                figsize=(4.2 * min(columns, len(cases)), 3.4 * rows))
    from .. import methods as registry

    order = [*FRONT_PARAMS, *(m for m in registry.names() if m not in FRONT_PARAMS)]

    def colours(k: int):  # the peers keep tab10's colours; further methods take Dark2's
        return plt.get_cmap("tab10")(k) if k < 10 else plt.get_cmap("Dark2")((k - 10) % 8)

    texels = f"{max_error:g} texel" + ("" if max_error == 1 else "s")
    for k, (ax, (title, case_fronts)) in enumerate(zip(axes.flat, cases, strict=False)):
        for f in case_fronts:
            x = [c.fetches_block_max for c in f.points]
            y = [max(c.share_over, 1e-5) for c in f.points]
            own = f.method == "iterative_robust"
            ax.plot(x, y, marker="o" if own else ".", lw=2.2 if own else 1.2,
                    color="black" if own else colours(order.index(f.method)),
                    label=f"{f.method} ({f.param})")
        mark = marks[k] if marks is not None and k < len(marks) else None
        if mark is not None:
            ax.plot([mark.fetches_block_max], [max(mark.share_over, 1e-5)], marker="o", ms=13,
                    mfc="none", mec="red", mew=1.6, ls="none", label="the pick")
        ax.axhline(level, color="grey", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(5e-6, 1.2)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("block-max fetches (8×4)", fontsize=8)
        ax.set_ylabel(f"share > {texels} (0 at the bottom)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", alpha=0.25)
    for ax in list(axes.flat)[len(cases):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), fontsize=8)
    legend_rows = -(-len(labels) // 4)
    # the legend's height (inches) kept clear below the panels
    figure.tight_layout(rect=(0, (0.2 + 0.19 * legend_rows) / figure.get_figheight(), 1, 1))
    path = Path(path)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=110, format=path.suffix.lstrip(".") or "png")
    plt.close(figure)
    return path
