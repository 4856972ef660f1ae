"""The table of a sweep's results (:class:`SweepTable`), and its exports."""

import csv
import io
import json
import math
import numbers

import numpy as np

__all__ = ["SweepTable"]

_ERROR = "error"           # name of the column that holds a failed run's message


def _plain(value):
    """A value for export: numpy scalars and arrays as Python scalars and lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def json_value(v):
    """A cell for JSON: plain Python values, non-finite floats as null (JSON has no inf)."""
    v = _plain(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (list, tuple)):
        return [json_value(x) for x in v]
    if isinstance(v, dict):
        return {str(k): json_value(x) for k, x in v.items()}
    return v


def _is_number(value):
    return isinstance(value, (numbers.Number, np.number, np.bool_)) and \
        not isinstance(value, complex)


def _same(a, b):
    """Equality of two cell values, with NaN equal to NaN and arrays compared entrywise."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.all((a == b) | ((a != a) & (b != b))))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


class SweepTable:
    """The results of a sweep: one row per parameter set, in input order.

    Each row is a dict: the parameter set, then the metrics the scenario
    returned, or, for a run that failed (it raised, went over the sweep's
    wall-time budget, or lost its worker process), an ``error`` column
    (``"ValueError: ..."``, ``"TimeoutError: ..."``, ``"WorkerDiedError:
    ..."``) instead of the metrics. For pandas,
    ``pandas.DataFrame(table.rows)``.

    Attributes
    ----------
    rows : list of dict
    failures : list of dict
        One entry per failed run, in the order the failures were seen:
        ``index``, ``params``, ``error`` and the worker's ``traceback``
        (text; for a run stopped or lost from outside, the reason).
    elapsed_s : float
        Wall time of the whole sweep (not part of any row: rows are pure).
    """

    def __init__(self, rows, failures=(), elapsed_s=math.nan):
        self.rows = [dict(r) for r in rows]
        self.failures = list(failures)
        self.elapsed_s = elapsed_s

    @property
    def columns(self):
        """Column names: the parameters, then the metrics, then ``error`` if any run failed."""
        cols = {}
        for r in self.rows:
            cols.update(dict.fromkeys(k for k in r if k != _ERROR))
        if any(_ERROR in r for r in self.rows):
            cols[_ERROR] = None
        return list(cols)

    def __len__(self):
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, index):
        return self.rows[index]

    def __eq__(self, other):
        if not isinstance(other, SweepTable):
            return NotImplemented
        return len(self.rows) == len(other.rows) and all(
            a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
            for a, b in zip(self.rows, other.rows))

    __hash__ = None

    def __repr__(self):
        return (f"SweepTable({len(self.rows)} rows, {len(self.columns)} columns, "
                f"{len(self.failures)} failed)")

    def column(self, name):
        """The values of one column as an array, in row order.

        Numbers give a float (or int, or bool) array, with NaN where a row
        has no value (a failed run's metrics); anything else gives an object
        array with None there.
        """
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns: {self.columns}")
        values = [r.get(name) for r in self.rows]
        present = [v for v in values if v is not None]
        if present and all(_is_number(v) for v in present):
            if len(present) == len(values):
                return np.asarray(values)
            return np.asarray([math.nan if v is None else v for v in values], dtype=float)
        out = np.empty(len(values), dtype=object)
        out[:] = values
        return out

    def to_markdown(self, floatfmt=".4g"):
        """The table as GitHub markdown (floats as ``format(v, floatfmt)``)."""
        cols = self.columns

        def cell(v):
            v = _plain(v)
            if v is None:
                return ""
            text = format(v, floatfmt) if isinstance(v, float) else str(v)
            return text.replace("|", "\\|").replace("\n", " ")

        out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        out += ["| " + " | ".join(cell(r.get(c)) for c in cols) + " |" for r in self.rows]
        return "\n".join(out) + "\n"

    _repr_markdown_ = to_markdown

    def to_csv(self, path=None):
        """The table as CSV text (floats at full precision); also written to ``path`` if given."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=self.columns, lineterminator="\n")
        w.writeheader()
        for r in self.rows:
            w.writerow({k: _plain(v) for k, v in r.items()})
        text = buf.getvalue()
        if path is not None:
            with open(path, "w", newline="") as fh:
                fh.write(text)
        return text

    def to_json(self, path=None, indent=2):
        """The rows as a JSON list of objects (non-finite floats as null); also written to ``path``."""
        text = json.dumps([{k: json_value(v) for k, v in r.items()} for r in self.rows],
                          indent=indent, default=str)
        if path is not None:
            with open(path, "w") as fh:
                fh.write(text + "\n")
        return text
