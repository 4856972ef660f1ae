"""Running a sweep: :func:`run_sweep` on the sweep's own workers, serially or on any executor.

See :mod:`adaptive_nn_control.sim.sweep` for the executors, failures,
budgets, purity and progress.
"""

import concurrent.futures as cf
import math
import numbers
import os
import pickle
import sys
import time
import traceback
from collections.abc import Mapping
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from .._checks import describe, flag

from ._pool import over_budget, run_in_processes
from ._sweep_errors import SweepError, _WorkerTraceback
from ._sweep_params import _check_param_sets, grid  # noqa: F401 - grid: the doctest
from ._sweep_progress import _StderrProgress
from ._table import _ERROR, SweepTable

__all__ = ["run_sweep"]


def _run_one(scenario, params, portable=True):
    """Run one scenario in a worker; never raises (the outcome travels as data).

    Returns ``(True, metrics)`` or ``(False, (message, traceback_text, exception))``;
    when ``portable``, the exception is None if it could not be pickled back.
    """
    try:
        out = scenario(**params)
        if not isinstance(out, Mapping):
            raise TypeError(f"scenario: expected it to return a mapping of metric names to "
                            f"values; it returned {describe(out)}")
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


def _check_max_wall_s(value):
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"max_wall_s: expected None or a number of seconds > 0; received "
                        f"{describe(value)}")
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
        reference). It must be pure: see :mod:`adaptive_nn_control.sim.sweep` (seeds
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

        There is no default budget, on purpose: a run's honest length
        depends on the scenario, and a default would turn a long study's
        legitimate runs into failures. A sweep that seems stuck shows its
        progress (on a terminal, after 2 s) and stops on Ctrl-C without
        losing what finished: see Raises.

    Returns
    -------
    SweepTable

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C, with ``exc.table``: the :class:`SweepTable` of the runs
        that had finished (the worker processes are killed first).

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
                        f"received {describe(scenario)}")
    sets = _check_param_sets(param_sets)
    if errors not in ("record", "raise"):
        raise ValueError(f"errors: expected 'record' or 'raise'; received {errors!r}")
    if not callable(progress):
        progress = flag(progress, "progress", none=True, what="None, True, False or a "
                        "callable progress(done, total, elapsed_s)")
    serial = isinstance(executor, str) and executor == "serial"
    if not (executor is None or serial or isinstance(executor, cf.Executor)):
        raise TypeError(f"executor: expected None (worker processes), 'serial' or a "
                        f"concurrent.futures.Executor; received {describe(executor)}")
    if max_workers is not None:
        if executor is not None:
            raise ValueError("max_workers: only used by the default worker processes "
                             "(executor=None); size your own executor instead")
        if isinstance(max_workers, bool) or not isinstance(max_workers, numbers.Integral) \
                or max_workers < 1:
            raise ValueError(f"max_workers: expected an integer >= 1; received "
                             f"{describe(max_workers)}")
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
    except KeyboardInterrupt as exc:
        # Ctrl-C (the workers are killed by then): the finished runs are not lost
        exc.table = _table(sets, outcomes, failures, t0)
        if hasattr(exc, "add_note"):        # Python >= 3.11
            exc.add_note(f"run_sweep: interrupted after {len(exc.table)} of {total} runs; "
                         "their table is attached as exc.table")
        raise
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
