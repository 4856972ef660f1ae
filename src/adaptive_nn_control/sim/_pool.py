"""A small pool of worker processes in which one run can fail without taking the others.

:class:`concurrent.futures.ProcessPoolExecutor` cannot stop a run that has
started, and when one of its workers dies it marks every pending run as
broken, the culprit's and all the innocent ones alike. The sweep runner
needs both things it cannot do, so it runs its default pool here: one
:func:`multiprocessing.Pipe` per worker, one run in a worker at a time, so
that the parent always knows which run a worker holds. A run over its
wall-time budget has its worker killed; a worker that dies fails only the
run it held; either way a fresh worker takes the next run.
"""

import multiprocessing
import signal
import time
import traceback
from collections import deque
from multiprocessing.connection import wait

__all__ = ["WorkerDiedError", "over_budget", "run_in_processes"]

#: How long the parent waits for an idle worker to exit at the end, in seconds.
_JOIN_S = 5.0


class WorkerDiedError(RuntimeError):
    """The worker process that held a run died before sending its result back."""


def _worker_main(conn):
    """Serve ``(key, fn, args)`` tasks from ``conn`` until it sends None or closes.

    Ctrl-C is the parent's to handle (it kills the workers), so a worker
    ignores SIGINT instead of dying with a traceback of its own.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        key, fn, args = task
        outcome = fn(*args)
        try:
            conn.send((key, outcome))
        except Exception as exc:        # noqa: BLE001 - the result could not be pickled
            conn.send((key, (False, (f"{type(exc).__name__}: the run's result could not be "
                                     f"sent back from its worker process ({exc}); return "
                                     f"plain values", traceback.format_exc(), None))))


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


class _Worker:
    """One worker process, its end of the pipe, and the run it holds (if any)."""

    def __init__(self, ctx):
        self.conn, child = ctx.Pipe(duplex=True)
        # not a daemon, so that a scenario may start processes of its own; the
        # parent stops or kills every worker on every way out of the pool
        self.proc = ctx.Process(target=_worker_main, args=(child,), name="sweep-worker")
        self.proc.start()
        child.close()                   # so that the parent sees EOF when the worker dies
        self.key = None
        self.started = None

    def give(self, key, fn, args):
        self.conn.send((key, fn, args))
        self.key, self.started = key, time.monotonic()

    def take(self):
        """The key and outcome of the run this worker holds, once its pipe or process is ready."""
        key = self.key
        try:
            got_key, outcome = self.conn.recv()
        except (EOFError, OSError):
            return key, self._died()
        except Exception as exc:        # noqa: BLE001 - the result could not be unpickled here
            value = (f"{type(exc).__name__}: the run's result could not be unpickled in the "
                     f"parent process ({exc})", traceback.format_exc(), None)
            self.key = None
            return key, (False, value)
        assert got_key == key, (got_key, key)
        self.key = None
        return key, outcome

    def _died(self):
        self.proc.join(_JOIN_S)
        message = (f"WorkerDiedError: the worker process running this run died: "
                   f"{_exit_cause(self.proc.exitcode)}; no other run was affected")
        text = f"{message}\n(worker pid {self.proc.pid}, exit code {self.proc.exitcode})\n"
        self.key = None
        return False, (message, text, WorkerDiedError(message.split(": ", 1)[1]))

    def kill(self):
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(_JOIN_S)
        self.conn.close()

    def stop(self):
        """Ask an idle worker to exit; kill it if it does not within a few seconds."""
        try:
            self.conn.send(None)
        except (OSError, ValueError):
            pass
        self.proc.join(_JOIN_S)
        self.kill()


def _give(worker, ctx, key, fn, args):
    """Send a run to ``worker``, or to a fresh one if it is gone; return the worker that has it."""
    if worker is not None and worker.proc.is_alive():
        try:
            worker.give(key, fn, args)
            return worker
        except OSError:                 # it died while idle
            worker.kill()
    worker = _Worker(ctx)
    worker.give(key, fn, args)
    return worker


def _settle(worker, ready, max_wall_s):
    """``(key, outcome)`` of a busy worker's run if it has ended or is over budget, else None."""
    if worker.conn in ready or worker.proc.sentinel in ready:
        key, outcome = worker.take()
        if not worker.proc.is_alive():
            worker.kill()               # reaped; a fresh worker takes its slot
        return key, outcome
    took = time.monotonic() - worker.started
    if max_wall_s is not None and took > max_wall_s:
        key = worker.key
        worker.kill()
        worker.key = None
        return key, over_budget(max_wall_s, took, "its worker process was killed; no other "
                                "run was affected")
    return None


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
        Wall-time budget of one run, counted from the moment it is sent to
        its worker; a run still going then has its worker killed.
    on_tick : callable, optional
        Called with no argument whenever the parent wakes up with nothing
        finished (at least every ``tick_s`` seconds).
    context : multiprocessing context, optional
        Default: :func:`multiprocessing.get_context` (the platform's start
        method).
    """
    ctx = context or multiprocessing.get_context()
    queue = deque(tasks)
    pool = [None] * max(1, min(workers, len(queue)))
    try:
        while True:
            for slot, w in enumerate(pool):
                if queue and (w is None or w.key is None):
                    key, args = queue.popleft()
                    pool[slot] = _give(w, ctx, key, fn, args)
            busy = [w for w in pool if w is not None and w.key is not None]
            if not busy:
                break
            timeout = tick_s
            if max_wall_s is not None:
                now = time.monotonic()
                timeout = min(timeout, max(0.0, min(w.started + max_wall_s - now
                                                    for w in busy)))
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy],
                             timeout))
            ended = [out for out in (_settle(w, ready, max_wall_s) for w in busy)
                     if out is not None]
            for key, outcome in ended:
                on_outcome(key, outcome)
            if not ended and on_tick is not None:
                on_tick()
    except BaseException:
        for w in pool:
            if w is not None:
                w.kill()
        raise
    for w in pool:
        if w is not None:
            if w.proc.is_alive():
                w.stop()
            else:
                w.kill()

