"""Evaluation: error against ``exact``, cost, image metrics, sweeps, plots, reports, claims.

A sweep, from a spec file (``docs/evaluation.md``) to a results database::

    from reliefkit.evaluate import SweepSpec, run_sweep
    spec = SweepSpec.from_toml("sweep.toml")
    run_sweep(spec, "results.db")
"""

from __future__ import annotations

from . import metrics
from .claims import Claim, evaluate_claims, target_table
from .motion import Swimming, swimming
from .report import write_report
from .spec import Cell, MethodGrid, SweepSpec, spec_from_args
from .store import ResultStore
from .sweep import SweepSummary, run_sweep

__all__ = [
    "Cell",
    "Claim",
    "MethodGrid",
    "ResultStore",
    "SweepSpec",
    "SweepSummary",
    "Swimming",
    "evaluate_claims",
    "metrics",
    "run_sweep",
    "spec_from_args",
    "swimming",
    "target_table",
    "write_report",
]
