"""Metrics of a python-control time response.

:func:`response_metrics` picks the tracked signals and the controls out of a
single-trace :class:`control.TimeResponseData` by name or output index, and
computes :func:`~.tracking.tracking_metrics` on them.
"""

import numbers

import numpy as np

from ..._checks import real_array
from ._signals import _as_signal, _as_time, _is_response
from .tracking import tracking_metrics

__all__ = ["response_metrics"]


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
