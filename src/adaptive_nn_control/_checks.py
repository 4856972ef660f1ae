"""The one rule for numbers handed to the package, and messages ``argname: expected ...; received ...``.

A *real number* is a Python or numpy integer or float, or an array of
them. Not real numbers, and refused with a ``TypeError`` naming the
argument: bools (``eps=True`` is a slip, not 1.0), complex numbers (their
imaginary part would be dropped), strings (``u_max='10'`` is not
converted), None, and objects. Every constructor and function of the
package that takes numbers coerces them here:

- :func:`real_array` and :func:`real_scalar` for arguments;
- :func:`integer` for counts and indices (``2.0`` and ``True`` are refused);
- :func:`sample_period` for a block's timebase (``dt``);
- :func:`real_values` for what a user's function returns (f(x), G(x), a
  basis), and :func:`checked_value` to call it with clear errors;
- :func:`shaped` for the shape of what a user's function returns during a
  run, at every call (a :class:`ShapeError` naming the block, the function,
  the time and both shapes);
- :func:`real_vector` for a state of known length;
- :func:`name_string` for a block's or a signal's name (a non-empty string);
- :func:`flag` for a switch (``True`` or ``False``; ``diagnostics='no'`` is a slip, not
  True);
- :func:`string_keys` for a params dict (its keys are parameter names);
- :func:`final_time` for a run's final time on a time grid (:data:`GRID_DT`,
  :data:`MAX_FINAL_TIME`);
- :func:`describe` for a received value shown in a message.
"""

import numbers

import numpy as np

__all__ = ["real_array", "real_scalar", "integer", "sample_period", "real_values",
           "real_vector", "checked_value", "shaped", "ShapeError", "NotRealError",
           "name_string", "flag",
           "string_keys", "describe",
           "final_time", "GRID_DT", "MAX_FINAL_TIME"]

#: Spacing of the commands' time grid (the default of
#: :func:`~adaptive_nn_control.paper_example`).
GRID_DT = 0.01

#: Longest final time a command accepts: every state of the paper's loop
#: (266) is kept at every grid point, about 0.2 GB at 1000 s.
MAX_FINAL_TIME = 1000.0


def _kind_error(value, argname, what, shown=None):
    """TypeError naming ``argname``; the reason from ``value``'s kind, ``shown`` (default
    ``value``) in the message."""
    try:
        kind = "U" if isinstance(value, (str, bytes)) else np.asarray(value).dtype.kind
    except Exception:           # ragged nested sequences, ...
        kind = "O"
    why = {"b": " (a bool is not a number here)", "U": " (a string is not converted)",
           "S": " (a string is not converted)",
           "c": " (complex numbers are not accepted)"}.get(kind, "")
    shown = repr(value if shown is None else shown)
    if len(shown) > 120:
        shown = shown[:117] + "..."
    return TypeError(f"{argname}: expected {what}; received {shown}{why}")


def _holds_bool(value):
    """True if the (nested) sequence of numbers ``value`` has a bool among its entries.

    numpy turns ``[True, 2.0]`` into ``[1.0, 2.0]``; a bool there is a slip as anywhere.
    """
    return any(isinstance(v, (bool, np.bool_)) for v in
               np.array(value, dtype=object).reshape(-1))


def real_array(value, argname, what="a number or an array of numbers", finite=False,
               shape=None):
    """``value`` as a new float array, if it is real numbers; else TypeError naming ``argname``.

    ``finite``: also a ValueError for NaN or inf. ``shape``: the shape
    required (ValueError otherwise). The caller's object is never kept or
    changed: the result is a copy.
    """
    if isinstance(value, (str, bytes)) or value is None:
        raise _kind_error(value, argname, what)
    try:
        arr = np.array(value)
    except Exception:           # ragged nested sequences, ...
        raise _kind_error(value, argname, what) from None
    if arr.dtype.kind not in "iuf":
        raise _kind_error(value, argname, what) from None
    if isinstance(value, (list, tuple)) and _holds_bool(value):
        raise _kind_error(np.array(value, dtype=bool), argname, what, shown=value)
    arr = arr.astype(float)
    if shape is not None and arr.shape != tuple(shape):
        raise ValueError(f"{argname}: expected shape {tuple(shape)} ({what}); received shape "
                         f"{arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{argname}: expected finite values; received {arr.tolist()}")
    return arr


