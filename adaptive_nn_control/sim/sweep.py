"""Parameter sweeps and Monte Carlo runs: one scenario, many parameter sets, one table.

A *scenario* is a top-level function ``scenario(**params) -> {metric: value}``
that builds a closed loop from its keyword arguments, simulates it and
returns its metrics. :func:`run_sweep` calls it once per parameter set, on
any :class:`concurrent.futures.Executor`, and collects the results into a
:class:`SweepTable` ordered as the parameter sets, whatever the order in
which the runs finished. :func:`grid` makes the cartesian product of named
axes, and :func:`paper_scenario` is a ready-made scenario for the paper's
example.

>>> def scenario(a, b):
...     return {"sum": a + b, "product": a * b}
>>> table = run_sweep(scenario, grid(a=[1, 2], b=[10, 20]), executor="serial")
>>> table.columns
['a', 'b', 'sum', 'product']
>>> table.column("product").tolist()
[10, 20, 20, 40]

Executors
---------
- ``executor=None`` (default): a :class:`~concurrent.futures.ProcessPoolExecutor`
  with ``max_workers`` processes (default ``os.cpu_count()``, at most one per
  run), created for the sweep and shut down afterwards. The scenario and
  each parameter set are sent to the workers by pickle, so the scenario must
  be a module-level function (not a lambda or a closure) and the parameters
  plain values. With the ``fork`` start method (the default on Linux up to
  Python 3.13) the workers inherit the imported modules; with ``spawn`` or
  ``forkserver`` each worker imports the scenario's module once (about 2 s
  for this package), so the pool pays off on sweeps of several seconds.
- ``executor="serial"``: one run after another in this process, no pickling.
  For debugging (breakpoints and tracebacks work as usual) and for timing
  the sequential baseline.
- any :class:`concurrent.futures.Executor` (a ``ThreadPoolExecutor``, your
  own ``ProcessPoolExecutor``, Dask's ``client.get_executor()``) is used as
  it is and left running.

Running a sweep on a Dask cluster needs the optional ``dask`` extra
(``pip install adaptive-nn-control[dask]``, which installs ``distributed``).
``client.get_executor()`` is a :class:`concurrent.futures.Executor`, so the
same call runs on a local cluster or a remote one::

    from distributed import Client, LocalCluster
    from adaptive_nn_control import paper_scenario
    from adaptive_nn_control.sim.sweep import grid, run_sweep

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        table = run_sweep(paper_scenario, grid(nsmc_eps=[0.2, 0.5]),
                          executor=client.get_executor())

Dask's submit is ``pure`` by default: two identical parameter sets share one
task (and one result), which is right for a pure scenario. On a cluster the
workers must be able to import ``adaptive_nn_control`` (and your scenario's
module, unless it is defined in the script that runs the sweep).

Purity
------
Each row must be a pure function of its parameter set: the same parameters
give the same metrics, bit for bit, serially, in threads, in processes or on
a cluster, in any order. So a scenario must not use global random state,
wall-clock time or anything left over from a previous run. Pass randomness
in as a parameter, a seed, and make the generator inside the scenario::

    def my_scenario(seed, noise=0.1):
        rng = np.random.default_rng(seed)      # never np.random.seed / np.random.rand
        ...

and sweep the seed like any other axis: ``grid(nsmc_eps=[0.2, 0.5], seed=range(20))``
gives 20 Monte Carlo runs per eps (distinct seeds give independent streams).
The table holds no timings for the same reason; :attr:`SweepTable.elapsed_s`
records the wall time of the whole sweep.

Progress
--------
``progress=True`` writes one updating line to stderr,
``sweep: 5/8 runs done, 12.3 s elapsed, ~7 s left``; ``progress=None`` (the
default) does the same when stderr is a terminal and the sweep has been
running for more than 2 s; ``progress=False`` is silent; a callable is called
as ``progress(done, total, elapsed_s)`` after each run.
"""

import concurrent.futures as cf
import csv
import io
import itertools
import json
import math
import numbers
import os
import pickle
import sys
import time
import traceback
from collections.abc import Mapping, Sequence

import numpy as np


__all__ = ["SweepError", "SweepTable", "grid", "run_sweep"]

#: Seconds a sweep runs before ``progress=None`` starts showing progress.
AUTO_PROGRESS_AFTER_S = 2.0

_ERROR = "error"           # name of the column that holds a failed run's message


