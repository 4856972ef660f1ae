"""The argument checks the metrics share (private).

Time grids (:func:`_as_time`), signals on them (:func:`_as_signal`), the
Euclidean norm of an error over its rows (:func:`_error_norm`), positive
numbers (:func:`_positive`), time windows (:func:`_window_mask`) and the
test that an object is a :class:`control.TimeResponseData`
(:func:`_is_response`), each raising an error that names the argument.
"""

import math

import numpy as np

from ..._checks import real_array, real_scalar


# -- validation ------------------------------------------------------------

def _as_time(t, name="t"):
    """Return t as a finite, strictly increasing 1-D float array of >= 2 samples."""
    arr = real_array(t, name, "a strictly increasing 1-D array of times")
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a strictly increasing 1-D array; "
                         f"received shape {arr.shape}")
    if arr.size < 2:
        raise ValueError(f"{name}: expected at least 2 samples; received {arr.size}")
    if not np.all(np.isfinite(arr)):
        k = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ValueError(f"{name}: expected finite times; received {arr[k]} at index {k}")
    dt = np.diff(arr)
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0])
        raise ValueError(f"{name}: expected a strictly increasing 1-D array; received "
                         f"t[{k}] = {arr[k]:.6g} followed by t[{k + 1}] = {arr[k + 1]:.6g}")
    return arr


def _as_signal(x, t, name):
    """Return x as a finite 2-D float array (rows, len(t))."""
    arr = real_array(x, name, "a real array of shape (T,) or (n, T)")
    if arr.ndim == 1:
        arr = arr[None, :]
    elif arr.ndim != 2:
        raise ValueError(f"{name}: expected an array of shape (T,) or (n, T); "
                         f"received shape {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name}: expected at least one signal row; "
                         f"received shape {arr.shape}")
    if arr.shape[1] != t.size:
        raise ValueError(f"{name}: expected {t.size} samples to match t; "
                         f"received {arr.shape[1]}")
    if not np.all(np.isfinite(arr)):
        i, k = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"{name}: expected finite values; received {arr[i, k]} "
                         f"in row {i} at t = {t[k]:.6g} (index {k})")
    return arr


def _error_norm(t, e, name="e"):
    """Validate t and e and return (t, |e|) with |e| the Euclidean norm over rows."""
    t = _as_time(t)
    e = _as_signal(e, t, name)
    return t, np.sqrt(np.sum(e * e, axis=0))


def _positive(value, name, allow_zero=False):
    """Return value as a float, checking it is a finite positive real number."""
    kind = "non-negative" if allow_zero else "positive"
    return real_scalar(value, name, f"a finite {kind} number", low=0.0, strict=not allow_zero)


def _window_mask(t, window):
    """Boolean mask of the samples with t0 <= t <= t1, or all samples for None."""
    if window is None:
        return np.ones(t.size, dtype=bool)
    w = real_array(window, "window", "None or a pair (t0, t1) of times")
    if w.shape != (2,):
        raise TypeError(f"window: expected None or a pair (t0, t1) of times; received "
                        f"{window!r}")
    t0, t1 = float(w[0]), float(w[1])
    if math.isnan(t0) or math.isnan(t1) or not t0 < t1:
        raise ValueError(f"window: expected t0 < t1; received ({t0!r}, {t1!r})")
    mask = (t >= t0) & (t <= t1)
    if np.count_nonzero(mask) < 2:
        raise ValueError(f"window: expected at least 2 samples of t in [{t0:.6g}, {t1:.6g}]; "
                         f"received {np.count_nonzero(mask)} (t spans "
                         f"[{t[0]:.6g}, {t[-1]:.6g}])")
    return mask


def _is_response(obj):
    return hasattr(obj, "time") and hasattr(obj, "output_labels") and hasattr(obj, "y")
