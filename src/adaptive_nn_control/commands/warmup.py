"""Compile ahead of time: ``python -m adaptive_nn_control warmup``.

numba compiles the package's kernel the first time a process needs it and
caches the machine code on disk, so only the first run on a machine (or
after an upgrade, or with a new cache folder) pays for the compile. This
command pays it at once for every path the package ships: the compiled
engine's continuous and sampled-data loops, the graph engine and each kind
of block (the benchmark's loop shapes), the python-control blocks'
calls into the kernel (continuous and sampled), the law's evaluation from
Python, and the hand-written plants. Run it when an image is built, or once
per Dask worker whose cache is not shared.

Where the cache lives is numba's rule: the folder ``NUMBA_CACHE_DIR`` names,
if set; else a ``__pycache__`` folder beside each of the package's source
files, when that is writable; else a per-user folder under
``~/.cache/numba`` (or ``NUMBA_CACHE_DIR``'s default on the platform). Point
every worker's ``NUMBA_CACHE_DIR`` at one shared folder to compile once for
all; the cache is specific to the CPU kind (``NUMBA_CPU_NAME``) and to the
versions of numba and Python.

A user's own plant (``control_affine_plant`` or ``mechanical_plant`` from
numpy functions) is compiled when a run first needs it, in every process:
its functions are the user's, so there is nothing to compile ahead.
"""

import time

import numpy as np

__all__ = ["warmup", "cache_location"]


def cache_location():
    """The folder where numba keeps the package's compiled code (as numba's locator finds
    it: ``NUMBA_CACHE_DIR`` when it can be used, else its fallbacks)."""
    from numba.core.caching import FunctionCache
    from ..law import kernel
    return FunctionCache(kernel.law_fresh.py_func)._cache_path


def _steps():
    """``(label, job)``: one small run per compiled path."""
    from ..plants import compiled
    from ..sim.simulate import simulate
    from ..studies.paper import paper_example

    def continuous():
        ex = paper_example(T=0.2)
        simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="compiled")

    def sampled():
        ex = paper_example(T=0.2, Ts=0.01)
        simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="compiled")

    def python_control():
        for Ts in (None, 0.01):
            ex = paper_example(T=0.05, Ts=Ts)
            simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="python-control")

    def evaluation():
        ex = paper_example(T=0.05)
        law = ex.ctrl.law
        x, xc = ex.X0[:law.n], ex.X0[-law.nstates:]         # the plant's states come first
        law.evaluate(xc, x, x, np.zeros(law.n), ex.ctrl.params)
        law.features(x)

    def plants():
        for name in ("paper_rhs", "short_period_rhs", "rigid_body_rhs", "two_link_arm_rhs"):
            compiled.callback(name)

    def graph():
        from .bench_loops import loop_shapes
        for _, sys, t, U, X0 in loop_shapes(T=0.2):
            simulate(sys, t[:3], U[:, :3], X0, engine="auto", domain="ignore")

    return [("compiled engine, continuous loop", continuous),
            ("compiled engine, sampled-data loop", sampled),
            ("python-control blocks (continuous and sampled)", python_control),
            ("the law evaluated from Python", evaluation),
            ("the hand-written plants", plants),
            ("the graph engine and every kind of block", graph)]


def warmup(echo=print):
    """Compile (or load from the cache) every compiled path; returns seconds per step."""
    times = {}
    for label, job in _steps():
        t0 = time.perf_counter()
        job()
        times[label] = time.perf_counter() - t0
        echo(f"{label}: {times[label]:.1f} s")
    echo(f"compiled code cached in {cache_location()}")
    return times
