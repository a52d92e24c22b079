"""Kendall's coefficient of concordance W, corrected for ties, and its chi-square test.

m raters each rank the same n items (1 = first, here "most realistic"); tied items share the
mean of the ranks they span (mid-ranks: 1, 2.5, 2.5, 4). With ``R_i`` the rank sum of item i,
``S = Σ (R_i − m(n + 1)/2)²`` and, for rater j, ``T_j = Σ (t³ − t)`` over its groups of t tied
items,

    W = 12·S / (m²·(n³ − n) − m·Σ_j T_j)                 (Kendall & Babington Smith 1939)

and ``χ² = m·(n − 1)·W`` with n − 1 degrees of freedom, which is exactly Friedman's statistic
with its own tie correction. This is the statistic behind the paper's W = 0.708 over 40 raters.

References
----------
.. [1] M. G. Kendall, B. Babington Smith, "The problem of m rankings", Ann. Math. Statist. 10
       (1939) 275–287.
.. [2] S. Siegel, N. J. Castellan, *Nonparametric Statistics for the Behavioral Sciences*, 2nd
       ed., McGraw-Hill 1988, §9.4 (W with the correction for ties).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import stats as _scipy_stats

from .study import STUDY_FILE

__all__ = ["Concordance", "check_ranking", "kendall_w", "read_rankings_csv", "summary",
           "to_table"]

#: a CSV whose first header cell is one of these has a rater label column, not an item
RATER_COLUMNS = ("rater", "participant", "judge")


@dataclass(frozen=True)
class Concordance:
    """Kendall's W over m rankings of n items, with the chi-square test of ``W = 0``.

    Attributes
    ----------
    items : tuple of str
        Item names, in input order.
    raters : int
        m, the number of rankings.
    w : float
        Kendall's W corrected for ties (equal to ``w_uncorrected`` when there are none).
    w_uncorrected : float
        W without the tie correction, ``12·S / (m²·(n³ − n))``.
    chi2, df, p_value : float, int, float
        ``m·(n − 1)·W``, ``n − 1`` and the upper tail of the chi-square distribution there.
    rank_sums, mean_ranks : ndarray
        Per item, in input order; a lower mean rank is a better place.
    ties : float
        ``Σ_j T_j``, the tie term of the denominator (0 without ties).
    """

    items: tuple[str, ...]
    raters: int
    w: float
    w_uncorrected: float
    chi2: float
    df: int
    p_value: float
    rank_sums: npt.NDArray[np.float64]
    mean_ranks: npt.NDArray[np.float64]
    ties: float

    @property
    def order(self) -> tuple[str, ...]:
        """Items from the best (lowest mean rank) to the worst; equal means keep input order."""
        return tuple(self.items[i] for i in np.argsort(self.mean_ranks, kind="stable"))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {
            "items": list(self.items),
            "raters": self.raters,
            "n_items": len(self.items),
            "w": self.w,
            "w_uncorrected": self.w_uncorrected,
            "chi2": self.chi2,
            "df": self.df,
            "p_value": self.p_value,
            "ties": self.ties,
            "rank_sums": {k: float(v) for k, v in zip(self.items, self.rank_sums, strict=True)},
            "mean_ranks": {k: float(v) for k, v in zip(self.items, self.mean_ranks, strict=True)},
            "order": list(self.order),
        }


def check_ranking(values: npt.ArrayLike, *, where: str = "ranking") -> npt.NDArray[np.float64]:
    """``values`` as a float array if it is a ranking of its n items with ties as mid-ranks.

    A ranking is valid when it equals its own mid-ranking (``scipy.stats.rankdata`` with
    ``method="average"``): ``[1, 2, 3]``, ``[2, 1, 3]``, ``[1, 2.5, 2.5, 4]``, ``[2, 2, 2]``.
    Scores are not re-ranked: ``[1, 2, 2, 4]`` (competition ranking) or ``[1, 2, 2, 3]`` (dense
    ranking) are refused, and the message shows the mid-ranks with the same order, so that a
    reversed score scale or a typing slip never passes unseen.

    Raises
    ------
    ValueError
        Naming ``where`` when a value is not finite or the row is not a mid-ranking.
    """
    row = np.asarray(values, dtype=np.float64)
    if row.ndim != 1 or row.size < 2:
        raise ValueError(f"{where}: a ranking needs at least 2 items, got {row.size}")
    if not np.all(np.isfinite(row)):
        raise ValueError(f"{where}: ranks must be finite numbers")
    expected = _scipy_stats.rankdata(row, method="average")
    if not np.allclose(row, expected, rtol=0.0, atol=1e-9):
        shown = ", ".join(f"{v:g}" for v in row)
        fixed = ", ".join(f"{v:g}" for v in expected)
        raise ValueError(f"{where}: [{shown}] is not a ranking of {row.size} items with ties as "
                         f"mid-ranks (the same order as mid-ranks is [{fixed}])")
    return expected


def kendall_w(ranks: npt.ArrayLike, items: Sequence[str] | None = None) -> Concordance:
    """Kendall's coefficient of concordance of m rankings of n items, corrected for ties.

    Parameters
    ----------
    ranks : array_like, shape (m, n)
        Row j is rater j's ranking of the n items: 1 = best, ties as mid-ranks (each row is
        checked with :func:`check_ranking`).
    items : sequence of str, optional
        Item names (default ``"1" … "n"``).

    Returns
    -------
    Concordance
        W, the chi-square statistic ``m·(n − 1)·W`` on ``n − 1`` degrees of freedom and its
        p-value, rank sums, mean ranks and the item order.

    Raises
    ------
    ValueError
        Fewer than 2 raters or 2 items, a row that is not a ranking, or every rater tying every
        item (W is then undefined).

    Notes
    -----
    The p-value uses the chi-square approximation, which is close for m·(n − 1) large; for very
    few raters and items an exact table (Siegel & Castellan 1988, Table T) is more accurate.

    References
    ----------
    .. [1] M. G. Kendall, B. Babington Smith, Ann. Math. Statist. 10 (1939) 275–287.

    Examples
    --------
    >>> round(kendall_w([[1, 2, 3], [1, 3, 2], [2, 1, 3]]).w, 4)
    0.4444
    """
    table = np.asarray(ranks, dtype=np.float64)
    if table.ndim != 2:
        raise ValueError(f"ranks must be a 2-D table (raters × items), got shape {table.shape}")
    m, n = table.shape
    if n < 2:
        raise ValueError(f"Kendall's W needs at least 2 items, got {n}")
    if m < 2:
        raise ValueError(f"Kendall's W needs at least 2 raters, got {m}")
    names = tuple(str(i + 1) for i in range(n)) if items is None else tuple(map(str, items))
    if len(names) != n:
        raise ValueError(f"{len(names)} item names for {n} items")
    if len(set(names)) != n:
        raise ValueError("item names must be distinct")
    finite = np.all(np.isfinite(table), axis=1)
    expected = _scipy_stats.rankdata(np.where(finite[:, None], table, 0.0), method="average",
                                     axis=1)
    valid = finite & np.all(np.abs(table - expected) <= 1e-9, axis=1)
    if not np.all(valid):
        j = int(np.argmin(valid))
        check_ranking(table[j], where=f"rater {j + 1}")  # raises with the row's own message
    table = expected

    rank_sums = table.sum(axis=0)
    s = float(np.sum((rank_sums - m * (n + 1) / 2.0) ** 2))
    # mid-ranks of one rater satisfy Σ(r − (n+1)/2)² = (n³ − n − Σ(t³ − t))/12, so the tie
    # term follows from the rows' spread (exact: mid-ranks are multiples of 1/2)
    spread = np.sum((table - (n + 1) / 2.0) ** 2, axis=1)
    ties = float(np.sum((n**3 - n) - 12.0 * spread))
    full = m * m * (n**3 - n)
    denominator = full - m * ties
    if denominator <= 0.0:
        raise ValueError("every rater tied every item: Kendall's W is undefined")
    w = 12.0 * s / denominator
    # rounding can put a perfect agreement a hair above 1
    w = min(max(w, 0.0), 1.0)
    chi2 = m * (n - 1) * w
    df = n - 1
    return Concordance(
        items=names,
        raters=m,
        w=w,
        w_uncorrected=min(12.0 * s / full, 1.0),
        chi2=chi2,
        df=df,
        p_value=float(_scipy_stats.chi2.sf(chi2, df)),
        rank_sums=rank_sums,
        mean_ranks=rank_sums / m,
        ties=ties,
    )


def read_rankings_csv(path: str | os.PathLike[str]) -> tuple[tuple[str, ...], np.ndarray]:
    """Item names and the (m, n) rank table of a rankings CSV.

    The header row names the items; each further row is one rater's ranks (1 = best, ties as
    mid-ranks, checked by :func:`check_ranking`). A first column headed ``rater``,
    ``participant`` or ``judge`` labels the rows and is not an item. Blank lines are skipped.

    Raises
    ------
    ValueError
        Naming the line of a row with a missing, extra or non-numeric cell, or that is not a
        ranking; an empty file; duplicate or empty item names; a file that is not CSV text
        (binary, not UTF-8, a header of fewer than two items).
    """
    source = Path(path)
    with source.open("rb") as raw:
        if b"\x00" in raw.read(64 * 1024):  # text never holds NUL bytes; images, databases do
            raise ValueError(_not_csv(source, "it holds binary data"))
    try:
        return _read_rankings(source)
    except UnicodeDecodeError:
        raise ValueError(_not_csv(source, "it is not UTF-8 text")) from None
    except csv.Error as error:
        raise ValueError(_not_csv(source, str(error))) from None


def _not_csv(source: Path, reason: str) -> str:
    message = f"{source} is not a CSV or study file: {reason}"
    # a file of a study (its database, one of its images): name the study instead
    study = next((folder for folder in source.resolve().parents[:2]
                  if (folder / STUDY_FILE).is_file()), None)
    if study is not None:
        message += f" (for the study's answers, give its directory {study})"
    return message


def _read_rankings(source: Path) -> tuple[tuple[str, ...], np.ndarray]:
    with source.open(newline="", encoding="utf-8-sig") as handle:
        reader = csv.reader(handle)
        header: list[str] | None = None
        rows: list[np.ndarray] = []
        labelled = False
        for cells in reader:
            if not any(cell.strip() for cell in cells):
                continue
            line = reader.line_num
            if header is None:
                header = [cell.strip() for cell in cells]
                labelled = header[0].lower() in RATER_COLUMNS
                if labelled:
                    header = header[1:]
                if any(not name for name in header):
                    raise ValueError(f"{source}: line {line}: an item name in the header is empty")
                if len(set(header)) != len(header):
                    raise ValueError(f"{source}: line {line}: item names in the header repeat")
                if len(header) < 2:
                    raise ValueError(_not_csv(source, f"line {line} names {len(header)} "
                                              "item(s), and Kendall's W needs at least 2"))
                continue
            values = cells[1:] if labelled else cells
            label = f"{source}: line {line}"
            if labelled:
                label += f" (rater {cells[0].strip()!r})"
            if len(values) != len(header):
                raise ValueError(f"{label}: {len(values)} ranks for {len(header)} items")
            numbers = []
            for name, cell in zip(header, values, strict=True):
                try:
                    number = float(cell)
                except ValueError:
                    number = math.nan
                if not cell.strip() or not math.isfinite(number):
                    shown = cell.strip() or "empty"
                    raise ValueError(f"{label}: the rank of {name!r} is {shown!r}, not a number")
                numbers.append(number)
            rows.append(check_ranking(numbers, where=label))
    if header is None:
        raise ValueError(f"{source}: empty file (expected a header row naming the items)")
    if not rows:
        raise ValueError(f"{source}: no rankings below the header")
    return tuple(header), np.vstack(rows)


def summary(result: Concordance) -> str:
    """One line: W (and uncorrected W), the chi-square test, m and n."""
    return (f"W = {result.w:.4f} (uncorrected {result.w_uncorrected:.4f}), "
            f"χ² = {result.chi2:.4f}, df = {result.df}, p = {result.p_value:.4g}, "
            f"m = {result.raters} raters, n = {len(result.items)} items")


def to_table(result: Concordance, *, title: str = "Kendall's W"):
    """A ``rich`` table of the result: one row per item in rank order (see :func:`summary`)."""
    from rich.table import Table

    table = Table(title=title)
    for column in ("place", "item", "mean rank", "rank sum"):
        table.add_column(column, justify="left" if column == "item" else "right")
    index = {name: i for i, name in enumerate(result.items)}
    for name in result.order:
        i = index[name]
        # items with equal mean ranks share their place
        place = 1 + int(np.sum(result.mean_ranks < result.mean_ranks[i] - 1e-12))
        table.add_row(str(place), name, f"{result.mean_ranks[i]:.3f}",
                      f"{result.rank_sums[i]:g}")
    return table
