"""The sliding-share study's command: ``python -m adaptive_nn_control.commands.sliding_share``.

Runs :func:`~adaptive_nn_control.studies.sliding_share.run_study` (the
study of the paper's third claim), writes its result as JSON (the committed
full run is :data:`~adaptive_nn_control.studies.sliding_share.RESULT`),
prints its markdown, or rewrites the generated blocks of the project's
pages; :func:`update_readme` puts the study's paragraph between its
markers (:data:`README_START`, :data:`README_END`) in a text::

    python -m adaptive_nn_control.commands.sliding_share --json docs/results/sliding_share.json
"""

import argparse
import json

from . import blocks as _blocks
from . import readme as _readme
from .output import atomic_write_text, check_output_file
from ..studies.sliding_share import FAST_CASES, RESULT, run_study, sliding_share_markdown

__all__ = ["README_START", "README_END", "update_readme", "main"]

#: The markers of the text written by :func:`update_readme`.
README_START = _blocks.start_marker("sliding-mode share")
README_END = _blocks.end_marker("sliding-mode share")


def update_readme(readme, result):
    """``readme``'s text with :func:`sliding_share_markdown` between the markers."""
    _blocks.check_markers(readme, "sliding-mode share")
    return _blocks.replace_block(readme, "sliding-mode share", sliding_share_markdown(result))


def main(argv=None):
    """The command ``python -m adaptive_nn_control.commands.sliding_share``.

    ``--fast``: only :data:`FAST_CASES`; ``--json FILE``: write the result
    (checked before the runs); ``--markdown``: print that text;
    ``--readme``: run nothing, rewrite the generated blocks
    from :data:`RESULT`.
    """
    parser = argparse.ArgumentParser(prog="python -m adaptive_nn_control.commands.sliding_share")
    parser.add_argument("--fast", action="store_true", help=f"only the cases {FAST_CASES}")
    parser.add_argument("--json", metavar="FILE", help="write the result as JSON")
    parser.add_argument("--markdown", action="store_true",
                        help="print the paragraph of docs/paper_example.md's and table")
    parser.add_argument("--readme", action="store_true",
                        help=f"run nothing: rewrite the generated text from {RESULT}")
    args = parser.parse_args(argv)
    if args.readme:
        files = _readme.update(".")            # docs/paper_example.md, the README's headline
        print(f"wrote the generated blocks of {', '.join(files)}")
        return 0
    if args.json:                                # before the runs, not after
        check_output_file(args.json, "--json")
    result = run_study(fast=args.fast)
    if args.json:
        atomic_write_text(args.json, json.dumps(result, indent=1) + "\n")
        print(f"wrote {args.json}")
    if args.markdown:
        print(sliding_share_markdown(result))
    return 0


if __name__ == "__main__":                       # pragma: no cover
    raise SystemExit(main())
