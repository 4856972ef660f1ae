r"""The sliding mode's share of the control, window by window, and what sets it.

Section 4 of the paper says that as the networks improve, the
certainty-equivalent control takes a larger share of the control and the
sliding mode a smaller one. :func:`share_by_window` measures that share
(``reproduce`` writes it into ``summary.json``); :func:`case_measures`
measures, window by window, what sets it (the bounds psi, the saturation of
tanh, the model mismatch the networks leave), for the study of
:mod:`~adaptive_nn_control.studies.sliding_share`.

Definitions
-----------
The law's control is ``u* = u_ce + u_s`` exactly (law/kernel.py, before any
actuator limit): ``u_ce`` solves ``G_hat u = -K s - f_hat + xd_dot - C e``
(19)-(20), and the sliding term is (33)-(34),

.. math::
    u_{s,p(k)} = -\operatorname{sgn}(s_k)\,\operatorname{sgn}(g_{k,p(k)})
    \sum_j (M^{-1})_{kj} \sum_m \psi_{jm} |\tanh(s_j q_m/\varepsilon)|\,|q_m|,
    \qquad q = (1, u_{ce}),

with psi adapted by (28), ``psi' = gamma_psi (s q tanh(s q / eps) - sigma
(psi - psi0))``.

The **share** over a window of time is ``RMS |u_s| / RMS |u_ce|``: ``|.|``
the Euclidean norm over the input vector at one instant, RMS over the
window's samples (the run's uniform output grid). The windows are
``[t0, t0 + 10]``, ``(t0 + 10, t0 + 20]``, ... up to the final time (the
last one may be shorter), and the **last third** is ``t >= t0 + 2 (T - t0) / 3``
(as ``rms_error_last_third``). The share **falls** when the last third's is
below ``1 - FLAT_BAND`` times the first window's, **grows** when it is above
``1 + FLAT_BAND`` times it, and stays **flat** in between: the reference's
periods (4 pi and 20 pi / 3 s) do not fit a 10 s window, so the share moves
from window to window even when nothing learns.
"""

import numpy as np

from .._checks import real_array, real_scalar

__all__ = ["WINDOW", "FLAT_BAND", "DEFINITION", "PAPER_CLAIM", "TREND_VERB", "share_by_window",
           "trend", "window_masks", "last_third_mask", "signal", "case_measures"]

#: Width of the windows, in s.
WINDOW = 10.0

#: Relative change of the share, first window to last third, called flat.
FLAT_BAND = 0.1

#: The share, in words (written into every result).
DEFINITION = ("RMS|u_s| / RMS|u_ce| over the window, |.| the Euclidean norm over the input "
              "vector at each instant, with u* = u_ce + u_s")

#: The claim of section 4 of the paper, as issue 11 states it.
PAPER_CLAIM = ("as the networks improve, the certainty-equivalent control takes a larger "
               "share and the sliding mode a smaller one")


def _check_times(t):
    """``t`` as a float array: 1-D, finite, increasing, at least two samples."""
    arr = real_array(t, "t", "a 1-D array of increasing times", finite=True)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(f"t: expected a 1-D array of at least 2 increasing times; received "
                         f"shape {arr.shape}")
    if np.any(np.diff(arr) <= 0):
        i = int(np.argmax(np.diff(arr) <= 0))
        raise ValueError(f"t: expected increasing times; received t[{i}] = {arr[i]:g} >= "
                         f"t[{i + 1}] = {arr[i + 1]:g}")
    return arr


def _check_signal(value, argname, nt):
    """A signal ``(n, len(t))`` of finite numbers (a copy)."""
    arr = real_array(value, argname, "an (n, len(t)) array of numbers", finite=True)
    if arr.ndim != 2 or arr.shape[1] != nt or arr.shape[0] < 1:
        raise ValueError(f"{argname}: expected shape (n, {nt}) (one row per input, one "
                         f"column per time); received shape {arr.shape}")
    return arr


