"""The argument checks shared by the reference modules (private).

Channel counts (:func:`_check_n`), real arrays (:func:`_real_array`) and
positive per-channel numbers (:func:`_positive_channels`), each raising an
error that names the argument.
"""

import numbers

import numpy as np

from .._checks import real_array


# -- validation helpers ------------------------------------------------------

def _check_n(n, argname="n"):
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (numbers.Integral, np.integer)):
        raise TypeError(f"{argname}: expected an integer >= 1; received {n!r} "
                        f"({type(n).__name__})")
    if n < 1:
        raise ValueError(f"{argname}: expected an integer >= 1; received {n!r}")
    return int(n)


def _real_array(value, argname, what):
    """``value`` as a float array, or TypeError if it is not real numbers."""
    return real_array(value, argname, what)


def _positive_channels(value, n, argname):
    """Validate a positive scalar or (n,) array; return a float or an (n,) array."""
    what = f"a positive number or an array of {n} positive numbers"
    arr = _real_array(value, argname, what)
    if arr.ndim == 0:
        out = float(arr)
    elif arr.shape == (n,):
        out = arr.copy()
    else:
        raise ValueError(f"{argname}: expected {what} (shape () or ({n},)); "
                         f"received shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite values; received {np.asarray(value).tolist()}")
    if not np.all(arr > 0):
        raise ValueError(f"{argname}: expected values > 0; received {np.asarray(value).tolist()}")
    return out