class SweepError(RuntimeError):
    """A run of a sweep failed and ``errors="raise"`` was asked for.

    The original exception is the ``__cause__``. Attributes: ``index`` (of the
    parameter set), ``params`` and ``worker_traceback`` (text).
    """

    def __init__(self, message, index=None, params=None, worker_traceback=""):
        super().__init__(message)
        self.index = index
        self.params = params
        self.worker_traceback = worker_traceback


# -- grid --------------------------------------------------------------------

def _describe(value):
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def grid(**axes):
    """Every combination of the named axes, as a list of parameter dicts.

    The order is deterministic: the first axis varies slowest, the last
    fastest (as :func:`itertools.product`, axes in the order given).

    Parameters
    ----------
    **axes : sequence
        One keyword per parameter, each a non-empty list, tuple, range or
        1-D array of its values. A single value must be wrapped in a list;
        strings and sets are refused (a string would be swept letter by
        letter, a set has no order).

    Returns
    -------
    list of dict

    Examples
    --------
    >>> grid(nsmc_eps=[0.2, 0.5], seed=range(2))
    [{'nsmc_eps': 0.2, 'seed': 0}, {'nsmc_eps': 0.2, 'seed': 1}, {'nsmc_eps': 0.5, 'seed': 0}, {'nsmc_eps': 0.5, 'seed': 1}]
    """
    if not axes:
        raise ValueError("grid: expected at least one axis, e.g. grid(nsmc_eps=[0.2, 0.5]); "
                         "received none")
    values = []
    for name, axis in axes.items():
        if isinstance(axis, np.ndarray):
            if axis.ndim != 1:
                raise ValueError(f"{name}: expected a 1-D array of values; received an array "
                                 f"of shape {axis.shape} (pass a list of its entries)")
            axis = axis.tolist()
        elif isinstance(axis, (str, bytes)) or not isinstance(axis, Sequence):
            raise TypeError(f"{name}: expected a non-empty sequence of values (list, tuple, "
                            f"range or 1-D array; wrap a single value in a list); received "
                            f"{_describe(axis)}")
        if len(axis) == 0:
            raise ValueError(f"{name}: expected a non-empty sequence of values; received an "
                             f"empty {type(axis).__name__}")
        values.append(list(axis))
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


# -- the table ------------------------------------------------------------------

