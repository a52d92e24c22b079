"""The kernels' one-off compilation that `make test` runs first (reliefkit._precompile)."""

from __future__ import annotations

import reliefkit as rk
from reliefkit import _precompile


def test_every_method_is_compiled_on_a_plane_and_a_sphere():
    jobs = _precompile._jobs()
    assert ("curved_truth", "sphere") in jobs
    for name in rk.methods():
        assert (name, "plane") in jobs and (name, "sphere") in jobs
    assert len(jobs) == len(set(jobs))


def test_a_job_renders_its_frame():
    method, surface, seconds = _precompile._render(("iterative_robust", "sphere"))
    assert (method, surface) == ("iterative_robust", "sphere") and seconds > 0
