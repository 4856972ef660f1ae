"""Command line: ``python -m adaptive_nn_control reproduce|compare|bench``."""

import argparse
import sys

__all__ = ["main"]


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m adaptive_nn_control",
        description="Stable local neural control of uncertain systems (the paper's example).")
    sub = parser.add_subparsers(dest="command")
    rep = sub.add_parser("reproduce", help="reproduce the paper's example (default)")
    rep.add_argument("--out", default="out", help="output folder (default ./out)")
    rep.add_argument("--T", type=float, default=60.0, help="final time in s (default 60)")
    cmp_ = sub.add_parser("compare", help="neural controller against LQR, gain scheduling "
                                          "and ablations, on three scenarios")
    cmp_.add_argument("--out", default="out/compare", help="output folder (default ./out/compare)")
    cmp_.add_argument("--T", type=float, default=60.0, help="final time in s (default 60)")
    ben = sub.add_parser("bench", help="benchmark: cost per right-hand side, solver "
                                       "evaluations, scaling, memory, sweeps")
    ben.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    ben.add_argument("--quick", action="store_true", help="small sizes (a smoke test)")
    ben.add_argument("--no-solvers", action="store_true", help="skip the solver study")
    ben.add_argument("--no-sweep", action="store_true", help="skip the sweep timing")
    ben.add_argument("--no-startup", action="store_true",
                     help="skip the start-up timing (cold compile, cached start)")
    ben.add_argument("--table", action="store_true",
                     help="write the README's performance table from docs/results/")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.command in (None, "reproduce"):
        from .studies.reproduce import reproduce
        reproduce(out=getattr(args, "out", "out"), T=getattr(args, "T", 60.0))
        return 0
    if args.command == "compare":
        from .studies.compare import compare_main
        compare_main(out=args.out, T=args.T)
        return 0
    if args.command == "bench":
        from .studies.bench import main as bench_main
        return bench_main((["--json", args.json] if args.json else [])
                          + (["--quick"] if args.quick else [])
                          + (["--no-solvers"] if args.no_solvers else [])
                          + (["--no-sweep"] if args.no_sweep else [])
                          + (["--no-startup"] if args.no_startup else [])
                          + (["--table"] if args.table else []))
    parser.error(f"unknown command {args.command!r}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
