"""The budget of a run's right-hand-side evaluations, and the studies' time-grid limit.

A rule of running a simulation: :func:`evaluation_budget` turns a run's
``max_evaluations`` argument (``'auto'``, None or an integer) into the
budget :func:`~adaptive_nn_control.simulate` enforces, so that a diverging
run fails in about a second instead of running for minutes.
:data:`MAX_GRID_POINTS` bounds the time grid of a study (``T / dt + 1``
points), refused before it is allocated.
"""

import math
import numbers

import numpy as np

from .._checks import describe

__all__ = ["evaluation_budget", "check_grid", "EVALUATIONS_PER_SECOND", "MIN_EVALUATIONS",
           "MAX_GRID_POINTS"]

#: Default budget of right-hand-side evaluations per simulated second. The
#: paper's example needs about 340 per second over 60 s (20 276 in all) and
#: 230 with a 70% loss of control effectiveness (``G_scale=0.3``, 10 s), so
#: this leaves a healthy run 50 times its need; a diverging one (e.g.
#: ``G_scale=-1``, whose steps shrink to nothing within 0.2 s) spends it in
#: about a second on the compiled engine instead of running for minutes.
EVALUATIONS_PER_SECOND = 20_000

#: Floor of the default budget, for short horizons.
MIN_EVALUATIONS = 100_000

#: The largest time grid of a study (``T / dt + 1`` points): a bound on memory.
MAX_GRID_POINTS = 10 ** 6


def evaluation_budget(T, max_evaluations="auto"):
    """The budget of right-hand-side evaluations for a run of ``T`` simulated seconds.

    ``"auto"``: ``max(MIN_EVALUATIONS, EVALUATIONS_PER_SECOND * T)``
    (:data:`EVALUATIONS_PER_SECOND`, :data:`MIN_EVALUATIONS`); None: no
    budget; an integer >= 1: itself.
    """
    if isinstance(max_evaluations, str) and max_evaluations == "auto":
        return max(MIN_EVALUATIONS, int(math.ceil(EVALUATIONS_PER_SECOND * T)))
    if max_evaluations is None:
        return None
    if isinstance(max_evaluations, (bool, np.bool_)) or not isinstance(
            max_evaluations, numbers.Integral) or max_evaluations < 1:
        raise ValueError(f"max_evaluations: expected 'auto', None or an integer >= 1; "
                         f"received {describe(max_evaluations)}")
    return int(max_evaluations)


def check_grid(T, dt, argname):
    """A grid of at most a study's points (``T / dt + 1``), refused before it is allocated."""
    if T / dt + 1 > MAX_GRID_POINTS:
        raise ValueError(f"{argname}: expected a grid of at most {MAX_GRID_POINTS} points "
                         f"over T = {T:g} s; received {argname} = {dt:g} ({T / dt + 1:.3g} "
                         "points)")
