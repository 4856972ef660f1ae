r"""Sampled references: functions of time, with their derivatives, on a time grid.

:func:`sample_reference` samples analytic references and their derivatives
(given, or by a fourth-order centred difference with step
:data:`NUMERIC_STEP`) onto a time grid, stacked ``[xd; xd_dot]``, ready as the
input array ``U`` of :func:`control.input_output_response` (which
interpolates ``U`` linearly between time points).
"""

import numpy as np

from .._checks import flag
from ._args import _check_n, _positive_channels, _real_array

__all__ = [
    "NUMERIC_STEP",
    "sample_reference",
]


def _normalize_funcs(funcs, argname):
    """Return ('vector', f) for one callable or ('list', [f_i]) for a list of callables."""
    if callable(funcs):
        return "vector", funcs
    if isinstance(funcs, (list, tuple)):
        if len(funcs) == 0:
            raise ValueError(f"{argname}: expected a callable or a non-empty list of "
                             "callables; received an empty list")
        for i, f in enumerate(funcs):
            if not callable(f):
                raise TypeError(f"{argname}[{i}]: expected a callable r_i(t); "
                                f"received {type(f).__name__}")
        return "list", list(funcs)
    raise TypeError(f"{argname}: expected a callable r(t) or a list of callables; "
                    f"received {type(funcs).__name__}")


def _as_values(value, argname, t):
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{argname}: expected real numbers at t = {t!r}; "
                         f"received {value!r}") from exc
    return arr


def _count_channels(kind, f, t0, argname):
    if kind == "list":
        return len(f)
    try:
        val = f(t0)
    except Exception as exc:
        raise ValueError(f"{argname}: failed when called at t = {t0!r}: {exc}") from exc
    val = _as_values(val, argname, t0)
    if val.ndim > 1:
        raise ValueError(f"{argname}: expected shape (n,) for a scalar t; "
                         f"received shape {val.shape}")
    return int(val.size)


def _evaluate_one(f, t, shape_vec, shape_pt, argname, vectorized):
    """Evaluate f on the grid t; shape_vec for the whole grid, shape_pt per point."""
    T = t.size
    if vectorized is not False:
        try:
            out = np.asarray(f(t), dtype=float)
        except Exception as exc:
            if vectorized:
                raise ValueError(f"{argname}: failed when called with the time vector: "
                                 f"{exc}") from exc
            out = None
        if out is not None:
            if out.shape == shape_vec:
                return out
            if shape_vec == (1, T) and out.shape == (T,):      # one channel
                return out.reshape(shape_vec)
            if vectorized:
                raise ValueError(f"{argname}: expected shape {shape_vec} for a time vector "
                                 f"of length {T}; received shape {out.shape}")
    cols = []
    for tk in t:
        tk = float(tk)
        try:
            val = f(tk)
        except Exception as exc:
            raise ValueError(f"{argname}: failed when called at t = {tk!r}: {exc}") from exc
        val = _as_values(val, argname, tk)
        if val.size != int(np.prod(shape_pt)) or val.ndim > 1:
            raise ValueError(f"{argname}: expected shape {shape_pt} at t = {tk!r}; "
                             f"received shape {val.shape}")
        cols.append(val.reshape(shape_pt))
    return np.stack(cols, axis=-1).reshape(shape_vec)


def _evaluate(kind, f, t, n, argname, vectorized):
    """Values of the references on the grid, shape (n, T)."""
    T = t.size
    if kind == "vector":
        out = _evaluate_one(f, t, (n, T), (n,), argname, vectorized)
    else:
        out = np.vstack([_evaluate_one(fi, t, (1, T), (), f"{argname}[{i}]", vectorized)
                         for i, fi in enumerate(f)])
    bad = ~np.isfinite(out)
    if bad.any():
        i, k = np.argwhere(bad)[0]
        raise ValueError(f"{argname}: returned a non-finite value in channel {i} "
                         f"at t = {float(t[k])!r}")
    return out


#: Default step of the numerical derivative: eps**(1/5) ~ 7.4e-4, which balances
#: truncation and round-off of the fourth-order centred difference for
#: references varying on a time scale of about 1 (error ~ eps**(4/5) ~ 3e-13).
NUMERIC_STEP = float(np.finfo(float).eps ** 0.2)