def real_scalar(value, argname, what="a number", *, finite=True, low=None, strict=False,
                high=None):
    """``value`` as a float, if it is one real number; else TypeError naming ``argname``.

    ``finite``: NaN and inf are a ValueError (with ``finite=False``, NaN
    still is). ``low``/``high``: bounds, ``strict`` makes ``low`` exclusive;
    ``what`` states them (``"a number > 0"``), for the messages.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise _kind_error(value, argname, what)
    v = float(value)
    if np.isnan(v) or (finite and not np.isfinite(v)):
        raise ValueError(f"{argname}: expected {what}; received {value!r}")
    if (low is not None and (v <= low if strict else v < low)) or (high is not None
                                                                and v > high):
        raise ValueError(f"{argname}: expected {what}; received {value!r}")
    return v


def sample_period(value, argname="dt", continuous=True):
    """A block's timebase: 0 for continuous time (if ``continuous``), else a period > 0 in s.

    python-control's other timebases are refused: ``dt=True`` (discrete with
    an unspecified period, which no plant can be sampled at) and ``None``
    (either), as are a negative, NaN or infinite period.
    """
    what = ("0 (continuous time) or a sample period > 0 in seconds" if continuous
            else "a sample period > 0 in seconds")
    if value is True or value is None:
        raise ValueError(f"{argname}: expected {what}; received {value!r} (python-control's "
                         "unspecified timebase: give the period)")
    v = real_scalar(value, argname, what, low=0.0, strict=not continuous)
    if v == 0.0 and not continuous:
        raise ValueError(f"{argname}: expected {what}; received {value!r}")
    return v


def integer(value, argname, what="an integer", low=None):
    """``value`` as an int, if it is an integer (not a bool, not a float); else TypeError."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise _kind_error(value, argname, what)
    if low is not None and value < low:
        raise ValueError(f"{argname}: expected {what}; received {value!r}")
    return int(value)


def real_values(value, name, at=""):
    """What a user's function returned, as a float array; TypeError if it is not real numbers.

    ``name`` names the function (``'f'``, ``'G'``, ``'basis'``), ``at``
    where it was called (appended to the message).
    """
    try:
        arr = np.asarray(value)
    except Exception:
        arr = None
    if arr is None or arr.dtype.kind not in "iuf":
        kind = "nothing" if value is None else (
            "complex numbers" if arr is not None and arr.dtype.kind == "c" else
            f"{type(value).__name__}" + (f" of dtype {arr.dtype}" if arr is not None else ""))
        raise TypeError(f"{name}: expected real numbers; received {kind}{at}")
    return arr.astype(float)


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


def checked_value(fun, args, x, shape, name, context="", form=None):
    """``fun(*args)`` as a float array of ``shape``, finite and real; clear errors naming ``name``.

    ``x`` is the state the call is made at (for the messages); ``context``
    is appended to the expected shape (e.g. ``" for n = 2"``); ``form``, the
    call form the user's function is called in (``"f(x, params)"``), is shown
    when it fails.
    """
    at = f"x = {np.asarray(x).tolist()}"
    try:
        out = fun(*args)
    except Exception as exc:
        how = f" as {form}" if form else ""
        raise ValueError(f"{name}: failed when called{how} at {at}: {type(exc).__name__}: "
                         f"{exc}") from exc
    val = real_values(out, name, f" at {at}")
    if val.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}{context}; received {val.shape} "
                         f"at {at}")
    if not np.all(np.isfinite(val)):
        raise ValueError(f"{name}: returned non-finite values at {at}")
    return val


class ShapeError(ValueError):
    """A user's function returned a value of the wrong shape during a run.

    ``function`` names it (``'f'``, ``'G'``, ``'T'``, ``'f0'``, ...),
    ``expected`` and ``received`` are the shapes (``received`` may be a
    description, for a value that has no shape), ``block`` and ``t`` say
    where and when (either may be None: the message then leaves it out;
    :func:`~adaptive_nn_control.simulate` says them from the run).
    :attr:`detail` is the message without the block and the time.
    """

    def __init__(self, function, expected, received, block=None, t=None, context=""):
        self.function, self.expected, self.received = function, tuple(expected), received
        self.block, self.t = block, t
        self.detail = (f"{function}: expected shape {self.expected}{context}; received "
                       f"{'shape ' if isinstance(received, tuple) else ''}{received}")
        where = ", ".join(([f"block {block!r}"] if block is not None else [])
                          + ([f"at t = {t:.6g} s"] if t is not None else []))
        super().__init__(f"{where}: {self.detail}" if where else self.detail)