def window_masks(t, width=WINDOW):
    """``[(start, end, mask), ...]``: the windows ``[t0, t0 + w], (t0 + w, t0 + 2 w], ...``.

    The last window ends at ``t[-1]`` (it may be shorter than ``width``);
    every window holds at least one sample of ``t``.
    """
    t = np.asarray(t, float)
    t0, t1 = float(t[0]), float(t[-1])
    count = max(1, int(np.ceil((t1 - t0) / width - 1e-9)))
    edges = [t0 + width * i for i in range(count)] + [t1]
    out = []
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        mask = (t >= lo) & (t <= hi) if i == 0 else (t > lo) & (t <= hi)
        if mask.any():
            out.append((lo, hi, mask))
    return out


def last_third_mask(t):
    """``(start, end, mask)`` of the last third, ``t >= t0 + 2 (t[-1] - t0) / 3``."""
    t = np.asarray(t, float)
    lo = float(t[0] + 2.0 * (t[-1] - t[0]) / 3.0)
    return lo, float(t[-1]), t >= lo


def _rms(v):
    """RMS over the samples of a 1-D signal."""
    return float(np.sqrt(np.mean(np.square(v))))


def _rms_norm(v):
    """RMS over the samples of the Euclidean norm over the rows."""
    return float(np.sqrt(np.mean(np.sum(np.square(v), axis=0))))


def _ratio(a, b):
    """``a / b``, or None when ``b`` is 0 (never NaN)."""
    return a / b if b > 0 else None


def _share(u_ce, u_s, mask):
    ce, sl = _rms_norm(u_ce[:, mask]), _rms_norm(u_s[:, mask])
    return {"rms_u_s": sl, "rms_u_ce": ce, "share": _ratio(sl, ce)}


def trend(first, last, band=FLAT_BAND):
    """'falls', 'grows' or 'flat': the share's change from ``first`` to ``last``.

    'undefined' when either share is None (no certainty-equivalent control
    in the window).
    """
    if first is None or last is None:
        return "undefined"
    if last < (1.0 - band) * first:
        return "falls"
    if last > (1.0 + band) * first:
        return "grows"
    return "flat"


#: Each trend as the verb of a sentence ("the share ...").
TREND_VERB = {"falls": "falls", "grows": "grows", "flat": "stays flat"}


def _statement(windows, third, word):
    first = windows[0]
    if word == "undefined":
        return ("The share is undefined: the certainty-equivalent control is zero in the "
                "first window or in the last third.")
    verdict = "is reproduced" if word == "falls" else "is not reproduced"
    return (f"The sliding mode's share RMS|u_s| / RMS|u_ce| is {first['share']:.3g} over "
            f"[{first['start']:g}, {first['end']:g}] s and {third['share']:.3g} over the "
            f"last third [{third['start']:g}, {third['end']:g}] s: it {TREND_VERB[word]} "
            f"(flat: within {FLAT_BAND:.0%}), so the paper's claim (section 4: {PAPER_CLAIM}) "
            f"{verdict}.")


def share_by_window(t, u_ce, u_s, width=WINDOW):
    """The sliding mode's share of the control per window and over the last third.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times, increasing (a uniform grid: the RMS is over samples).
    u_ce, u_s : array_like, shape (n, T)
        The certainty-equivalent control and the sliding term (the
        controller's ``u_ce[k]`` and ``u_s[k]`` outputs).
    width : float
        Width of the windows in s (> 0).

    Returns
    -------
    dict
        ``definition``; ``windows``: per window ``start``, ``end``,
        ``rms_u_s``, ``rms_u_ce`` and ``share`` = ``rms_u_s / rms_u_ce``
        (None if ``rms_u_ce`` is 0); ``last_third``: the same over the last
        third; ``trend``: 'falls', 'grows' or 'flat' (see :func:`trend`);
        ``paper_claim_reproduced``: whether it falls; ``statement``: the
        result in plain words.
    """
    t = _check_times(t)
    u_ce = _check_signal(u_ce, "u_ce", t.size)
    u_s = _check_signal(u_s, "u_s", t.size)
    if u_s.shape != u_ce.shape:
        raise ValueError(f"u_s: expected the shape of u_ce {u_ce.shape}; received shape "
                         f"{u_s.shape}")
    width = real_scalar(width, "width", "a window width in s > 0", low=0.0, strict=True)
    windows = [{"start": lo, "end": hi, **_share(u_ce, u_s, m)}
               for lo, hi, m in window_masks(t, width)]
    lo, hi, m = last_third_mask(t)
    third = {"start": lo, "end": hi, **_share(u_ce, u_s, m)}
    word = trend(windows[0]["share"], third["share"])
    return {"definition": DEFINITION, "window_s": width, "windows": windows,
            "last_third": third, "trend": word, "paper_claim": PAPER_CLAIM,
            "paper_claim_reproduced": word == "falls",
            "statement": _statement(windows, third, word)}


