"""Small helpers shared by the labs in ``examples/``: the claim, the table, the numbers.

A lab states one claim in one sentence at the top of its docstring
(``Claim: ...``), prints the numbers behind it as a small table and returns
them as a plain dict of floats and lists of floats, so that a test asserts
the claim from the numbers the lab itself computed, and the text and the
numbers cannot drift apart unnoticed.

- :func:`claim_of` reads the claim out of a lab's docstring (a test holds
  it equal to the lab's ``CLAIM``, which the lab prints; a constant, since
  a lab opened as a notebook has no module docstring);
- :func:`check_lab_args` checks the ``fast`` and ``out`` arguments of a
  lab's ``main``, and :func:`run_lab` runs it from a command line, a
  notebook or the documentation's gallery;
- :func:`format_table` lays out columns of numbers as a plain-text table;
- :func:`plain_numbers` turns a lab's results into JSON-ready floats and
  lists, refusing NaN and inf.
"""

import argparse
import math
import numbers
import os
import re
import sys

import numpy as np

from .._checks import flag

__all__ = ["claim_of", "check_lab_args", "run_lab", "format_table", "plain_numbers",
           "FAST_ENV", "OUT_ENV"]

#: Environment variables a lab reads where its command line is not its own (a
#: notebook's kernel, the documentation's gallery): "1" for the fast mode, and the
#: folder of its figures.
FAST_ENV = "ADAPTIVE_NN_CONTROL_FAST"
OUT_ENV = "ADAPTIVE_NN_CONTROL_OUT"

#: How a lab's docstring begins.
CLAIM_PREFIX = "Claim: "

#: A sentence break inside a claim: an end mark, blanks, then a capital letter.
_SENTENCE_BREAK = re.compile(r"[.!?]\s+[A-Z]")


def _shown(value, limit=80):
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _is_title(paragraph):
    """Whether a paragraph is a reST title: one line over an underline of = or -."""
    lines = paragraph.strip().splitlines()
    return (len(lines) == 2 and len(lines[1]) >= len(lines[0].rstrip())
            and set(lines[1].strip()) <= {"=", "-"} and lines[1].strip() != "")


def claim_of(doc):
    """The claim of a lab: the first paragraph of its docstring, after ``"Claim: "``.

    Parameters
    ----------
    doc : str
        The lab's module docstring. Its first paragraph (after a reST title,
        if it has one, for the gallery) must start with ``"Claim: "`` and be
        one sentence, ending with a full stop.

    Returns
    -------
    str
        The sentence without the prefix, its line breaks joined by single
        blanks.

    Examples
    --------
    >>> claim_of('''Claim: a thicker boundary
    ... layer lowers chattering.
    ...
    ... The rest of the docstring.''')
    'a thicker boundary layer lowers chattering.'
    """
    if not isinstance(doc, str):
        raise TypeError(f"doc: expected a lab's docstring (a str); received {_shown(doc)}")
    paragraphs = doc.strip().split("\n\n")
    if _is_title(paragraphs[0]) and len(paragraphs) > 1:      # a gallery page's title
        paragraphs = paragraphs[1:]
    first = " ".join(paragraphs[0].split())
    if not first.startswith(CLAIM_PREFIX):
        raise ValueError(f"doc: expected a first paragraph starting with {CLAIM_PREFIX!r}; "
                         f"received {_shown(first)}")
    claim = first[len(CLAIM_PREFIX):]
    if not claim.endswith("."):
        raise ValueError(f"doc: expected a claim ending with a full stop; received "
                         f"{_shown(claim)}")
    if _SENTENCE_BREAK.search(claim[:-1]):
        raise ValueError(f"doc: expected a claim of one sentence; received {_shown(claim)}")
    return claim


def check_lab_args(fast, out):
    """The arguments of a lab's ``main(fast, out)``, checked.

    Parameters
    ----------
    fast : bool
        The fast mode (a short run for the test suite) or the full one.
    out : str or os.PathLike
        The folder the lab writes its figure into.

    Returns
    -------
    fast : bool
    out : str
    """
    fast = flag(fast, "fast")
    path = os.fspath(out) if isinstance(out, os.PathLike) else out
    if not isinstance(path, str):
        raise TypeError(f"out: expected a folder name (a str or a path); received {_shown(out)}")
    if not path:
        raise ValueError("out: expected a folder name; received ''")
    return bool(fast), path


def _column(name, values):
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise TypeError(f"columns: expected a sequence of values for column {name!r}; "
                        f"received {_shown(values)}")
    return list(values)


def _cell(name, value, spec):
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"columns: expected numbers or str in column {name!r}; received "
                        f"{_shown(value)}")
    return format(value, spec)


