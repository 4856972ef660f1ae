"""Control effort metrics: the energy and the peak of a control signal.

:func:`control_energy` (``int |u|**2 dt``) and :func:`peak_control`
(``max |u_i|``), on a time grid.
"""

import numpy as np
from scipy.integrate import trapezoid

from ._signals import _as_signal, _as_time

__all__ = ["control_energy", "peak_control"]


def control_energy(t, u):
    """Control energy ``int |u(t)|**2 dt`` summed over the channels.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    u : array_like, shape (T,) or (m, T)
        Control signals, one row per channel.

    Returns
    -------
    float
        The trapezoid-rule integral of ``sum_i u_i(t)**2``.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> float(control_energy(t, np.vstack([np.full(5, 1.0), np.full(5, 2.0)])))
    10.0
    """
    t = _as_time(t)
    u = _as_signal(u, t, "u")
    return float(trapezoid(np.sum(u * u, axis=0), t))


def peak_control(t, u):
    """Largest magnitude of any control channel over the run, ``max_k max_i |u_i(t_k)|``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    u : array_like, shape (T,) or (m, T)
        Control signals, one row per channel.

    Returns
    -------
    float
        In units of ``u``: what an actuator must deliver at least once.

    Examples
    --------
    >>> float(peak_control([0.0, 1.0, 2.0], [[1.0, -3.0, 2.0], [0.5, 0.5, 0.5]]))
    3.0
    """
    t = _as_time(t)
    u = _as_signal(u, t, "u")
    return float(np.max(np.abs(u)))
