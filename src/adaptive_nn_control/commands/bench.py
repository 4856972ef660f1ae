"""Benchmark: ``python -m adaptive_nn_control bench [--json FILE] [--quick]``.

Prints, and writes as JSON, the figures that decide how fast the method
runs, all measured in one run on this machine (medians of repeats):

- ``rhs_us``: microseconds per closed-loop right-hand side of the paper's
  example: through ``ct.interconnect``; fused (:func:`fused_closed_loop`);
  compiled (the engine's loop); a plain hand-written numpy version of the
  same closed loop; python-control's own cost of the same interconnection
  with trivial blocks; and scipy's ``solve_ivp`` floor (a trivial
  right-hand side of the same size);
- ``paper_run``: the 60 s paper run on every path (``ct.input_output_response``
  on the interconnection and on the fused loop, the compiled engine on
  both), with wall time, evaluations, microseconds per evaluation and the
  ratio of each to the fused python-control path;
- ``loops``: the loop shapes a python-control user builds around the
  package's blocks (a baseline, a reference model, a fault, a nominal
  model, two controllers, the arm), each on python-control and on the
  compiled engine (:mod:`~adaptive_nn_control.commands.bench_loops`);
- ``startup``: the engine's cold compile (a new process, an empty cache)
  and a second process's time to its first result (the cache on disk);
- ``solvers``: evaluations and accuracy of candidate solver settings
  against a tight reference (how :data:`DEFAULT_SOLVER` was chosen), on the
  compiled engine;
- ``scaling``: cost per evaluation for n in {1, 2, 4, 8} and k in
  {32, 128, 512} basis functions per network, with the fitted exponent;
- ``memory``: peak Python allocations of a run, and the process's peak RSS;
- ``sweep``: a Monte Carlo sweep of the paper's example (seeded
  perturbations of x0 and of the plant), one run after another and on the
  default process pool, with a check that the two tables are identical.

The benchmark measures; it asserts nothing. Timed tests are flaky on shared
machines, so targets are checked by reading these figures.

This module is the command; the measurements are in
:mod:`~adaptive_nn_control.commands.bench_engine` (the loop: right-hand
side, paper runs, start-up, progress reports) and
:mod:`~adaptive_nn_control.commands.bench_scaling` (solvers, scaling, memory,
sweep); the table of docs/performance.md in
:mod:`~adaptive_nn_control.commands.bench_table`.
"""

import argparse
import json
import os
import platform
import sys

import control as ct
import numpy as np
import scipy

from .._checks import flag
from . import readme as _readme
from .bench_loops import loop_section
from .bench_engine import _paper_runs, _report_cost, _rhs_section, _sampled_run, _startup
from .bench_scaling import _memory_section, _scaling_section, _solver_section, _sweep_section
from .output import atomic_write_text, check_output_file

__all__ = ["run_benchmark", "main"]

#: The committed figures (``make bench`` writes the first; the second is the
#: same command run on the code before the compiled kernel, commit 259fde0).
RESULTS_NOW = "docs/results/bench.json"
RESULTS_BEFORE = "docs/results/bench_before.json"


def run_benchmark(quick=False, echo=print, solvers=True, sweep=True, startup=True):
    """Run every measurement; returns a JSON-ready dict.

    ``quick`` shrinks every size (a smoke test); ``solvers``, ``sweep`` and
    ``startup`` False skip the solver study, the sweep and the start-up
    timing.
    """
    quick, solvers = flag(quick, "quick"), flag(solvers, "solvers")
    sweep, startup = flag(sweep, "sweep"), flag(startup, "startup")
    from ..studies.paper import paper_example
    number, repeat = (200, 3) if quick else (2000, 7)
    T = 2.0 if quick else 60.0
    res = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                       "scipy": scipy.__version__, "control": ct.__version__,
                       "cpus": os.cpu_count(), "platform": platform.platform()},
           "quick": bool(quick)}
    res["rhs_us"] = _rhs_section(paper_example(T=T), number, repeat, echo)
    res["paper_run"] = _paper_runs(T, "exact", echo) + _paper_runs(T, "smooth", echo)
    res["sampled"] = _sampled_run(T, 0.01, echo)
    res["reports"] = _report_cost(T, echo)
    res["loops"] = loop_section(quick, echo)
    if startup:
        res["startup"] = _startup(echo)
    if solvers:
        res["solvers"] = _solver_section(quick, echo)
    res["scaling"] = _scaling_section(quick, number, repeat, echo)
    res["memory"] = _memory_section(T, echo)
    if sweep:
        res["sweep"] = _sweep_section(quick, echo)
    return res


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m adaptive_nn_control bench")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--quick", action="store_true", help="small sizes (smoke test)")
    parser.add_argument("--no-solvers", action="store_true", help="skip the solver study")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep timing")
    parser.add_argument("--no-startup", action="store_true",
                        help="skip the start-up timing (cold compile, cached start)")
    parser.add_argument("--table", action="store_true",
                        help="measure nothing: write the performance table (docs/performance.md) "
                             "and the README's headline from docs/results/")
    args = parser.parse_args(argv)
    if args.table:
        files = _readme.update(".")            # the table, and the README's headline from it
        print(f"wrote the generated blocks of {', '.join(files)}")
        return 0
    if args.json:                                # before the benchmark's minutes, not after
        check_output_file(args.json, "--json")
    res = run_benchmark(quick=args.quick, solvers=not args.no_solvers,
                        sweep=not args.no_sweep, startup=not args.no_startup)
    if args.json:
        atomic_write_text(args.json, json.dumps(res, indent=2, default=float))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":                       # pragma: no cover
    sys.exit(main())
