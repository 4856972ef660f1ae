"""Tracking metrics: integrals, RMS, peak and settling time of an error, and all at once.

:func:`iae`, :func:`ise`, :func:`itae`, :func:`rms_error`,
:func:`peak_error` and :func:`settling_time` of an error signal on a time
grid; :func:`tracking_metrics` collects them, with the control metrics of
:mod:`.effort` and :mod:`.chattering`, into a :class:`TrackingMetrics`.
"""

import dataclasses
import math

import numpy as np
from scipy.integrate import trapezoid

from ._signals import _as_signal, _as_time, _error_norm, _is_response, _positive, _window_mask
from .chattering import chattering_index
from .effort import control_energy, peak_control

__all__ = [
    "TrackingMetrics",
    "iae",
    "ise",
    "itae",
    "peak_error",
    "rms_error",
    "settling_time",
    "tracking_metrics",
]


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