class NotRealError(ShapeError):
    """A user's function returned values that are not real numbers (complex, bool) during
    a run: a :class:`ShapeError` whose :attr:`detail` says the dtype received."""

    def __init__(self, function, expected, dtype, block=None, t=None, context=""):
        super().__init__(function, expected, str(dtype), block, t, context)
        self.detail = (f"{function}: expected real numbers of shape {self.expected}{context}; "
                       f"received {dtype}")
        where = ", ".join(([f"block {block!r}"] if block is not None else [])
                          + ([f"at t = {t:.6g} s"] if t is not None else []))
        self.args = (f"{where}: {self.detail}" if where else self.detail,)


_FLOAT = np.dtype(float)


def shaped(value, shape, function, block=None, t=None, context=""):
    """``value``, what a user's function returned during a run, if its shape is ``shape``.

    Cheap (a comparison of ``value.shape`` and of the dtype's kind) when it is
    a real array of that shape, the case to be fast; a list or a number of
    that shape comes back as an array. A value that is not real numbers
    (complex, bool: numpy would drop the imaginary part or take True as 1.0)
    is a :class:`NotRealError`; any other shape a :class:`ShapeError` naming
    ``function``, ``block``, the time ``t`` and both shapes (numpy would
    broadcast a scalar or a row, or the kernel read part of it, and the run
    would go on with a wrong answer).
    """
    if (getattr(value, "shape", None) == shape
            and getattr(value, "dtype", _FLOAT).kind in "fiu"):
        return value
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):             # ragged
        raise ShapeError(function, shape, describe(value), block, t, context) from None
    if arr.dtype.kind not in "fiuO":
        raise NotRealError(function, shape, arr.dtype, block, t, context)
    try:
        arr = arr.astype(float, copy=False)
    except (TypeError, ValueError):             # objects that are not numbers
        raise ShapeError(function, shape, describe(value), block, t, context) from None
    if arr.shape != shape:
        raise ShapeError(function, shape, arr.shape, block, t, context)
    return arr


def name_string(value, argname="name"):
    """``value`` if it is a non-empty string (a block's or a label's name); else ``TypeError``."""
    if not isinstance(value, str) or not value:
        raise TypeError(f"{argname}: expected a non-empty string; received {value!r}")
    return value


def flag(value, argname, *, none=False, what=None):
    """``value`` as a bool, if it is ``True`` or ``False`` (or a numpy bool); else TypeError.

    A switch takes nothing else: ``1``, ``'no'`` (truthy, so it would turn
    the switch on) and ``np.array([True])`` are refused. ``none``: None is
    accepted too (and returned), for a switch whose None has a meaning of
    its own (``progress=None``: on a terminal only). ``what``: the message's
    expected values instead of ``True or False`` (``None, True or False``).
    """
    if value is None and none:
        return None
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind == "b":
        value = value[()]
    if not isinstance(value, (bool, np.bool_)):
        what = what or ("None, True or False" if none else "True or False")
        shown = repr(value)
        raise TypeError(f"{argname}: expected {what}; received "
                        f"{shown if len(shown) <= 60 else shown[:57] + '...'}")
    return bool(value)


def string_keys(params, argname="params", what="string keys (parameter names)"):
    """``params`` if every key of it is a string; else TypeError naming the first other key.

    ``params`` is a dict of parameter names to values (a controller's
    tunables, a sweep's parameter set).
    """
    for key in params:
        if not isinstance(key, str):
            raise TypeError(f"{argname}: expected {what}; received the key {key!r} "
                            f"({type(key).__name__})")
    return params


def describe(value):
    """``value`` as a message shows it: its type and its repr, cut at 60 characters."""
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def final_time(T, argname="T", dt=GRID_DT, maximum=MAX_FINAL_TIME, *, error=ValueError):
    """``T`` as a float: finite, at least one step ``dt`` of the grid, at most ``maximum``.

    Parameters
    ----------
    T : float
        Final time in s.
    argname : str
        Name used in the message (``--T`` on the command line).
    dt : float
        Spacing of the time grid: the shortest run is one step.
    maximum : float
        Longest run accepted.
    error : type
        The exception raised for a value out of range (a ``ValueError``;
        the commands' :func:`~adaptive_nn_control.commands.output.check_final_time` raises their
        ``UsageError``).

    Returns
    -------
    T : float

    Raises
    ------
    TypeError
        ``T`` is not a real number.
    error
        ``T`` is not finite, or outside ``[dt, maximum]``.
    """
    expected = (f"a final time in s of at least {dt:g} (one step of the {dt:g} s time grid) "
                f"and at most {maximum:g}")
    if isinstance(T, (bool, np.bool_)) or not isinstance(T, numbers.Real):
        raise TypeError(f"{argname}: expected {expected}; received {T!r}")
    if not (np.isfinite(T) and dt <= T <= maximum):
        raise error(f"{argname}: expected {expected}; received {float(T)!r}")
    return float(T)