def _plain(value):
    """A value for export: numpy scalars and arrays as Python scalars and lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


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
    returned, or, for a run that raised, an ``error`` column
    (``"ValueError: ..."``) instead of the metrics. For pandas,
    ``pandas.DataFrame(table.rows)``.

    Attributes
    ----------
    rows : list of dict
    failures : list of dict
        One entry per failed run: ``index``, ``params``, ``error`` and the
        worker's ``traceback`` (text).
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
        def clean(v):
            v = _plain(v)
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, (list, tuple)):
                return [clean(x) for x in v]
            if isinstance(v, dict):
                return {str(k): clean(x) for k, x in v.items()}
            return v

        text = json.dumps([{k: clean(v) for k, v in r.items()} for r in self.rows],
                          indent=indent, default=str)
        if path is not None:
            with open(path, "w") as fh:
                fh.write(text + "\n")
        return text


# -- running -----------------------------------------------------------------------

def _run_one(scenario, params, portable=True):
    """Run one scenario in a worker; never raises (the outcome travels as data).

    Returns ``(True, metrics)`` or ``(False, (message, traceback_text, exception))``;
    when ``portable``, the exception is None if it could not be pickled back.
    """
    try:
        out = scenario(**params)
        if not isinstance(out, Mapping):
            raise TypeError(f"scenario: expected it to return a mapping of metric names to "
                            f"values; it returned {_describe(out)}")
        out = dict(out)
        clash = sorted(str(k) for k in out if k in params or k == _ERROR)
        if clash:
            raise ValueError(f"scenario: metric names {clash} collide with parameter names "
                             f"(or the reserved column {_ERROR!r}); rename them")
        return True, out
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        tb = traceback.format_exc()
        if portable:
            try:
                pickle.loads(pickle.dumps(exc))
            except Exception:
                exc = None
        return False, (message, tb, exc)


class _WorkerTraceback(Exception):
    """Carries the text of a traceback from another process (shown as a cause)."""

    def __str__(self):
        return "\n" + self.args[0]


def _check_param_sets(param_sets):
    if isinstance(param_sets, Mapping):
        raise TypeError("param_sets: expected a sequence of parameter dicts; received a "
                        "single dict (wrap it in a list, or make a grid with grid(**axes))")
    if isinstance(param_sets, (str, bytes)) or not hasattr(param_sets, "__iter__"):
        raise TypeError(f"param_sets: expected a sequence of parameter dicts; received "
                        f"{_describe(param_sets)}")
    sets = list(param_sets)
    if not sets:
        raise ValueError("param_sets: expected at least one parameter set; received none")
    for i, p in enumerate(sets):
        if not isinstance(p, Mapping):
            raise TypeError(f"param_sets[{i}]: expected a dict of parameter names to values; "
                            f"received {_describe(p)}")
        bad = [k for k in p if not isinstance(k, str)]
        if bad:
            raise TypeError(f"param_sets[{i}]: expected string keys (they become keyword "
                            f"arguments); received {bad!r}")
        if _ERROR in p:
            raise ValueError(f"param_sets[{i}]: the name {_ERROR!r} is reserved for the "
                             f"messages of failed runs; rename that parameter")
    return [dict(p) for p in sets]


def _check_picklable(scenario, param_sets):
    """Fail early, and clearly, when a process pool could not send the work."""
    try:
        pickle.dumps(scenario)
    except Exception as exc:
        raise TypeError(
            f"scenario: a process pool needs a picklable, module-level function; "
            f"{getattr(scenario, '__qualname__', scenario)!r} is not ({exc}). Define it "
            f"at the top level of a module, or use executor='serial' or a "
            f"ThreadPoolExecutor") from None
    for i, p in enumerate(param_sets):
        try:
            pickle.dumps(p)
        except Exception as exc:
            raise TypeError(f"param_sets[{i}]: a process pool needs picklable parameter "
                            f"values; this set is not ({exc})") from None


def _format_duration(s):
    if s < 60:
        return f"{s:.1f} s" if s < 10 else f"{s:.0f} s"
    m, s = divmod(int(round(s)), 60)
    if m < 60:
        return f"{m} min {s:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


class _StderrProgress:
    """One updating progress line on stderr (a new line per update when it is not a terminal)."""

    def __init__(self, total, auto):
        self.total = total
        self.auto = auto
        self.stream = sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.shown = False
        self.last = -math.inf
        self.width = 0

    def update(self, done, failed, elapsed, final=False):
        if self.auto and elapsed < AUTO_PROGRESS_AFTER_S and not self.shown:
            return
        now = time.perf_counter()
        if not final and now - self.last < (0.2 if self.tty else 5.0):
            return
        self.last = now
        text = f"sweep: {done}/{self.total} runs done"
        if failed:
            text += f" ({failed} failed)"
        text += f", {_format_duration(elapsed)} elapsed"
        if final:
            pass
        elif done:
            text += f", ~{_format_duration(elapsed / done * (self.total - done))} left"
        if self.tty:
            pad = max(self.width - len(text), 0)
            self.stream.write("\r" + text + " " * pad + ("\n" if final else ""))
            self.width = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self.shown = True

    def close(self, done, failed, elapsed):
        if self.shown:
            self.update(done, failed, elapsed, final=True)


def run_sweep(scenario, param_sets, *, executor=None, max_workers=None, progress=None,
              errors="record"):
    """Run ``scenario(**params)`` for every parameter set; return a :class:`SweepTable`.

    Parameters
    ----------
    scenario : callable
        ``scenario(**params) -> {metric name: value}``; a module-level
        function for process pools and clusters (it is pickled by
        reference). It must be pure: see the module documentation (seeds
        come in as parameters, e.g. ``seed=3`` and
        ``rng = np.random.default_rng(seed)`` inside).
    param_sets : sequence of dict
        The parameter sets, e.g. from :func:`grid`. Rows come back in this
        order. Metric names must differ from the parameter names.
    executor : None, "serial" or concurrent.futures.Executor
        None: a process pool of ``max_workers`` processes, created and shut
        down here. ``"serial"``: one run after another in this process. An
        Executor (thread pool, process pool, Dask's
        ``client.get_executor()``): used as it is and not shut down.
    max_workers : int, optional
        Size of the default process pool; default ``os.cpu_count()``, and
        never more than the number of runs. Only with ``executor=None``.
    progress : None, bool or callable
        True: one updating line on stderr. None: the same, when stderr is a
        terminal and the sweep runs longer than 2 s. False: nothing. A
        callable: ``progress(done, total, elapsed_s)`` after each run.
    errors : {"record", "raise"}
        "record": a run that raises gets an ``error`` column
        (``"<Exception>: <message>"``) and an entry in
        :attr:`SweepTable.failures`; the sweep goes on. "raise": the first
        failure seen (the lowest index when serial) cancels the runs not yet
        started and raises :class:`SweepError`, naming the parameter set,
        from the original exception.

    Returns
    -------
    SweepTable

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> def square(x):
    ...     return {"x2": x * x}
    >>> with ThreadPoolExecutor(2) as pool:
    ...     table = run_sweep(square, grid(x=[3, 1, 2]), executor=pool)
    >>> table.rows
    [{'x': 3, 'x2': 9}, {'x': 1, 'x2': 1}, {'x': 2, 'x2': 4}]
    """
    if not callable(scenario):
        raise TypeError(f"scenario: expected a callable scenario(**params) -> metrics; "
                        f"received {_describe(scenario)}")
    sets = _check_param_sets(param_sets)
    if errors not in ("record", "raise"):
        raise ValueError(f"errors: expected 'record' or 'raise'; received {errors!r}")
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise TypeError(f"progress: expected None, True, False or a callable "
                        f"progress(done, total, elapsed_s); received {_describe(progress)}")
    serial = isinstance(executor, str) and executor == "serial"
    if not (executor is None or serial or isinstance(executor, cf.Executor)):
        raise TypeError(f"executor: expected None (a process pool), 'serial' or a "
                        f"concurrent.futures.Executor; received {_describe(executor)}")
    if max_workers is not None:
        if executor is not None:
            raise ValueError("max_workers: only used by the default process pool "
                             "(executor=None); size your own executor instead")
        if isinstance(max_workers, bool) or not isinstance(max_workers, numbers.Integral) \
                or max_workers < 1:
            raise ValueError(f"max_workers: expected an integer >= 1; received "
                             f"{_describe(max_workers)}")

    total = len(sets)
    reporter = None
    if callable(progress) and not isinstance(progress, bool):
        report = progress
    else:
        report = None
        if progress is True or (progress is None and
                                getattr(sys.stderr, "isatty", lambda: False)()):
            reporter = _StderrProgress(total, auto=progress is None)

    outcomes = [None] * total
    failures = []
    t0 = time.perf_counter()

    def record(i, outcome):
        outcomes[i] = outcome
        ok, value = outcome
        if not ok:
            message, tb, exc = value
            failures.append({"index": i, "params": sets[i], "error": message, "traceback": tb})
            if errors == "raise":
                if exc is not None and exc.__traceback__ is None and exc.__cause__ is None:
                    exc.__cause__ = _WorkerTraceback(tb)     # ran elsewhere: show where
                err = SweepError(f"run {i} of {total} failed with params {sets[i]!r}: "
                                 f"{message}", index=i, params=sets[i], worker_traceback=tb)
                raise err from exc
        elapsed = time.perf_counter() - t0
        done = total - outcomes.count(None)
        if report is not None:
            report(done, total, elapsed)
        if reporter is not None:
            reporter.update(done, len(failures), elapsed)

    if executor is None or isinstance(executor, cf.ProcessPoolExecutor):
        _check_picklable(scenario, sets)
    own = executor is None
    try:
        if serial:
            for i, p in enumerate(sets):
                record(i, _run_one(scenario, p, portable=False))
        else:
            if own:
                workers = min(max_workers or os.cpu_count() or 1, total)
                executor = cf.ProcessPoolExecutor(max_workers=workers)
            index = {}
            try:
                for i, p in enumerate(sets):
                    index[executor.submit(_run_one, scenario, p)] = i
                pending = set(index)
                while pending:
                    # wake up now and then to refresh the elapsed time
                    done, pending = cf.wait(pending, timeout=0.5,
                                            return_when=cf.FIRST_COMPLETED)
                    for fut in sorted(done, key=index.__getitem__):
                        i = index[fut]
                        try:
                            outcome = fut.result()
                        except Exception as exc:     # the executor could not run it
                            outcome = (False, (f"{type(exc).__name__}: {exc}",
                                               "".join(traceback.format_exception(exc)), exc))
                        record(i, outcome)
                    if not done and reporter is not None:
                        reporter.update(total - outcomes.count(None), len(failures),
                                        time.perf_counter() - t0)
            except BaseException:
                for fut in index:
                    fut.cancel()
                if own:
                    executor.shutdown(wait=True, cancel_futures=True)
                    own = False
                raise
    finally:
        if own:
            executor.shutdown(wait=True)
        if reporter is not None:
            reporter.close(total - outcomes.count(None), len(failures),
                           time.perf_counter() - t0)

    rows = []
    for p, (ok, value) in zip(sets, outcomes):
        rows.append({**p, **value} if ok else {**p, _ERROR: value[0]})
    return SweepTable(rows, failures, elapsed_s=time.perf_counter() - t0)
