r"""Analytic references: vector sinusoids with their exact derivatives.

:func:`sinusoid` returns the two functions ``xd(t)``, ``xd_dot(t)`` (for
:func:`~adaptive_nn_control.signals.sampled.sample_reference`);
:class:`Sinusoid` is the same reference as an object that pickles, with the
second derivative a mechanical plant needs.
"""

import numpy as np

from .._checks import real_array
from ._args import _real_array

__all__ = [
    "Sinusoid",
    "sinusoid",
]


def sinusoid(amplitude, omega, phase=0.0, offset=0.0):
    r"""Vector sinusoid ``offset + amplitude sin(omega t + phase)`` and its derivative.

    Parameters
    ----------
    amplitude, omega, phase, offset : float or array_like, shape (n,)
        Broadcast together to n channels; omega in rad/s.

    Returns
    -------
    func, deriv : callable
        Vectorized: shape (n,) for a scalar t, (n, T) for a time vector;
        ``deriv(t) = amplitude omega cos(omega t + phase)``. Pass them to
        :func:`sample_reference`.

    Examples
    --------
    The paper's reference ``xd = (3 sin 0.5t, 2 sin(0.3t + 0.5))``:

    >>> import numpy as np
    >>> from adaptive_nn_control.signals import sample_reference
    >>> r, dr = sinusoid([3.0, 2.0], [0.5, 0.3], phase=[0.0, 0.5])
    >>> t = np.linspace(0, 60, 601)
    >>> U = sample_reference(r, t, dr)
    >>> U.shape
    (4, 601)
    >>> bool(np.allclose(U[3], 0.6 * np.cos(0.3 * t + 0.5)))
    True
    >>> r(0.0).shape, r(t).shape
    ((2,), (2, 601))
    """
    args = {}
    for nm, val in (("amplitude", amplitude), ("omega", omega), ("phase", phase),
                    ("offset", offset)):
        arr = _real_array(val, nm, "a number or a 1-D array of numbers")
        if arr.ndim > 1:
            raise ValueError(f"{nm}: expected a number or a 1-D array; received shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{nm}: expected finite values; received {arr.tolist()}")
        args[nm] = np.atleast_1d(arr)
    try:
        A, w, p, c = np.broadcast_arrays(*args.values())
    except ValueError:
        shapes = ", ".join(f"{k} {v.shape}" for k, v in args.items())
        raise ValueError(f"amplitude, omega, phase, offset: expected shapes that broadcast "
                         f"to (n,); received {shapes}") from None
    ref = Sinusoid.__new__(Sinusoid)
    ref.amplitude, ref.omega, ref.phase, ref.offset = (np.array(a, dtype=float)
                                                       for a in (A, w, p, c))
    return ref.value, ref.derivative


class Sinusoid:
    """A vector sinusoid reference, ``reference(t) -> (xd, xd_dot)`` (it pickles).

    ``Sinusoid(amplitude, omega, phase=0.0, offset=0.0)`` takes the
    arguments of :func:`sinusoid` (checked there); ``value(t)`` and
    ``derivative(t)`` are the two functions :func:`sinusoid` returns, and
    calling it gives both, the form a
    :class:`~adaptive_nn_control.evaluation.effort_matched.Study` takes.

    >>> ref = Sinusoid([3.0, 2.0], [0.5, 0.3], phase=[0.0, 0.5])
    >>> xd, xd_dot = ref(np.linspace(0.0, 1.0, 3))
    >>> xd.shape, xd_dot.shape
    ((2, 3), (2, 3))
    """

    def __init__(self, amplitude, omega, phase=0.0, offset=0.0):
        checked = sinusoid(amplitude, omega, phase, offset)[0].__self__
        self.__dict__.update(checked.__dict__)

    def _arg(self, t):
        t = real_array(t, "t", "a time or a 1-D array of times (finite numbers)", finite=True)
        if t.ndim > 1:
            raise ValueError(f"t: expected a scalar or a 1-D array; received shape {t.shape}")
        if t.ndim == 1:
            return self.omega[:, None] * t[None, :] + self.phase[:, None]
        return self.omega * t + self.phase

    @staticmethod
    def _col(v, t):
        return v[:, None] if np.ndim(t) == 1 else v

    def value(self, t):
        """``offset + amplitude sin(omega t + phase)``."""
        return self._col(self.offset, t) + self._col(self.amplitude, t) * np.sin(self._arg(t))

    def derivative(self, t):
        """``amplitude omega cos(omega t + phase)``."""
        return self._col(self.amplitude * self.omega, t) * np.cos(self._arg(t))

    def second_derivative(self, t):
        """``-amplitude omega^2 sin(omega t + phase)``."""
        return -self._col(self.amplitude * self.omega ** 2, t) * np.sin(self._arg(t))

    def __call__(self, t):
        return self.value(t), self.derivative(t)

    def mechanical(self, t):
        """``(qd, qd_dot, qd_ddot)``: the reference of a mechanical plant, exact derivatives."""
        return self.value(t), self.derivative(t), self.second_derivative(t)
