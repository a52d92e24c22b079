"""Figures of sweep results (matplotlib, Agg): Pareto fronts, error vs angle, failure maps,
convergence histograms. Each function returns PNG bytes, ready to embed in a report.

References
----------
DESIGN §7 (what is measured); the paper (``docs/paper.md``) for the methods compared.
"""

from __future__ import annotations

import io
import json
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

_DPI = 96


def _figure(width: float, height: float):
    # the object-oriented API with the Agg canvas: no global pyplot state, no display needed
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=_DPI)
    return buffer.getvalue()


def _defaults(method: str) -> dict[str, Any]:
    from .. import methods as registry

    try:
        return registry.get(method).defaults()
    except ValueError:  # a database from a version that had this method
        return {}


def setting_label(row: Mapping[str, Any], *, with_params: bool = True) -> str:
    """``method (reference) k=v …``: the name a results row goes by in legends and tables
    (only the parameters that differ from the method's defaults are named)."""
    label = row["method"]
    if row.get("reference") and row["reference"] != "bottom":
        label += f" ({row['reference']})"
    if with_params:
        params = json.loads(row["params"]) if isinstance(row["params"], str) else row["params"]
        params = {k: v for k, v in params.items() if _defaults(row["method"]).get(k) != v}
        if params:
            label += " " + " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                    for k, v in params.items())
    return label


def pareto_front(points: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    """The non-dominated points (lower cost and lower error are better), by increasing cost."""
    front: list[tuple[float, float]] = []
    best = np.inf
    for cost, error in sorted(points):
        if error < best:
            front.append((cost, error))
            best = error
    return front


def _groups(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]):
    groups: dict[tuple, list[Mapping[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in keys)].append(row)
    return dict(sorted(groups.items(), key=lambda item: tuple(map(str, item[0]))))


def pareto_plot(rows: Sequence[Mapping[str, Any]], *, error: str = "share_over_1",
                cost: str = "fetches_mean", title: str = "") -> bytes:
    """Error vs ``cost`` (mean fetches, or ``fetches_block_max``), one panel per view angle, one
    Pareto front per method.

    Every setting of a method (its parameter grid) is a point; the line joins the method's
    non-dominated settings — the best error it reaches for each budget of fetches.
    """
    if not rows:
        raise ValueError("no results to plot")
    by_theta = _groups(rows, ["theta"])
    count = len(by_theta)
    columns = min(count, 3)
    lines = (count + columns - 1) // columns
    figure = _figure(4.2 * columns, 3.4 * lines)
    axes = np.atleast_1d(figure.subplots(lines, columns, squeeze=False)).ravel()
    for ax, ((theta,), group) in zip(axes, by_theta.items(), strict=False):
        for (method, reference), series in _groups(group, ["method", "reference"]).items():
            points = [(max(r[cost], 1e-3), 100.0 * r[error]) for r in series
                      if r[cost] is not None and r[error] is not None]
            if not points:
                continue
            label = method if reference == "bottom" else f"{method} ({reference})"
            front = pareto_front(points)
            (line,) = ax.plot(*zip(*front, strict=True), "-", label=label, linewidth=1.4)
            ax.plot(*zip(*points, strict=True), "o", color=line.get_color(), markersize=3,
                    alpha=0.6)
        ax.set_xscale("log")
        ax.set_title(f"θ = {theta:g}°")
        ax.set_xlabel("8×4 block-max fetches" if cost == "fetches_block_max"
                      else f"{cost.replace('_', ' ')} per pixel")
        ax.set_ylabel(f"{error.replace('_', ' ')} (%)")
        ax.grid(True, alpha=0.3)
    for ax in axes[count:]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7)
    if title:
        figure.suptitle(title)
    return _png(figure)


