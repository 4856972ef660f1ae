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
- ``executor=None`` (default): ``max_workers`` worker processes of the
  sweep's own (default ``os.cpu_count()``, at most one per run), each
  holding one run at a time, started for the sweep and stopped afterwards.
  The scenario and each parameter set are sent to the workers by pickle,
  so the scenario must be a module-level function (not a lambda or a
  closure) and the parameters plain values. With the ``fork`` start method
  (the default on Linux up to Python 3.13) the workers inherit the imported
  modules; with ``spawn`` or ``forkserver`` each worker imports the
  scenario's module once (about 2 s for this package), so the workers pay
  off on sweeps of several seconds.
- ``executor="serial"``: one run after another in this process, no pickling.
  For debugging (breakpoints and tracebacks work as usual) and for timing
  the sequential baseline.
- any :class:`concurrent.futures.Executor` (a ``ThreadPoolExecutor``, your
  own ``ProcessPoolExecutor``, Dask's ``client.get_executor()``) is used as
  it is and left running.

Failures and budgets
--------------------
A failed run is a row with its parameters and an ``error`` column, and an
entry of :attr:`SweepTable.failures`; every other row keeps its result,
whatever happened to that run:

- the scenario raised: ``"ValueError: ..."``, with the worker's traceback;
- it went over the wall-time budget ``max_wall_s``: ``"TimeoutError: ..."``;
  with the default workers its worker process is killed (a hung run, a
  loop that never ends, a simulation that crawls), elsewhere the sweep
  stops waiting for it (see :func:`run_sweep`);
- its worker process died (``os._exit``, a signal, a segfault in compiled
  code): ``"WorkerDiedError: ... killed by SIGKILL"``, for that run alone;
  the default workers replace the dead one, and a user's process pool that
  breaks has the runs it lost run again on the sweep's own workers.

``errors="raise"`` turns the first failure into a :class:`SweepError`
instead. A budget of right-hand-side evaluations belongs to the scenario:
:func:`~adaptive_nn_control.paper_scenario` has one by default, and it is
the only budget a serial run obeys.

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
import itertools
import math
import numbers
import os
import pickle
import sys
import time
import traceback
from collections.abc import Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from ._pool import WorkerDiedError, over_budget, run_in_processes
from ._table import _ERROR, SweepTable

__all__ = ["SweepError", "SweepTable", "WorkerDiedError", "grid", "run_sweep"]

#: Seconds a sweep runs before ``progress=None`` starts showing progress.
AUTO_PROGRESS_AFTER_S = 2.0


class SweepError(RuntimeError):
    """A run of a sweep failed and ``errors="raise"`` was asked for.

    The original exception is the ``__cause__``. Attributes: ``index`` (of the
    parameter set), ``params``, ``worker_traceback`` (text) and ``table``, a
    :class:`SweepTable` of the runs that had finished, the failed one
    included, in input order (so that no finished result is lost).
    """

    def __init__(self, message, index=None, params=None, worker_traceback="", table=None):
        super().__init__(message)
        self.index = index
        self.params = params
        self.worker_traceback = worker_traceback
        self.table = table

    def __reduce__(self):               # keep the attributes through pickle
        return (type(self), (str(self), self.index, self.params, self.worker_traceback,
                             self.table))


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


def _check_max_wall_s(value):
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"max_wall_s: expected None or a number of seconds > 0; received "
                        f"{_describe(value)}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"max_wall_s: expected None or a finite number of seconds > 0; "
                         f"received {value!r}")
    return float(value)


def _run_on_executor(executor, scenario, sets, record, tick, max_wall_s):
    """Run every set on a user's executor; return the indices a broken process pool lost.

    A run's wall-time clock starts when its future reports running (thread
    and process pools do), or at submission for executors whose futures
    never do (Dask's).
    """
    index = {executor.submit(_run_one, scenario, p): i for i, p in enumerate(sets)}
    if isinstance(executor, (cf.ThreadPoolExecutor, cf.ProcessPoolExecutor)):
        started = {}
    else:
        started = dict.fromkeys(index, time.monotonic())
    pending, lost = set(index), []
    try:
        while pending:
            # wake up now and then to refresh the elapsed time and check the budget
            done, pending = cf.wait(pending, timeout=0.5 if max_wall_s is None else 0.1,
                                    return_when=cf.FIRST_COMPLETED)
            for fut in sorted(done, key=index.__getitem__):
                try:
                    outcome = fut.result()
                except BrokenProcessPool:
                    lost.append(index[fut])
                    continue
                except Exception as exc:     # the executor could not run it
                    outcome = (False, (f"{type(exc).__name__}: {exc}",
                                       "".join(traceback.format_exception(exc)), exc))
                record(index[fut], outcome)
            if max_wall_s is not None:
                now = time.monotonic()
                for fut in sorted(pending, key=index.__getitem__):
                    if fut not in started and fut.running():
                        started[fut] = now
                    if fut in started and now - started[fut] > max_wall_s:
                        fut.cancel()
                        pending.discard(fut)
                        record(index[fut], over_budget(
                            max_wall_s, now - started[fut], "this executor cannot stop it, so "
                            "the sweep stopped waiting for it (it may still be running there)"))
            if not done:
                tick()
    except BaseException:
        for fut in index:
            fut.cancel()
        raise
    return lost


