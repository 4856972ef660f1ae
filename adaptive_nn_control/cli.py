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
    sub.add_parser("bench", add_help=False,
                   help="benchmark: every path's cost, start-up, solvers, scaling, memory, "
                        "sweeps (options: bench --help)")
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:                  # the benchmark parses its own options
        from .studies.bench import main as bench_main
        return bench_main(argv[1:])
    args = parser.parse_args(argv)
    if args.command in (None, "reproduce"):
        from .studies.reproduce import reproduce
        reproduce(out=getattr(args, "out", "out"), T=getattr(args, "T", 60.0))
        return 0
    if args.command == "compare":
        from .studies.compare import compare_main
        compare_main(out=args.out, T=args.T)
        return 0
    parser.error(f"unknown command {args.command!r}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
