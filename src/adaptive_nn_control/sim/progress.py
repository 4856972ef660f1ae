"""A progress bar and a wall-time budget for long runs, on either engine.

:class:`Watch` follows one run: :meth:`Watch.update` is called with the
simulated time every few steps (from python-control's right-hand side, or
from the compiled integrator through numba's object mode, by the integer
token of :func:`watching`), moves a :mod:`tqdm` bar and says whether the
wall-time budget is spent.
"""

import importlib.util
import itertools
import sys
import time
from contextlib import contextmanager

# tqdm's notebook bars need ipywidgets; without it tqdm.auto warns on import in a
# notebook, so the plain bar is taken there
if importlib.util.find_spec("ipywidgets") is not None:
    from tqdm.auto import tqdm
else:
    from tqdm.std import tqdm

__all__ = ["Watch", "watching", "report"]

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
        self.bar = tqdm(total=self.t1 - self.t0, desc=desc, unit="s", unit_scale=False,
                        delay=0 if progress else 2.0, leave=False,
                        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s simulated "
                                   "[{elapsed}<{remaining}]") if self.shows(progress) else None

    @staticmethod
    def shows(progress):
        """Whether ``progress`` (True, False or None: on a terminal) shows a bar."""
        return progress if progress is not None else getattr(sys.stderr, "isatty", bool)()

    def update(self, t, nfev=0):
        """At simulated time t: move the bar; True once the wall-time budget is spent."""
        if self.bar is not None:
            self.bar.update(min(t, self.t1) - self.t0 - self.bar.n)
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.spent = True
        return self.spent

    def close(self):
        if self.bar is not None:
            self.bar.close()


@contextmanager
def watching(watch):
    """``watch`` under an integer token for :func:`report` (-1 when there is nothing to watch)."""
    if watch is None:
        yield -1
        return
    token = next(_TOKENS)
    _WATCHES[token] = watch
    try:
        yield token
    finally:
        del _WATCHES[token]
        watch.close()


def report(token, t, nfev):
    """The compiled integrator's call: :meth:`Watch.update` of the watch of ``token``."""
    return _WATCHES[token].update(t, nfev)