# -- what sets the share: psi, the saturation of tanh, the model mismatch ------------

#: Every how many output samples the model mismatch is evaluated (0.1 s on the 0.01 s grid).
MISMATCH_STRIDE = 10


def signal(ex, resp, base):
    """The outputs ``base[0] .. base[n-1]`` of a response of ``ex.clsys``, shape (n, T)."""
    n = ex.plant.nstates
    return np.asarray(resp.outputs)[[ex.clsys.output_index[f"{base}[{i}]"] for i in range(n)]]


def _mismatch(ex, resp, u_ce, idx):
    """The model mismatch ``d = (f - f_hat) + (G - G_hat) u_ce`` at the samples ``idx``,
    and the sliding control that would cancel it, ``-G^-1 d`` (the needed ``u_s``)."""
    n = ex.plant.nstates
    x = np.asarray(resp.outputs)[:n]
    xc = ex.ctrl.controller_state(resp)
    d, need = np.empty((n, idx.size)), np.empty((n, idx.size))
    for c, i in enumerate(idx):
        f_hat, G_hat = ex.ctrl.estimates(x[:, i], xc[:, i])
        G = ex.plant.G(resp.time[i], x[:, i], ex.plant.params)
        d[:, c] = ex.plant.f(resp.time[i], x[:, i], ex.plant.params) - f_hat \
            + (G - G_hat) @ u_ce[:, i]
        need[:, c] = -np.linalg.solve(G, d[:, c])
    return d, need


def _channels(ex, resp, u_ce, s, params):
    """Per sample: ``t_jm = tanh(s_j q_m / eps)``, ``q``, psi, and psi's target (n, n+1, T).

    The target is where psi' = 0 at that instant, ``psi0 + s_j q_m t_jm / sigma``
    (None when psi does not move, gamma_psi = 0, or never leaks, sigma = 0).
    """
    P = ex.ctrl.law.parse_params({**ex.ctrl.params, **params})
    q = np.vstack([np.ones(u_ce.shape[1]), u_ce])
    sq = s[:, None, :] * q[None, :, :]
    th = np.tanh(sq / P["eps"])
    target = None
    if P["sigma"] > 0 and np.any(P["gamma_psi"] > 0):
        target = np.asarray(P["psi0"], float)[..., None] + sq * th / P["sigma"]
    return th, q, np.maximum(ex.ctrl.psi(resp), 0.0), target


def _window_measures(ex, m, sub, idx, u_ce, u_s, s, chan, d, need):
    """What sets the share in one window (``m`` on the samples, ``sub`` on ``idx``)."""
    th, q, psi, target = chan
    n = s.shape[0]
    w = psi[..., m] * np.abs(th[..., m]) * np.abs(q[None, :, m])      # psi_jm |t_jm| |q_m|
    Minv = ex.ctrl.law.Minv
    weighted = np.sum(np.abs(th[:, 1:, m]) * np.abs(q[None, 1:, m]), axis=(0, 1))
    plain = n * np.sum(np.abs(q[1:, m]), axis=0)                     # the same with |t| = 1
    return {**_share(u_ce, u_s, m),
            "needed_share": _ratio(_rms_norm(need[:, sub]), _rms_norm(u_ce[:, idx[sub]])),
            "rms_mismatch": _rms_norm(d[:, sub]),
            "rms_s": _rms_norm(s[:, m]),
            "psi_f": _rms_norm(psi[:, 0, m]),
            "psi_g": _rms_norm(psi[:, 1:, m].reshape(-1, m.sum())),
            "psi_g_target": None if target is None else _rms_norm(
                target[:, 1:, m].reshape(-1, m.sum())),
            "tanh_f": float(np.mean(np.abs(th[:, 0, m]))),
            "tanh_g": _ratio(_rms(weighted), _rms(plain)),
            "saturated_g": float(np.mean(np.abs(th[:, 1:, m]) > np.tanh(2.0))),
            "multiplier_fraction": _ratio(_rms_norm(Minv @ w[:, 1:].sum(axis=1)),
                                          _rms_norm(Minv @ w.sum(axis=1)))}