def run_sweep(scenario, param_sets, *, executor=None, max_workers=None, progress=None,
              errors="record", max_wall_s=None):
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
        None: worker processes of the sweep's own (``max_workers`` of
        them), one run in a worker at a time, started here and stopped at
        the end; a run over ``max_wall_s`` has its worker killed, and a
        worker that dies (``os._exit``, a signal, a crash in compiled code)
        fails only the run it held; a fresh worker takes the next run.
        ``"serial"``: one run after another in this process. An Executor
        (thread pool, process pool, Dask's ``client.get_executor()``): used
        as it is and not shut down; if it is a process pool that breaks
        (a worker died), the runs it lost are run again in worker processes
        of the sweep's own, which fail only the culprit (the pool itself
        stays broken, as :mod:`concurrent.futures` makes it).
    max_workers : int, optional
        Number of worker processes with ``executor=None``; default
        ``os.cpu_count()``, and never more than the number of runs.
    progress : None, bool or callable
        True: one updating line on stderr. None: the same, when stderr is a
        terminal and the sweep runs longer than 2 s. False: nothing. A
        callable: ``progress(done, total, elapsed_s)`` after each run.
    errors : {"record", "raise"}
        "record": a run that fails (raises, goes over ``max_wall_s``, or
        loses its worker) gets an ``error`` column
        (``"<Exception>: <message>"``) and an entry in
        :attr:`SweepTable.failures`; the sweep goes on, and every other row
        keeps its result. "raise": the first failure seen (the lowest index
        when serial) stops the runs not yet finished and raises
        :class:`SweepError`, naming the parameter set, from the original
        exception.
    max_wall_s : float, optional
        Wall-time budget of one run, in seconds (default: none). A run
        still going after that is a failed row, ``"TimeoutError: the run
        went over its wall-time budget ..."``. What can be enforced depends
        on where the run is:

        - ``executor=None``: the run's worker process is killed when the
          budget is spent (the clock starts when the run is sent to its
          worker; with the ``spawn`` or ``forkserver`` start method a
          worker's first run includes importing the scenario's module).
        - another Executor: a thread or a pool's worker cannot be stopped
          from outside, so the sweep stops *waiting* for the run, records
          it as failed and returns; the run goes on in the executor (a
          ``with ThreadPoolExecutor()`` block waits for it on exit). The
          clock starts when the future reports running (thread and process
          pools; a process pool reports one run more than it has workers
          as running while it waits in the pool's queue, so leave a run's
          length to spare), or at submission (Dask, whose futures report
          only their end).
        - ``"serial"``: not enforced: a run in this process cannot be
          interrupted safely. A budget the scenario enforces itself still
          applies, e.g. the right-hand-side evaluation budget of
          :func:`~adaptive_nn_control.paper_scenario` (``max_evaluations``).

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
        raise TypeError(f"executor: expected None (worker processes), 'serial' or a "
                        f"concurrent.futures.Executor; received {_describe(executor)}")
    if max_workers is not None:
        if executor is not None:
            raise ValueError("max_workers: only used by the default worker processes "
                             "(executor=None); size your own executor instead")
        if isinstance(max_workers, bool) or not isinstance(max_workers, numbers.Integral) \
                or max_workers < 1:
            raise ValueError(f"max_workers: expected an integer >= 1; received "
                             f"{_describe(max_workers)}")
    max_wall_s = _check_max_wall_s(max_wall_s)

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
                                 f"{message}", index=i, params=sets[i], worker_traceback=tb,
                                 table=_table(sets, outcomes, failures, t0))
                raise err from exc
        elapsed = time.perf_counter() - t0
        done = total - outcomes.count(None)
        if report is not None:
            report(done, total, elapsed)
        if reporter is not None:
            reporter.update(done, len(failures), elapsed)

    def tick():
        if reporter is not None:
            reporter.update(total - outcomes.count(None), len(failures),
                            time.perf_counter() - t0)

    def in_processes(indices, workers):
        run_in_processes(_run_one, [(i, (scenario, sets[i])) for i in indices], record,
                         workers=workers, max_wall_s=max_wall_s, on_tick=tick)

    if executor is None or isinstance(executor, cf.ProcessPoolExecutor):
        _check_picklable(scenario, sets)
    try:
        if serial:
            for i, p in enumerate(sets):
                record(i, _run_one(scenario, p, portable=False))
        elif executor is None:
            in_processes(range(total), max_workers or os.cpu_count() or 1)
        else:
            lost = _run_on_executor(executor, scenario, sets, record, tick, max_wall_s)
            if lost:
                in_processes(lost, getattr(executor, "_max_workers", None) or   # its size
                             os.cpu_count() or 1)
    finally:
        if reporter is not None:
            reporter.close(total - outcomes.count(None), len(failures),
                           time.perf_counter() - t0)

    return _table(sets, outcomes, failures, t0)


def _table(sets, outcomes, failures, t0):
    """The table of the runs that have an outcome, in input order."""
    rows = []
    for p, outcome in zip(sets, outcomes):
        if outcome is not None:
            ok, value = outcome
            rows.append({**p, **value} if ok else {**p, _ERROR: value[0]})
    return SweepTable(rows, failures, elapsed_s=time.perf_counter() - t0)
