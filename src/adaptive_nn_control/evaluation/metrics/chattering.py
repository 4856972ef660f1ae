"""Chattering metric: the total variation of a control signal per second.

:func:`chattering_index`, on a time grid.
"""

import numpy as np

from ._signals import _as_signal, _as_time

__all__ = ["chattering_index"]


def chattering_index(t, u):
    """Total variation of the control per second of the run.

    ``sum_i sum_k |u_i[k+1] - u_i[k]| / (t[-1] - t[0])``. A square wave of
    amplitude ``A`` (between ``-A`` and ``+A``) that switches ``N`` times
    gives ``2 A N / D``. The value depends on the sampling: switching faster
    than the grid is not seen.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    u : array_like, shape (T,) or (m, T)
        Control signals, one row per channel; channels add.

    Returns
    -------
    float
        In units of ``u`` per unit time.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> float(chattering_index(t, [1.0, -1.0, 1.0, -1.0, 1.0]))  # 4 jumps of 2 in 2 s
    4.0
    """
    t = _as_time(t)
    u = _as_signal(u, t, "u")
    return float(np.sum(np.abs(np.diff(u, axis=1))) / (t[-1] - t[0]))
