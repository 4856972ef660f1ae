"""Tracking and control metrics for simulated runs, as pure functions.

Every function takes a time grid ``t`` (1-D, strictly increasing, possibly
nonuniform) and signals sampled on it. An error ``e`` may be a scalar signal
of shape ``(T,)`` or a vector signal of shape ``(n, T)``; a vector error is
reduced to its Euclidean norm over rows at each time,
``|e|(t_k) = sqrt(sum_i e_i(t_k)**2)``, so that for ``e = (x - x_d, z - z_d)``
the metrics measure the distance to the reference point. A control ``u`` may
have shape ``(T,)`` or ``(m, T)``. Integrals use the trapezoid rule on the
given grid, so they are exact for signals that are piecewise linear between
samples.

Nothing here plots, prints or simulates. :func:`tracking_metrics` collects
all metrics from arrays and :func:`response_metrics` from a
:class:`control.TimeResponseData`.
"""

import dataclasses
import math
import numbers

import numpy as np
from scipy.integrate import trapezoid

from ..._checks import real_array, real_scalar

__all__ = [
    "TrackingMetrics",
    "chattering_index",
    "control_energy",
    "peak_control",
    "iae",
    "ise",
    "itae",
    "peak_error",
    "response_metrics",
    "rms_error",
    "settling_time",
    "tracking_metrics",
]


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


# -- integral metrics ------------------------------------------------------

def iae(t, e):
    """Integral of the absolute error, ``int |e(t)| dt``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Error; a vector error is reduced to its Euclidean norm at each time.

    Returns
    -------
    float
        The trapezoid-rule integral over ``[t[0], t[-1]]``.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> float(iae(t, np.full(5, -3.0)))
    6.0
    >>> float(iae(t, np.vstack([np.full(5, 3.0), np.full(5, 4.0)])))  # |(3, 4)| = 5
    10.0
    """
    t, en = _error_norm(t, e)
    return float(trapezoid(en, t))


def ise(t, e):
    """Integral of the squared error, ``int |e(t)|**2 dt``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Error; for a vector error ``|e|**2`` is the sum of squares of the rows.

    Returns
    -------
    float
        The trapezoid-rule integral over ``[t[0], t[-1]]``.

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 5)
    >>> float(ise(t, np.full(5, 3.0)))
    18.0
    """
    t, en = _error_norm(t, e)
    return float(trapezoid(en * en, t))


def itae(t, e):
    """Integral of time-weighted absolute error, ``int (t - t[0]) |e(t)| dt``.

    Time is measured from the start of the run, so the result does not
    depend on where the grid starts.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Error; a vector error is reduced to its Euclidean norm at each time.

    Returns
    -------
    float
        The trapezoid-rule integral over ``[t[0], t[-1]]``; for a constant
        error ``c`` it is ``|c| D**2 / 2`` with ``D = t[-1] - t[0]``
        (exact, since the integrand is linear).

    Examples
    --------
    >>> t = np.linspace(10.0, 12.0, 5)
    >>> float(itae(t, np.full(5, 3.0)))
    6.0
    """
    t, en = _error_norm(t, e)
    return float(trapezoid((t - t[0]) * en, t))


def rms_error(t, e, window=None):
    """Root-mean-square error over the run or over a time window.

    The mean is over time, not samples:
    ``sqrt(int_w |e|**2 dt / (w1 - w0))`` with the trapezoid rule on the
    samples in the window, so a nonuniform grid does not bias it.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Error; a vector error is reduced to its Euclidean norm at each time.
    window : (float, float), optional
        ``(t0, t1)``: use the samples with ``t0 <= t <= t1`` (inclusive) and
        the duration between the first and last of them. At least two
        samples must fall in the window. Default: the whole run.

    Returns
    -------
    float

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 9)
    >>> e = np.where(t < 2.0, 10.0, 0.5)
    >>> float(rms_error(t, e, window=(2.0, 4.0)))
    0.5
    """
    t, en = _error_norm(t, e)
    mask = _window_mask(t, window)
    tw, ew = t[mask], en[mask]
    return float(np.sqrt(trapezoid(ew * ew, tw) / (tw[-1] - tw[0])))