def sample_reference(funcs, timepts, derivs=None, *, n=None, numeric=False, step=None,
                     vectorized=None):
    r"""Sample references xd(t) and their derivatives onto a grid, stacked as ``U``.

    Parameters
    ----------
    funcs : callable or list of callables
        Either one callable ``r(t)`` returning shape (n,) for a scalar t (and,
        if vectorized, shape (n, T) for a time vector of length T), or a list
        of n scalar callables ``r_i(t)``.
    timepts : array_like, shape (T,)
        Strictly increasing, finite time points (the ``T`` of
        :func:`control.input_output_response`).
    derivs : callable or list of callables, optional
        The derivatives, in the same form as ``funcs``. Required unless
        ``numeric=True``.
    n : int, optional
        Expected number of channels (e.g. the controller's n); checked
        against ``funcs`` and ``derivs``. Default: inferred from ``funcs``.
    numeric : bool
        If True and ``derivs`` is None, differentiate ``funcs`` numerically
        with the fourth-order centred difference

        .. math::
            \dot r(t) \approx \frac{-r(t+2h) + 8 r(t+h) - 8 r(t-h) + r(t-2h)}{12 h},

        with ``h = step``. For a reference of amplitude A varying at up to
        omega rad/s the error is about ``A omega (h omega)^4 / 30``
        (truncation) plus about ``eps (A + |t| A omega) / h`` (round-off):
        below 1e-10 A for ``omega <= 1`` rad/s and ``|t| <= 100`` with the
        default step; for faster references take ``step ~ NUMERIC_STEP / omega``.
        ``funcs`` must be smooth and defined on ``[t0 - 2h, tf + 2h]``; for
        references with kinks (steps, ramps) give ``derivs`` or use
        :func:`command_filter`.
    step : float, optional
        Step h of the numerical derivative, in the units of t (> 0; default
        :data:`NUMERIC_STEP` = ``eps**(1/5)`` ~ 7.4e-4).
    vectorized : bool, optional
        None (default): call each callable once with the whole time vector
        and, if that fails or the result does not have the expected shape,
        call it point by point. True: require vectorized callables. False:
        always call point by point.

    Returns
    -------
    ndarray, shape (2n, T)
        ``[xd[0..n-1]; xd_dot[0..n-1]]``, rows in the order of the
        controller's (or closed loop's) inputs ``xd[i]``, ``xd_dot[i]``.

    Raises
    ------
    TypeError, ValueError
        On non-callables, mismatched channel counts, wrong shapes,
        non-finite values, a bad time grid, or ``derivs=None`` without
        ``numeric=True``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 3)
    >>> U = sample_reference([np.sin, np.cos], t, derivs=[np.cos, lambda s: -np.sin(s)])
    >>> U.shape
    (4, 3)
    >>> bool(np.allclose(U[2], np.cos(t)))
    True

    Numerical derivatives are opt-in:

    >>> U = sample_reference(lambda s: np.array([s**3]), t, numeric=True)
    >>> bool(np.allclose(U[1], 3 * t**2, atol=1e-9))
    True
    """
    t = _real_array(timepts, "timepts", "a 1-D array of time points")
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"timepts: expected a non-empty 1-D array; received shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("timepts: expected finite time points; received non-finite values")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("timepts: expected strictly increasing time points")
    vectorized = flag(vectorized, "vectorized", none=True)
    numeric = flag(numeric, "numeric")

    kind, f = _normalize_funcs(funcs, "funcs")
    nf = _count_channels(kind, f, float(t[0]), "funcs")
    if n is None:
        n = nf
    else:
        n = _check_n(n, "n")
        if nf != n:
            raise ValueError(f"funcs: expected {n} reference channels; received {nf}")
    xd = _evaluate(kind, f, t, n, "funcs", vectorized)

    if derivs is not None:
        if numeric:
            raise ValueError("numeric: expected False when derivs is given; received True")
        dkind, df = _normalize_funcs(derivs, "derivs")
        nd = _count_channels(dkind, df, float(t[0]), "derivs")
        if nd != n:
            raise ValueError(f"derivs: expected {n} reference channels; received {nd}")
        xd_dot = _evaluate(dkind, df, t, n, "derivs", vectorized)
    elif numeric:
        if step is None:
            step = NUMERIC_STEP
        step = _positive_channels(step, 1, "step")
        if np.ndim(step):
            step = float(step[0])
        h = float(step)
        vals = [_evaluate(kind, f, t + k * h, n, "funcs", vectorized) for k in (-2, -1, 1, 2)]
        xd_dot = (vals[0] - 8.0 * vals[1] + 8.0 * vals[2] - vals[3]) / (12.0 * h)
    else:
        raise ValueError("derivs: expected the derivatives of funcs (or numeric=True for "
                         "numerical differentiation); received None")
    return np.vstack([xd, xd_dot])