def case_measures(ex, resp, params):
    """The share and what sets it, per window and over the last third of one run.

    Parameters
    ----------
    ex : PaperExample
        The example run (its plant with ``f`` and ``G``, its controller with
        diagnostic outputs, its closed loop and reference).
    resp : TimeResponseData
        A response of ``ex.clsys``.
    params : dict
        The params overrides of the run (for eps, sigma, psi0).

    Returns
    -------
    dict
        ``windows`` and ``last_third`` (the measures below, with ``start``
        and ``end``), ``rms_error_first_10s`` and ``rms_error_last_third``
        (RMS of ``|x - x_d|``).

    Notes
    -----
    Per window, besides the share and its RMS parts:

    - ``needed_share``: the share the sliding term would need to cancel the
      model mismatch exactly, RMS ``|G^-1 d|`` over RMS ``|u_ce|`` with
      ``d = (f - f_hat) + (G - G_hat) u_ce`` (every :data:`MISMATCH_STRIDE`
      samples); ``rms_mismatch``: RMS ``|d|``, what the networks have still
      to learn; ``rms_s``: RMS ``|s|``;
    - ``psi_f``, ``psi_g``: RMS of the norm of psi's f channels ``psi[:, 0]``
      and of its multiplier channels ``psi[:, 1:]``; ``psi_g_target``: the
      same of the value psi relaxes towards, ``psi0 + s q t / sigma``
      (psi grows while below it);
    - ``tanh_f``: mean ``|tanh(s_j / eps)|``; ``tanh_g``: the mean of
      ``|t_jm| = |tanh(s_j q_m / eps)|`` over the multiplier channels,
      weighted by ``|q_m|`` as in ``u_s`` (RMS ratio; 1: saturated);
      ``saturated_g``: the fraction with ``|s_j q_m / eps| > 2``;
    - ``multiplier_fraction``: RMS of ``|M^-1 w_g|`` over RMS ``|M^-1 w|``,
      ``w_j = sum_m psi_jm |t_jm| |q_m|`` and ``w_g`` its sum over m >= 1:
      how much of the sliding term the multiplier channels make.

    As ``|q_m| = |u_ce,m|`` on the multiplier channels, the share is about
    ``psi_g * tanh_g`` times a constant (``M^-1``) once those dominate: it
    grows with psi and falls as tanh leaves saturation.
    """
    n = ex.plant.nstates
    t = resp.time
    u_ce, u_s, s = (signal(ex, resp, b) for b in ("u_ce", "u_s", "s"))
    chan = _channels(ex, resp, u_ce, s, params)
    idx = np.arange(0, t.size, MISMATCH_STRIDE)
    d, need = _mismatch(ex, resp, u_ce, idx)
    parts = [*window_masks(t), last_third_mask(t)]
    rows = [{"start": lo, "end": hi, **_window_measures(ex, m, m[idx], idx, u_ce, u_s, s, chan,
                                                        d, need)} for lo, hi, m in parts]
    e = np.asarray(resp.outputs)[:n] - ex.reference(t)[0]
    return {"windows": rows[:-1], "last_third": rows[-1],
            "rms_error_first_10s": _rms_norm(e[:, t <= t[0] + WINDOW]),
            "rms_error_last_third": _rms_norm(e[:, parts[-1][2]])}
