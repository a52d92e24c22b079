"""The kernels' one-off compilation that `make test` runs first (reliefkit._precompile)."""

from __future__ import annotations

import subprocess
import sys

import reliefkit as rk
from reliefkit import _precompile


def test_every_method_is_compiled_on_a_plane_and_a_sphere():
    jobs = _precompile._jobs()
    assert ("curved_truth", "sphere") in jobs and ("maps", "plane") in jobs
    for name in rk.methods():
        assert (name, "plane") in jobs and (name, "sphere") in jobs
    assert ("pom", "silhouettes") in jobs and ("flat", "silhouettes") not in jobs
    assert len(jobs) == len(set(jobs))


def test_a_job_renders_its_frame():
    method, surface, seconds = _precompile._render(("iterative_robust", "sphere"))
    assert (method, surface) == ("iterative_robust", "sphere") and seconds > 0


def test_the_jobs_call_every_kernel_with_one_set_of_types(tmp_path):
    """A kernel the jobs miss is compiled later by every process that needs it, and one called
    with two sets of argument types (a writable input here, a read-only one there) is compiled
    twice; in a fresh process every kernel has one signature after the jobs."""
    script = (
        "import importlib, pkgutil, reliefkit\n"
        "from reliefkit import _numba, _precompile\n"
        "for job in _precompile._jobs():\n"
        "    _precompile._render(job)\n"
        "for module in pkgutil.walk_packages(reliefkit.__path__, 'reliefkit.'):\n"
        "    if not module.name.endswith('__main__'):\n"
        "        importlib.import_module(module.name)\n"
        "for k in _numba.KERNELS:\n"
        "    print(f'{k.py_func.__module__}.{k.__name__} {len(k.signatures)}')\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=900, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    counts = dict(line.rsplit(" ", 1) for line in done.stdout.splitlines())
    assert len(counts) >= 20  # every module's kernels were found
    assert {name: n for name, n in counts.items() if n != "1"} == {}


def test_the_kernels_cache_is_the_one_the_precompilation_fills():
    """pytest imports numba before reliefkit (for a warning filter), and a numba imported first
    would keep its default cache (__pycache__ beside the sources, empty in a fresh checkout)."""
    from reliefkit import _numba

    folder = _numba._cache_dir()
    assert sys.modules["numba"].config.CACHE_DIR == str(folder)
    for dispatcher in _numba.KERNELS:
        assert dispatcher._cache._cache_path.startswith(str(folder))
