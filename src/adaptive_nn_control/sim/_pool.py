"""The sweep's default worker pool: pebble's process pool, one run failing alone.

:class:`concurrent.futures.ProcessPoolExecutor` cannot stop a run that has
started, and when one of its workers dies it marks every pending run as
broken, the culprit's and all the innocent ones alike. pebble's
:class:`~pebble.ProcessPool` does both things the sweep needs: a run over
its wall-time budget has its worker killed (``schedule(..., timeout=)``),
and a worker that dies fails only the run it held (``ProcessExpired``);
either way a fresh worker takes the next run. This module turns what
pebble reports into the sweep's outcomes, with the same words as every
other failed run.
"""

import concurrent.futures as cf
import multiprocessing
import os
import pickle
import signal
import traceback

import pebble
import pebble.pool.process

from ._parallel_compile import ENV

__all__ = ["WorkerDiedError", "over_budget", "run_in_processes"]

#: The name pebble gives its worker processes.
_WORKER_NAME = getattr(pebble.pool.process, "WORKERS_NAME", "pebble_pool_worker")


class WorkerDiedError(RuntimeError):
    """The worker process that held a run died before sending its result back."""


def over_budget(max_wall_s, took, consequence):
    """The outcome of a run that went over its wall-time budget (a :class:`TimeoutError`)."""
    message = (f"TimeoutError: the run went over its wall-time budget (max_wall_s = "
               f"{max_wall_s:g} s; stopped at {took:.2f} s): {consequence}")
    return False, (message, message + "\n", TimeoutError(message.split(": ", 1)[1]))


def _exit_cause(exitcode):
    """Plain words for a dead process's exit code."""
    if exitcode is None:
        return "it did not report an exit code"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"it was killed by {name}"
    return f"it exited with code {exitcode} (os._exit, sys.exit, or a crash in compiled code)"


def _ignore_sigint():
    """A worker's initializer: Ctrl-C is the parent's to handle (it stops the pool); the
    workers already use every core, so a cold start compiles without a helper process
    (:mod:`~adaptive_nn_control.sim._parallel_compile`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ[ENV] = "0"


def _pickled_call(fn, args):
    """``fn(*args)``'s outcome, pickled in the worker: a result that cannot be sent back is an
    outcome too, not a worker that crashes."""
    outcome = fn(*args)
    try:
        return pickle.dumps(outcome)
    except Exception as exc:        # noqa: BLE001 - the result could not be pickled
        return pickle.dumps((False, (f"{type(exc).__name__}: the run's result could not be "
                                     f"sent back from its worker process ({exc}); return "
                                     f"plain values", traceback.format_exc(), None)))


def _outcome(future, max_wall_s):
    """The sweep's outcome of one finished pebble future."""
    try:
        return pickle.loads(future.result())
    except TimeoutError:            # pebble killed the worker at the budget
        return over_budget(max_wall_s, max_wall_s, "its worker process was killed; no other "
                           "run was affected")
    except pebble.ProcessExpired as exc:
        message = (f"WorkerDiedError: the worker process running this run died: "
                   f"{_exit_cause(exc.exitcode)}; no other run was affected")
        text = f"{message}\n(worker pid {exc.pid}, exit code {exc.exitcode})\n"
        return False, (message, text, WorkerDiedError(message.split(": ", 1)[1]))
    except pickle.UnpicklingError as exc:
        return False, (f"{type(exc).__name__}: the run's result could not be unpickled in "
                       f"the parent process ({exc})", traceback.format_exc(), None)
    except BaseException as exc:    # noqa: BLE001 - raised in the worker, or while unpickling
        if isinstance(exc, SystemExit):
            # the worker survives a sys.exit (pebble catches it); the old pool's worker died
            # of it: say the same, and fail this run alone
            code = exc.code if isinstance(exc.code, int) else 1
            message = (f"WorkerDiedError: the worker process running this run died: "
                       f"{_exit_cause(code)}; no other run was affected")
            return False, (message, message + "\n", WorkerDiedError(message.split(": ", 1)[1]))
        if isinstance(exc, (KeyboardInterrupt, GeneratorExit)):
            # raised by the run itself in its worker (workers ignore Ctrl-C): this run fails
            message = (f"{type(exc).__name__}: raised by the run in its worker process; no "
                       "other run was affected")
            return False, (message, traceback.format_exc(), None)
        return False, (f"{type(exc).__name__}: the run's result could not be unpickled in "
                       f"the parent process ({exc})", traceback.format_exc(), None)


def run_in_processes(fn, tasks, on_outcome, *, workers, max_wall_s=None, on_tick=None,
                     tick_s=0.5, context=None):
    """Run ``fn(*args)`` for every ``(key, args)`` of ``tasks`` in worker processes.

    Parameters
    ----------
    fn : callable
        A picklable function that never raises: it returns its outcome as
        data, ``(True, result)`` or ``(False, (message, traceback_text,
        exception or None))``.
    tasks : sequence of (key, tuple)
        Keys must be distinct; outcomes are reported by key.
    on_outcome : callable
        ``on_outcome(key, outcome)`` in the parent, as each run ends, with
        ``fn``'s outcome, or ``(False, (message, text, exception))`` for a
        run whose worker died (:class:`WorkerDiedError`) or that went over
        ``max_wall_s`` (:class:`TimeoutError`). An exception it raises
        stops the pool (every worker is killed) and propagates.
    workers : int
        Number of worker processes (at most one per task).
    max_wall_s : float, optional
        Wall-time budget of one run, counted from the moment its worker
        starts it; a run still going then has its worker killed.
    on_tick : callable, optional
        Called with no argument whenever the parent wakes up with nothing
        finished (at least every ``tick_s`` seconds).
    context : multiprocessing context, optional
        Default: :func:`multiprocessing.get_context` (the platform's start
        method).
    """
    tasks = list(tasks)
    before = set(multiprocessing.active_children())
    pool = pebble.ProcessPool(max_workers=max(1, min(workers, len(tasks))),
                              context=context or multiprocessing.get_context(),
                              initializer=_ignore_sigint)
    try:
        keys = {pool.schedule(_pickled_call, args=(fn, args), timeout=max_wall_s): key
                for key, args in tasks}
        pending = set(keys)
        while pending:
            done, pending = cf.wait(pending, timeout=tick_s, return_when=cf.FIRST_COMPLETED)
            for future in done:
                on_outcome(keys[future], _outcome(future, max_wall_s))
            if not done and on_tick is not None:
                on_tick()
    except BaseException:
        pool.stop()                 # kills the workers
        pool.join()
        _reap(before)
        raise
    pool.close()
    pool.join()


def _reap(before):
    """Kill this pool's workers that outlived its stop (a worker pebble started while it was
    stopping, after a Ctrl-C): none is left behind in the user's session."""
    for proc in set(multiprocessing.active_children()) - before:
        if proc.name == _WORKER_NAME:
            proc.kill()
            proc.join(5.0)
