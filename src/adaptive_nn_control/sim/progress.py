"""A progress bar, a wall-time budget and Ctrl-C for long runs, on either engine.

:class:`Watch` follows one run: :meth:`Watch.update` is called with the
simulated time every few steps (from python-control's right-hand side, or
from the compiled integrator through numba's object mode, by the integer
token of :func:`watching`), moves a :mod:`tqdm` bar and says whether the
run must stop: its wall-time budget is spent, or Ctrl-C was pressed.

Compiled code cannot be interrupted by a signal: Python runs its signal
handlers only between bytecodes. The compiled integrator therefore reports
to its watch every few hundred steps, bar or no bar, and during a compiled
run :func:`watching` turns Ctrl-C (SIGINT, under Python's default handler)
into a request that the next report sees; the run stops there and
:func:`~adaptive_nn_control.simulate` raises ``KeyboardInterrupt`` with
the finished part of the response.
"""

import importlib.util
import itertools
import signal
import sys
import threading
import time
from contextlib import contextmanager

# tqdm's notebook bars need ipywidgets; without it tqdm.auto warns on import in a
# notebook, so the plain bar is taken there
if importlib.util.find_spec("ipywidgets") is not None:
    from tqdm.auto import tqdm
else:
    from tqdm.std import tqdm

__all__ = ["Watch", "watching", "report", "interrupted", "GO_ON", "SPENT", "INTERRUPTED"]

_WATCHES = {}
_TOKENS = itertools.count()


class Watch:
    """Progress over ``[t0, t1]`` and a wall-time deadline for one run.

    ``progress``: True shows a bar, False none, None one only when stderr
    is a terminal and the run lasts more than 2 s. ``max_wall_s``: the
    budget (None: none).
    """

    def __init__(self, t0, t1, max_wall_s=None, progress=None, desc="simulate"):
        self.t0, self.t1 = float(t0), float(t1)
        self.deadline = None if max_wall_s is None else time.perf_counter() + max_wall_s
        self.spent = False
        self.interrupted = False        # Ctrl-C during a compiled run (see watching)
        self.bar = tqdm(total=self.t1 - self.t0, desc=desc, unit="s", unit_scale=False,
                        delay=0 if progress else 2.0, leave=False,
                        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s simulated "
                                   "[{elapsed}<{remaining}]") if self.shows(progress) else None

    @staticmethod
    def shows(progress):
        """Whether ``progress`` (True, False or None: on a terminal) shows a bar."""
        return progress if progress is not None else getattr(sys.stderr, "isatty", bool)()

    def update(self, t, nfev=0):
        """At simulated time t: move the bar; True once the run must stop (budget, Ctrl-C)."""
        if self.bar is not None:
            self.bar.update(min(t, self.t1) - self.t0 - self.bar.n)
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.spent = True
        return self.spent or self.interrupted

    def close(self):
        if self.bar is not None:
            self.bar.close()


@contextmanager
def watching(watch, sigint=False):
    """``watch`` under an integer token for :func:`report` (-1 when there is nothing to watch).

    ``sigint``: for a compiled run, Ctrl-C sets ``watch.interrupted`` instead
    of raising (a ``KeyboardInterrupt`` raised inside numba's object-mode
    glue would surface as a ``SystemError``); only in the main thread, and
    only while SIGINT has Python's default handler, which is put back after.
    """
    if watch is None:
        yield -1
        return
    token = next(_TOKENS)
    _WATCHES[token] = watch
    previous = None
    if (sigint and threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
        def on_sigint(signum, frame):
            watch.interrupted = True
        previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield token
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        del _WATCHES[token]
        watch.close()


def interrupted(token):
    """Whether Ctrl-C was pressed during the run of ``token`` (see :func:`watching`)."""
    watch = _WATCHES.get(token)
    return watch is not None and watch.interrupted


#: What :func:`report` returns: go on, the wall-time budget is spent, Ctrl-C was pressed
#: (the last two are the integrators' statuses).
GO_ON, SPENT, INTERRUPTED = 0, -4, -6


def report(token, t, nfev):
    """The compiled integrator's call: :meth:`Watch.update` of the watch of ``token``,
    as :data:`GO_ON`, :data:`SPENT` or :data:`INTERRUPTED`."""
    watch = _WATCHES[token]
    if not watch.update(t, nfev):
        return GO_ON
    return INTERRUPTED if watch.interrupted else SPENT