def peak_error(t, e, window=None):
    """Largest error norm over the samples of the run or of a time window.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Error; a vector error is reduced to its Euclidean norm at each time.
    window : (float, float), optional
        ``(t0, t1)``: use the samples with ``t0 <= t <= t1`` (inclusive; at
        least two). Default: the whole run.

    Returns
    -------
    float
        ``max_k |e(t_k)|`` over the selected samples (the peak between
        samples is not seen).

    Examples
    --------
    >>> t = np.array([0.0, 1.0, 2.0, 3.0])
    >>> float(peak_error(t, [0.0, -2.0, 1.0, 0.5]))
    2.0
    >>> float(peak_error(t, [0.0, -2.0, 1.0, 0.5], window=(2.0, 3.0)))
    1.0
    """
    t, en = _error_norm(t, e)
    return float(np.max(en[_window_mask(t, window)]))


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


def settling_time(t, e, tol=0.05, scale=None):
    """First time after which the error norm stays inside a band.

    The band is ``|e| < band`` with ``band = tol`` when ``scale`` is None
    (absolute tolerance) and ``band = tol * scale`` otherwise (relative
    tolerance). The settling time is the time at which ``|e|`` last enters
    the band for good, found by linear interpolation between the last
    sample outside the band and the next one; it is ``t[0]`` if every sample
    is inside. Only the samples are judged, over the finite run.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Error; a vector error is reduced to its Euclidean norm at each time.
    tol : float, default 0.05
        Positive tolerance: absolute, or a fraction of ``scale``.
    scale : float or {"initial", "peak"}, optional
        Makes ``tol`` relative: a positive number, ``"initial"`` for
        ``|e(t[0])|`` or ``"peak"`` for ``max |e|``. If the chosen scale is
        zero the error is identically zero at the start (``"initial"``) or
        everywhere (``"peak"``), and the result is ``t[0]``.

    Returns
    -------
    float
        The settling time, in the units of ``t`` (absolute, not measured
        from ``t[0]``), or ``inf`` if the last sample is outside the band
        (never settled). Never NaN.

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 5)
    >>> float(settling_time(t, [1.0, 0.0, 0.0, 0.2, 0.0], tol=0.1))
    3.5
    >>> float(settling_time(t, [1.0, 0.0, 0.0, 0.2, 0.0], tol=0.5, scale="initial"))
    0.5
    >>> float(settling_time(t, [1.0, 1.0, 1.0, 1.0, 1.0], tol=0.5))
    inf
    """
    t, en = _error_norm(t, e)
    tol = _positive(tol, "tol")
    if scale is None:
        band = tol
    elif isinstance(scale, str):
        if scale == "initial":
            ref = en[0]
        elif scale == "peak":
            ref = np.max(en)
        else:
            raise ValueError(f"scale: expected None, a positive number, 'initial' or "
                             f"'peak'; received {scale!r}")
        if ref == 0.0:
            return float(t[0])
        band = tol * float(ref)
    else:
        band = tol * _positive(scale, "scale")
    outside = np.flatnonzero(en >= band)
    if outside.size == 0:
        return float(t[0])
    k = int(outside[-1])
    if k == t.size - 1:
        return math.inf
    # |e| crosses the band between t[k] (en >= band) and t[k+1] (en < band)
    frac = (en[k] - band) / (en[k] - en[k + 1])
    return float(t[k] + frac * (t[k + 1] - t[k]))


# -- all metrics at once ---------------------------------------------------

@dataclasses.dataclass(frozen=True)
class TrackingMetrics:
    """All tracking and control metrics of one run.

    Attributes
    ----------
    iae, ise, itae : float
        See :func:`iae`, :func:`ise`, :func:`itae` (whole run).
    rms_error : float
        :func:`rms_error` over the whole run.
    rms_error_last_third : float
        :func:`rms_error` over :attr:`last_third`.
    peak_error : float
        :func:`peak_error` over the whole run.
    control_energy, peak_control, chattering_index : float
        See :func:`control_energy`, :func:`peak_control` and
        :func:`chattering_index`; NaN when no control was given.
    settling_time : float
        :func:`settling_time` with band :attr:`settle_band`; ``inf`` when the
        error never settled (never NaN).
    settle_band : float
        The absolute band ``|e| < settle_band`` used for the settling time.
    duration : float
        ``t[-1] - t[0]``.
    last_third : (float, float)
        The window ``(t[0] + 2 D / 3, t[-1])`` of ``rms_error_last_third``.
    """

    iae: float
    ise: float
    itae: float
    rms_error: float
    rms_error_last_third: float
    peak_error: float
    control_energy: float
    peak_control: float
    chattering_index: float
    settling_time: float
    settle_band: float
    duration: float
    last_third: tuple

    def as_dict(self):
        """The metrics as a plain ``dict`` of field name to value.

        Examples
        --------
        >>> m = tracking_metrics([0.0, 1.0, 2.0], [1.0, 1.0, 1.0])
        >>> sorted(m.as_dict())[:3]
        ['chattering_index', 'control_energy', 'duration']
        """
        return dataclasses.asdict(self)


