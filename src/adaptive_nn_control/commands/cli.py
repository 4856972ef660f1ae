"""Command line: ``python -m adaptive_nn_control reproduce|compare|readme|bench|warmup``.

Exit status: 0 when the command is done; 2 for bad usage (an unknown command
or option, or an argument the command refuses, such as ``--T 0`` or an
``--out`` that is a file), checked before any simulation; 1 when the run
fails (the simulation, or a file that cannot be written); 130 when
interrupted (Ctrl-C). Each error is one line on stderr; a bug in the
package still shows its traceback.
"""

import argparse
import sys

from .output import GRID_DT, MAX_FINAL_TIME

__all__ = ["main"]

PROG = "python -m adaptive_nn_control"

#: What an interrupted reproduce or compare leaves (see commands/output.py).
INTERRUPTED = ("interrupted; a run moves its files into place only when all are written, "
               "so the output folder keeps the files of the earlier run")


def _parser():
    t_help = f"final time in s, {GRID_DT:g} to {MAX_FINAL_TIME:g} (default 60)"
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Stable local neural control of uncertain systems (the paper's example).")
    sub = parser.add_subparsers(dest="command")
    rep = sub.add_parser("reproduce", help="reproduce the paper's example (default)")
    rep.add_argument("--out", default="out", help="output folder (default ./out)")
    rep.add_argument("--T", type=float, default=60.0, help=t_help)
    cmp_ = sub.add_parser("compare", help="effort-matched comparison: the neural controller "
                                          "against LQR, gain scheduling and ablations, "
                                          "Pareto fronts on three plants")
    cmp_.add_argument("--out", default="out/compare", help="output folder (default ./out/compare)")
    cmp_.add_argument("--T", type=float, default=None,
                      help=f"final time in s for every study, {GRID_DT:g} to "
                           f"{MAX_FINAL_TIME:g} (default: each study's own)")
    cmp_.add_argument("--quick", action="store_true",
                      help="three aggressiveness levels instead of seven")
    cmp_.add_argument("--studies", nargs="+", default=None,
                      help="which plants (default all: paper short-period rigid-body)")
    cmp_.add_argument("--json", default=None, dest="json_path",
                      help="also write the compact result file (docs/results/compare.json)")
    sub.add_parser("readme", help="rewrite the generated blocks of the README and the docs "
                                  "pages from the result files in docs/results/ (run in the "
                                  "project's folder)")
    sub.add_parser("warmup", help="compile the package's compiled code ahead of time (for an "
                                  "image, or each Dask worker) and say where it is cached")
    sub.add_parser("bench", add_help=False,
                   help="benchmark: every path's cost, start-up, solvers, scaling, memory, "
                        "sweeps (options: bench --help)")
    return parser


def _reproduce(args):
    from .reproduce import reproduce
    reproduce(out=args.out, T=args.T)
    return 0


def _compare(args):
    from .compare import compare_main
    compare_main(out=args.out, T=args.T, quick=args.quick, studies=args.studies,
                 json_path=args.json_path)
    return 0


def _readme(args):
    from .readme import update
    files = update(".")
    print(f"wrote the generated blocks of {', '.join(files)}")
    return 0


def _warmup(args):
    from .warmup import warmup
    warmup()
    return 0


def _bench(argv):
    from .bench import main as bench_main
    return bench_main(argv)


def _exit_status(exc):
    """The status of argparse's SystemExit (0 for --help, 2 for a bad option)."""
    return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)


def _fail(command, message, status):
    """Print ``message`` as one line on stderr; return ``status``."""
    print(f"{PROG} {command}: error: {' '.join(str(message).split())}", file=sys.stderr)
    return status


def _run(command, job):
    """Run ``job()``; the errors a user can cause become one line and an exit status."""
    from ..sim.simulate import SimulationError
    from .output import UsageError
    try:
        status = job()
    except SystemExit as exc:                  # the bench's own parser
        return _exit_status(exc)
    except UsageError as exc:
        return _fail(command, exc, 2)
    except SimulationError as exc:
        return _fail(command, f"the simulation failed: {exc}", 1)
    except OSError as exc:                     # a file that cannot be read or written
        return _fail(command, exc, 1)
    except KeyboardInterrupt:
        return _fail(command, INTERRUPTED if command in ("reproduce", "compare")
                     else "interrupted", 130)
    return 0 if status is None else status


def main(argv=None):
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:                  # the benchmark parses its own options
        return _run("bench", lambda: _bench(argv[1:]))
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:
        return _exit_status(exc)
    if args.command is None:                   # no command: reproduce, with its defaults
        args = _parser().parse_args(["reproduce"])
    job = {"reproduce": _reproduce, "compare": _compare, "readme": _readme,
           "warmup": _warmup}[args.command]
    return _run(args.command, lambda: job(args))


if __name__ == "__main__":
    sys.exit(main())