def error_vs_angle_plot(rows: Sequence[Mapping[str, Any]], *, error: str = "share_over_1",
                        title: str = "", max_series: int = 14) -> bytes:
    """Error vs view angle, one line per method setting (its parameters and reference plane)."""
    if not rows:
        raise ValueError("no results to plot")
    series = _groups(rows, ["method", "reference", "params"])
    if len(series) > max_series:
        # too many settings to read: keep, per method, its setting with the fewest fetches
        # and the one with the most (its cheapest and its most accurate end)
        keep: dict[tuple, list] = {}
        for (method, reference), group in _groups(rows, ["method", "reference"]).items():
            by_params = _groups(group, ["params"])
            cost = {p: np.mean([r["fetches_mean"] for r in g]) for (p,), g in by_params.items()}
            for params in {min(cost, key=cost.get), max(cost, key=cost.get)}:
                keep[(method, reference, params)] = by_params[(params,)]
        series = keep
    figure = _figure(7.5, 4.2)
    ax = figure.subplots()
    # one colour per method and plane; its settings differ by line style, cheapest dashed
    colours = {}
    styles = ("--", "-", ":", "-.")
    by_method: dict[tuple, list] = defaultdict(list)
    for (method, reference, _params), group in series.items():
        by_method[(method, reference)].append(group)
    for (method, reference), groups in sorted(by_method.items()):
        colour = colours.setdefault((method, reference), f"C{len(colours) % 10}")
        groups.sort(key=lambda g: np.mean([r["fetches_mean"] or 0.0 for r in g]))
        for index, group in enumerate(groups):
            ordered = sorted(group, key=lambda r: r["theta"])
            style = styles[index % len(styles)] if len(groups) > 1 else "-"
            ax.plot([r["theta"] for r in ordered], [100.0 * r[error] for r in ordered],
                    marker="o", linestyle=style, color=colour, markersize=3,
                    label=setting_label(ordered[0]))
    ax.set_xlabel("view angle θ from the normal (°)")
    ax.set_ylabel(f"{error.replace('_', ' ')} (%)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    if title:
        ax.set_title(title)
    return _png(figure)


def failure_maps_plot(panels: Sequence[tuple[str, np.ndarray]], *, limit: float = 4.0,
                      title: str = "") -> bytes:
    """Heat maps of the per-pixel texel error (clipped at ``limit``), one panel per method.

    Row 0 of a map is the lowest v, so images are drawn with the origin at the bottom (DESIGN §2:
    +v up, as the texture is shown).
    """
    if not panels:
        raise ValueError("no maps to plot")
    count = len(panels)
    columns = min(count, 4)
    lines = (count + columns - 1) // columns
    figure = _figure(3.2 * columns, 3.0 * lines)
    axes = np.atleast_1d(figure.subplots(lines, columns, squeeze=False)).ravel()
    image = None
    for ax, (label, error) in zip(axes, panels, strict=False):
        image = ax.imshow(np.clip(error, 0.0, limit), origin="lower", cmap="magma",
                          vmin=0.0, vmax=limit, interpolation="nearest")
        share = 100.0 * float(np.mean(error > 1.0))
        ax.set_title(f"{label}\n{share:.1f} % > 1 texel", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes[count:]:
        ax.set_visible(False)
    figure.colorbar(image, ax=axes[:count].tolist(), shrink=0.8, label="texel error")
    if title:
        figure.suptitle(title)
    return _png(figure)


def convergence_plot(panels: Sequence[tuple[str, np.ndarray, np.ndarray]], *,
                     title: str = "") -> bytes:
    """Histograms of iterations per pixel, converged and not converged pixels stacked."""
    if not panels:
        raise ValueError("no maps to plot")
    figure = _figure(7.5, 3.8)
    ax = figure.subplots()
    top = max(int(np.max(iterations)) for _, iterations, _ in panels)
    bins = np.arange(0, top + 2) - 0.5
    for label, iterations, converged in panels:
        counts, _ = np.histogram(iterations, bins=bins)
        missed, _ = np.histogram(iterations[~converged], bins=bins)
        share = 100.0 * float(np.mean(~converged))
        (line,) = ax.step(bins[:-1] + 0.5, counts / iterations.size * 100.0, where="mid",
                          label=f"{label} ({share:.1f} % not converged)")
        if missed.any():
            ax.step(bins[:-1] + 0.5, missed / iterations.size * 100.0, where="mid",
                    linestyle=":", color=line.get_color())
    ax.set_xlabel("iterations per pixel (dotted: pixels that did not converge)")
    ax.set_ylabel("pixels (%)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title)
    return _png(figure)