def tracking_metrics(t, e, u=None, *, settle_tol=0.05, settle_scale=None):
    """Compute every metric of a run from plain arrays.

    Parameters
    ----------
    t : array_like, shape (T,)
        Strictly increasing times (any spacing).
    e : array_like, shape (T,) or (n, T)
        Tracking error, e.g. ``y - y_ref``; a vector error is reduced to its
        Euclidean norm at each time.
    u : array_like, shape (T,) or (m, T), optional
        Control signals. If omitted, ``control_energy`` and
        ``chattering_index`` are NaN.
    settle_tol : float, default 0.05
        Tolerance for :func:`settling_time`.
    settle_scale : float or {"initial", "peak"}, optional
        Scale for :func:`settling_time`; None (default) makes ``settle_tol``
        absolute.

    Returns
    -------
    TrackingMetrics

    See Also
    --------
    response_metrics : the same from a :class:`control.TimeResponseData`.

    Examples
    --------
    >>> t = np.linspace(0.0, 3.0, 4)
    >>> m = tracking_metrics(t, [0.3, 0.0, 0.0, 0.0], u=[1.0, 0.0, 1.0, 1.0])
    >>> m.iae, m.peak_error, m.rms_error_last_third, m.chattering_index
    (0.15, 0.3, 0.0, 0.6666666666666666)
    >>> m.settling_time, m.last_third
    (0.8333333333333334, (2.0, 3.0))
    """
    if _is_response(t):
        raise TypeError("t: expected an array of times; received a TimeResponseData "
                        "(use response_metrics(resp, refs, outputs, controls))")
    t = _as_time(t)
    e = _as_signal(e, t, "e")
    if u is not None:
        u = _as_signal(u, t, "u")
    duration = float(t[-1] - t[0])
    last_third = (float(t[0] + 2.0 * duration / 3.0), float(t[-1]))
    if t[-1] - last_third[0] <= 0 or np.count_nonzero(t >= last_third[0]) < 2:
        # fewer than two samples in the last third: use the last interval
        last_third = (float(t[-2]), float(t[-1]))
    tol = _positive(settle_tol, "settle_tol")
    en = np.sqrt(np.sum(e * e, axis=0))
    if settle_scale is None:
        band = tol
    elif isinstance(settle_scale, str) and settle_scale in ("initial", "peak"):
        band = tol * float(en[0] if settle_scale == "initial" else np.max(en))
    elif isinstance(settle_scale, str):
        raise ValueError(f"settle_scale: expected None, a positive number, 'initial' or "
                         f"'peak'; received {settle_scale!r}")
    else:
        band = tol * _positive(settle_scale, "settle_scale")
    return TrackingMetrics(
        iae=iae(t, e),
        ise=ise(t, e),
        itae=itae(t, e),
        rms_error=rms_error(t, e),
        rms_error_last_third=rms_error(t, e, window=last_third),
        peak_error=peak_error(t, e),
        control_energy=math.nan if u is None else control_energy(t, u),
        peak_control=math.nan if u is None else peak_control(t, u),
        chattering_index=math.nan if u is None else chattering_index(t, u),
        settling_time=settling_time(t, e, tol, scale=settle_scale),
        settle_band=band,
        duration=duration,
        last_third=last_third,
    )


# -- from a TimeResponseData -----------------------------------------------

def _is_response(obj):
    return hasattr(obj, "time") and hasattr(obj, "output_labels") and hasattr(obj, "y")


