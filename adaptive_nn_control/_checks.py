"""Argument checks shared by the constructors: messages ``argname: expected ...; received ...``."""

import numpy as np


def real_array(value, argname, what="a number or an array of numbers", finite=False,
               allow_bool=True):
    """``value`` as a float array; TypeError naming ``argname`` if it is not real numbers.

    ``finite``: also a ValueError for NaN or inf. ``allow_bool=False`` refuses
    a boolean array.
    """
    try:
        arr = np.asarray(value)
    except Exception:           # ragged nested sequences, ...
        raise TypeError(f"{argname}: expected {what}; received {value!r}") from None
    if arr.dtype.kind not in "iuf" or (not allow_bool and arr.dtype == bool):
        raise TypeError(f"{argname}: expected {what}; received {value!r} "
                        f"(dtype {arr.dtype})")
    arr = arr.astype(float)
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite values; received {arr.tolist()}")
    return arr


def real_vector(value, n, argname, what, shape_what):
    """A finite float vector of shape (n,) (a size-n array is flattened).

    ``what`` describes the numbers (TypeError), ``shape_what`` the shape
    (ValueError: ``expected shape (n,) (shape_what); received shape ...``).
    """
    arr = real_array(value, argname, f"{n} numbers ({what})")
    if arr.size != n or arr.ndim > 1:
        raise ValueError(f"{argname}: expected shape ({n},) ({shape_what}); received "
                         f"shape {arr.shape}")
    arr = arr.reshape(n)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite values; received {arr.tolist()}")
    return arr


def checked_value(fun, args, x, shape, name, context=""):
    """``fun(*args)`` as a float array of ``shape``, finite; clear errors naming ``name``.

    ``x`` is the state the call is made at (for the messages); ``context``
    is appended to the expected shape (e.g. ``" for n = 2"``).
    """
    at = f"x = {np.asarray(x).tolist()}"
    try:
        val = np.asarray(fun(*args), dtype=float)
    except Exception as exc:
        raise ValueError(f"{name}: failed when called at {at}: {exc}") from exc
    if val.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}{context}; received {val.shape} "
                         f"at {at}")
    if not np.all(np.isfinite(val)):
        raise ValueError(f"{name}: returned non-finite values at {at}")
    return val