def run_lab(main, description, argv=None):
    """Run a lab's ``main(fast, out)`` from its command line, a notebook or the gallery.

    On a command line: ``--fast`` (the test suite's short run) and ``--out
    DIR`` (the folder of the figures, default ``out/examples``), parsed
    strictly. In a notebook's kernel or the documentation's gallery the
    command line belongs to them: unknown arguments are ignored there, and
    the environment variables :data:`FAST_ENV` (``"1"``) and :data:`OUT_ENV`
    make the same choices.

    Returns what ``main`` returns (the lab's numbers).
    """
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--fast", action="store_true", help="a short run (the test suite's)")
    ap.add_argument("--out", default=None, help="folder for the figures")
    args = sys.argv[1:] if argv is None else list(argv)
    hosted = FAST_ENV in os.environ or OUT_ENV in os.environ or "ipykernel" in sys.modules
    parsed = ap.parse_known_args(args)[0] if hosted else ap.parse_args(args)
    fast = parsed.fast or os.environ.get(FAST_ENV, "") == "1"
    out = parsed.out or os.environ.get(OUT_ENV) or "out/examples"
    return main(fast=fast, out=out)


def format_table(columns, formats=None):
    """Columns of numbers as a plain-text table, one row per index.

    Parameters
    ----------
    columns : dict of str to sequence
        Column heading to its values (numbers, or str for a label such as
        ``"off"``), all of the same length.
    formats : dict of str to str, optional
        A format spec per heading (``".4f"``); the default is ``".4g"``.

    Returns
    -------
    str
        The heading line, a rule, then one line per row; columns are
        right-aligned and separated by two blanks.

    Examples
    --------
    >>> print(format_table({"eps": [0.1, 2.0], "error": [0.0123, 0.0456]},
    ...                    formats={"error": ".3f"}))
    eps  error
    ---  -----
    0.1  0.012
      2  0.046
    """
    if not isinstance(columns, dict) or not columns:
        raise TypeError(f"columns: expected a non-empty dict of heading -> values; received "
                        f"{_shown(columns)}")
    formats = {} if formats is None else formats
    if not isinstance(formats, dict):
        raise TypeError(f"formats: expected a dict of heading -> format spec; received "
                        f"{_shown(formats)}")
    unknown = sorted(set(formats) - set(columns), key=str)
    if unknown:
        raise ValueError(f"formats: expected headings of columns {list(columns)}; received "
                         f"{unknown}")
    cols = {str(name): _column(name, values) for name, values in columns.items()}
    lengths = {name: len(values) for name, values in cols.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"columns: expected columns of one length; received lengths "
                         f"{lengths}")
    cells = {name: [_cell(name, v, formats.get(name, ".4g")) for v in values]
             for name, values in cols.items()}
    widths = {name: max([len(name)] + [len(c) for c in col]) for name, col in cells.items()}
    lines = ["  ".join(name.rjust(widths[name]) for name in cells),
             "  ".join("-" * widths[name] for name in cells)]
    for i in range(len(next(iter(cells.values())))):
        lines.append("  ".join(cells[name][i].rjust(widths[name]) for name in cells))
    return "\n".join(lines)


def _plain(value, key):
    if isinstance(value, (str, bool, np.bool_)):
        return value if isinstance(value, str) else bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        if not math.isfinite(value):
            raise ValueError(f"results: expected finite values; received {value!r} in "
                             f"{key!r}")
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v, f"{key}[{i}]") for i, v in enumerate(value)]
    raise TypeError(f"results: expected numbers, str or lists of them; received "
                    f"{type(value).__name__} in {key!r}")


def plain_numbers(results):
    """A lab's results as JSON-ready Python: floats, ints, str, bools and lists of them.

    Parameters
    ----------
    results : dict of str to number, str or sequence
        numpy scalars become floats (ints stay ints), arrays and tuples
        become lists.

    Returns
    -------
    dict
        A new dict; ``results`` is not changed.

    Raises
    ------
    ValueError
        For a NaN or an inf, naming where it is (a lab never returns one
        silently).

    Examples
    --------
    >>> plain_numbers({"eps": np.array([0.1, 2.0]), "runs": np.int64(3)})
    {'eps': [0.1, 2.0], 'runs': 3}
    """
    if not isinstance(results, dict):
        raise TypeError(f"results: expected a dict of name -> values; received "
                        f"{_shown(results)}")
    for key in results:
        if not isinstance(key, str):
            raise TypeError(f"results: expected str keys; received {key!r}")
    return {key: _plain(value, key) for key, value in results.items()}