def _response_arrays(resp):
    """Return (t, {kind: (labels, data (k, T))}) of a single-trace response."""
    t = _as_time(resp.time, "resp.time")
    groups = {}
    for kind, attr, labels in (("outputs", "y", resp.output_labels),
                               ("inputs", "u", resp.input_labels),
                               ("states", "x", resp.state_labels)):
        data = getattr(resp, attr, None)
        if data is None or not labels:
            groups[kind] = ([], np.empty((0, t.size)))
            continue
        data = np.asarray(data, dtype=float)
        if data.ndim == 3:
            if data.shape[1] != 1:
                raise ValueError(f"resp: expected a single-trace response; received "
                                 f"{data.shape[1]} traces (from {kind} of shape {data.shape})")
            data = data[:, 0, :]
        data = data.reshape(len(labels), -1)
        groups[kind] = (list(labels), data)
    return t, groups


def _select(groups, signals, name):
    """Rows of the named or indexed signals; names are looked up in order."""
    if isinstance(signals, (str, numbers.Integral)):
        signals = [signals]
    try:
        signals = list(signals)
    except TypeError:
        raise TypeError(f"{name}: expected a list of signal names or output indices; "
                        f"received {type(signals).__name__}") from None
    if not signals:
        raise ValueError(f"{name}: expected at least one signal; received an empty list")
    out_labels, out_data = groups["outputs"]
    rows = []
    for s in signals:
        if isinstance(s, bool) or not isinstance(s, (str, numbers.Integral)):
            raise TypeError(f"{name}: expected signal names (str) or output indices (int); "
                            f"received {s!r} of type {type(s).__name__}")
        if isinstance(s, numbers.Integral):
            if not -len(out_labels) <= s < len(out_labels):
                raise ValueError(f"{name}: output index {s} out of range; the response "
                                 f"has {len(out_labels)} outputs {out_labels}")
            rows.append(out_data[int(s)])
            continue
        for kind in ("outputs", "inputs", "states"):
            labels, data = groups[kind]
            if s in labels:
                rows.append(data[labels.index(s)])
                break
        else:
            avail = "; ".join(f"{k} {groups[k][0]}" for k in ("outputs", "inputs", "states"))
            raise ValueError(f"{name}: signal {s!r} not found in the response; "
                             f"available: {avail}")
    return np.vstack(rows)


def response_metrics(resp, refs, outputs, controls=None, *, settle_tol=0.05,
                     settle_scale=None):
    """Compute every metric of a simulated run from a time response.

    The error is ``e = y - refs`` for the tracked signals ``y`` (one row
    each), and the metrics are those of :func:`tracking_metrics` on
    ``(resp.time, e, u)``.

    Parameters
    ----------
    resp : control.TimeResponseData
        A single-trace response, e.g. from :func:`control.input_output_response`.
    refs : array_like, shape (n, T), or (T,) when n == 1
        Reference for each tracked signal, sampled on ``resp.time``.
    outputs : str, int or list of str/int
        The n tracked signals. A name is looked up among the response's
        output labels, then its input labels, then its state labels; an
        integer indexes the outputs.
    controls : str, int or list of str/int, optional
        The control signals, resolved as ``outputs``. If omitted,
        ``control_energy`` and ``chattering_index`` are NaN.
    settle_tol, settle_scale
        As for :func:`tracking_metrics`.

    Returns
    -------
    TrackingMetrics

    Examples
    --------
    >>> import control as ct
    >>> lag = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y")
    >>> t = np.linspace(0.0, 10.0, 201)
    >>> resp = ct.input_output_response(lag, t, np.ones_like(t))
    >>> m = response_metrics(resp, np.ones_like(t), "y", "u")
    >>> round(m.iae, 2), round(m.settling_time, 1)  # y = 1 - exp(-t): iae ~ 1, ts ~ ln 20
    (1.0, 3.0)
    """
    if not _is_response(resp):
        raise TypeError(f"resp: expected a control.TimeResponseData; received "
                        f"{type(resp).__name__} (use tracking_metrics(t, e, u) for arrays)")
    t, groups = _response_arrays(resp)
    y = _select(groups, outputs, "outputs")
    r = real_array(refs, "refs", f"a real array of shape ({y.shape[0]}, {t.size})")
    if r.ndim == 1 and y.shape[0] == 1:
        r = r[None, :]
    if r.shape != y.shape:
        raise ValueError(f"refs: expected shape {y.shape} (one row per tracked output, "
                         f"one column per time); received shape {r.shape}")
    _as_signal(r, t, "refs")
    u = None if controls is None else _select(groups, controls, "controls")
    return tracking_metrics(t, y - r, u, settle_tol=settle_tol, settle_scale=settle_scale)
