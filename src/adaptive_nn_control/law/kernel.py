r"""The law, compiled: one instant of the neural sliding-mode controller.

Each line below is one equation of the paper (numbers in the comments),
written in plain loops over rows j, channels m and weights, as on a
blackboard; numba compiles it once and caches the machine code on disk.
Everything the law needs comes in three read-only records:

- :class:`FeatureMap`: the bases of all networks, as tables (every shipped
  basis is evaluated here; a user's own basis arrives as precomputed
  features, ``xi_external``);
- :class:`LawSpec`: the networks' layout, the bounds on G, the pairing and
  ``M^-1``, the actuator limits (fixed when the controller is built);
- :class:`Tunables`: c, k, eps, sigma, gamma_psi, psi0, delta and the
  per-weight rates and leakages (from ``params``, so they can change from
  run to run).

The features ``xi(x)`` are computed in :mod:`adaptive_nn_control.law.features`.
:func:`law` gives the derivative of the controller state (the continuous
law); :func:`sampled_update` is its discrete form, one sample period of a
sampled-data controller (forward Euler, then the projections).

The controller state is ``xc = [eta (n), theta (all weights), psi (n (n+1))]``,
``psi[j, m]`` in row-major order. Symbols: ``e = x - x_d``, ``s`` the
sliding variable, ``q = (1, u_1, ..., u_n)`` the channels, ``t_jm =
tanh(s_j q_m / eps)``.

The equations are stated, in general form, on the theory page of the
documentation (``docs/theory.md``).
"""

from math import tanh
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import register_jitable

from .._numba import by_pointer, internal, struct_from

from .features import (GAUSSIAN, HAT, NORMALIZED_GAUSSIAN, FeatureMap, features,
                       features_into)

__all__ = ["FeatureMap", "LawSpec", "Tunables", "Work", "GAUSSIAN", "NORMALIZED_GAUSSIAN",
           "HAT", "EXACT", "SMOOTH", "OFF", "SIGMA_MOD", "E_MOD", "NO_LEAKAGE", "features",
           "law", "law_fresh", "step", "sampled_step", "sampled_update", "work", "n_outputs"]

# kinds of sliding term
EXACT, SMOOTH, OFF = 0, 1, 2
# learning modifications: the leakage of (27)-(28) as is, scaled by |s_j|, or none
SIGMA_MOD, E_MOD, NO_LEAKAGE = 0, 1, 2


class LawSpec(NamedTuple):
    """What the law is built from: networks, bounds, gains, limits (fixed per controller)."""

    n: int
    net_row: np.ndarray            # row j of the plant that the network belongs to
    net_channel: np.ndarray        # channel m: 0 for f_j, k + 1 for g_jk
    net_weights: np.ndarray        # first weight of the network in theta
    net_size: np.ndarray           # its number of weights
    net_features: np.ndarray       # first feature of its group in xi
    theta0: np.ndarray             # prior weights (initial value, leakage target)
    G_lower: np.ndarray            # (n, n) known bounds on G
    G_upper: np.ndarray
    proj_lower: np.ndarray         # per weight: projection box (-inf, inf: none)
    proj_upper: np.ndarray
    proj_inv_layer: np.ndarray     # 1 / width of the projection's boundary layer
    projected: np.ndarray          # the weights with a box
    Minv: np.ndarray               # (n, n) inverse of the comparison matrix, >= 0
    pairing: np.ndarray            # row k driven by input pairing[k]
    diag_sign: np.ndarray          # sgn g_{k, p(k)}
    sliding: int                   # EXACT, SMOOTH or OFF
    u_max: np.ndarray              # actuator limits; empty: none
    freeze: bool                   # anti-windup: hold the updates while saturated
    aw_layer: float                # anti-windup fade, fraction of u_max
    diagnostics: bool              # outputs s, u_ce, u_s, domain_excess, G_clipped (aw_hold)
    domain_lower: np.ndarray       # (n,) where the networks are defined
    domain_upper: np.ndarray
    modification: int              # SIGMA_MOD, E_MOD or NO_LEAKAGE
    adapt_input: bool              # the block reads an input 'adapt' after xd_dot
    order: int                     # 1: xdot = f + G u; 2: qddot = f + G u (x = (q, qdot))


class Tunables(NamedTuple):
    """The tunables of one run, from ``params``."""

    c: np.ndarray                  # (n,) integral gains C (15)
    k: np.ndarray                  # (n,) gain K on s in (19)-(20); the paper: 1
    eps: float                     # boundary layer of tanh (23)
    sigma: float                   # leakage of psi (28), and the networks' default
    delta: float                   # smooth variant's width
    gamma_psi: np.ndarray          # (n, n + 1) rates of psi (28)
    psi0: np.ndarray               # (n, n + 1) leakage targets of psi
    rate: np.ndarray               # per weight: Gamma of its network (27)
    sigma_theta: np.ndarray        # per weight: the leakage sigma of its network (27)
    lam: np.ndarray                # (n,) Lambda of the filtered error r = edot + Lambda e


class Work(NamedTuple):
    """Scratch arrays of one evaluation of the law (see :func:`work`); never state."""

    xi: np.ndarray                 # the features
    phi: np.ndarray                # one factor's features
    f_hat: np.ndarray
    G_raw: np.ndarray              # G_hat before clipping
    G_hat: np.ndarray
    e: np.ndarray
    s: np.ndarray
    r: np.ndarray                  # right-hand side of (19)-(20)
    u: np.ndarray
    q: np.ndarray
    dpsi: np.ndarray
    w: np.ndarray
    u_s: np.ndarray
    M: np.ndarray                  # the elimination's copy of G_hat
    leak: np.ndarray               # per row: the modification's factor on sigma


@register_jitable
def work(F, S):
    """Fresh scratch arrays for :func:`law` (one set per caller: the law stays pure).

    Plain numpy from Python, compiled into its caller from compiled code.
    """
    n = S.n
    return Work(np.empty(F.n_features), np.empty(F.factor_size.max() if F.factor_size.size else 0),
                np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n),
                np.empty(n), np.empty(n), np.empty(n + 1), np.empty(n * (n + 1)), np.empty(n),
                np.empty(n), np.empty((n, n)), np.empty(n))


def n_outputs(n, diagnostics, limited):
    """The block's number of outputs: u*, then s, u_ce, u_s, domain_excess, G_clipped, aw_hold."""
    return n + (3 * n + 2 + int(limited) if diagnostics else 0)


# -- the law --------------------------------------------------------------------

@internal
def _solve(M, v, u):
    """``u = M^-1 v`` by Gaussian elimination with partial pivoting; M and v are overwritten."""
    n = v.shape[0]
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(M[r, col]) > abs(M[piv, col]):
                piv = r
        if piv != col:
            for c in range(n):
                M[col, c], M[piv, c] = M[piv, c], M[col, c]
            v[col], v[piv] = v[piv], v[col]
        for r in range(col + 1, n):
            factor = M[r, col] / M[col, col]
            for c in range(col, n):
                M[r, c] -= factor * M[col, c]
            v[r] -= factor * v[col]
    for r in range(n - 1, -1, -1):
        acc = v[r]
        for c in range(r + 1, n):
            acc -= M[r, c] * u[c]
        u[r] = acc / M[r, r]


@internal
def _dot(a, b):
    """sum_v a_v b_v, summed in order: the same sum on every CPU (no reassociation)."""
    out = 0.0
    for v in range(a.shape[0]):
        out += a[v] * b[v]
    return out


@by_pointer
def law(F, S, P, xc, x, xd, xd_dot, adapt, f_nominal, G_nominal, xi_external, W, dxc, y,
        trace):
    """One instant of the law: the controller state's derivative ``dxc`` and the outputs ``y``.

    ``adapt``: the adaptation switch, clipped into [0, 1], which scales the
    updates of theta and psi (1 without an ``adapt`` input; NaN passes
    through, so that a NaN switch shows as a non-finite derivative).
    ``f_nominal``, ``G_nominal``: the nominal model f0(x), G0(x) (zeros
    without one); ``xi_external``: the features of the groups the kernel
    does not compute; ``W``: scratch from :func:`work`. ``y`` has
    :func:`n_outputs` entries. ``trace``, if not empty (length
    ``2 n (n + 1)``), receives ``f_hat``, ``G_hat`` before clipping,
    ``G_hat`` clipped and ``e`` (for tests).

    The engine's loop calls it through its address
    (:func:`~adaptive_nn_control.sim.loop.pointers`), so that it is compiled once.
    """
    n = S.n
    nw = S.theta0.shape[0]
    eta = xc[:n]
    theta = xc[n:n + nw]
    psi = xc[n + nw:]                                # psi[j, m] at j (n + 1) + m
    xi, f_hat, G_raw, G_hat = W.xi, W.f_hat, W.G_raw, W.G_hat
    e, s, u, q, u_s = W.e, W.s, W.u, W.q, W.u_s

    # (7): every network's output theta^T xi, summed into f_hat and G_hat
    features_into(F, x, xi_external, xi, W.phi)
    for j in range(n):
        f_hat[j] = f_nominal[j]
        for k in range(n):
            G_raw[j, k] = G_nominal[j, k]
    for i in range(S.net_row.shape[0]):
        w0, w1, f0 = S.net_weights[i], S.net_weights[i] + S.net_size[i], S.net_features[i]
        out = _dot(theta[w0:w1], xi[f0:f0 + w1 - w0])   # network i's weights, its features
        if S.net_channel[i] == 0:
            f_hat[S.net_row[i]] += out
        else:
            G_raw[S.net_row[i], S.net_channel[i] - 1] += out

    # bounded estimate: every g_hat_jk clipped into its known interval
    clipped = 0
    for j in range(n):
        for k in range(n):
            G_hat[j, k] = min(max(G_raw[j, k], S.G_lower[j, k]), S.G_upper[j, k])
            clipped += G_hat[j, k] != G_raw[j, k]
            W.M[j, k] = G_hat[j, k]                  # the elimination's copy

    for j in range(n):
        if S.order == 1:
            e[j] = x[j] - xd[j]                      # (13)-(14)
            v = xd_dot[j]                            # what x_j must follow: xdot_d
        else:
            # a mechanical plant, x = (q, qdot), xd = (q_d, qdot_d), xd_dot = (qdot_d,
            # qddot_d): the filtered error r = edot + Lambda e takes the place of e,
            # rdot = f + G u - (qddot_d - Lambda edot), the paper's form in r
            e_q = x[j] - xd[j]
            e_qdot = x[n + j] - xd[n + j]
            e[j] = e_qdot + P.lam[j] * e_q           # r
            v = xd_dot[n + j] - P.lam[j] * e_qdot
        s[j] = e[j] + P.c[j] * eta[j]                # (15)
        W.r[j] = v - f_hat[j] - P.c[j] * e[j] - P.k[j] * s[j]
    # (19)-(20), general n: G_hat u = -K s - f_hat + xdot_d - C e
    _solve(W.M, W.r, u)
    q[0] = 1.0                                       # q = (1, u)
    for k in range(n):
        q[k + 1] = u[k]

    # the learning modification: the leakage of (27)-(28) as it is (sigma),
    # scaled by |s_j| (e-modification), or none (the pure gradient)
    for j in range(n):
        if S.modification == SIGMA_MOD:
            W.leak[j] = 1.0
        elif S.modification == E_MOD:
            W.leak[j] = abs(s[j])
        else:
            W.leak[j] = 0.0

    # (28), and w_j = sum_m psi_jm |t_jm| |q_m| for the sliding term (psi >= 0
    # in exact arithmetic; the guard drops solver round-off below 0)
    for j in range(n):
        W.w[j] = 0.0
        for m in range(n + 1):
            i = j * (n + 1) + m
            sq = s[j] * q[m]
            t = tanh(sq / P.eps)
            W.dpsi[i] = P.gamma_psi[j, m] * (sq * t - W.leak[j] * P.sigma * (psi[i] - P.psi0[j, m]))
            if psi[i] > 0.0:
                W.w[j] += psi[i] * abs(t) * abs(q[m])

    # (33)-(34), general n: u_s[p(k)] = -sw_k sgn(g_k,p(k)) (M^-1 w)_k
    for k in range(n):
        u_s[k] = 0.0
    if S.sliding != OFF:
        for k in range(n):
            if S.sliding == EXACT:
                sw = (s[k] > 0.0) - (s[k] < 0.0)     # sgn(s_k), the paper's
            else:
                sw = tanh(s[k] / P.delta)            # the smooth variant
            a = 0.0
            for j in range(n):
                a += S.Minv[k, j] * W.w[j]
            u_s[S.pairing[k]] = -sw * S.diag_sign[k] * a

    # u* = u + u_s (5)-(6), clipped to the actuator limits; 'freeze' holds the
    # updates while saturated, faded in over aw_layer beyond the limit so the
    # field stays Lipschitz
    hold = 1.0
    ratio = 0.0
    for k in range(n):
        ustar = u[k] + u_s[k]
        if S.u_max.shape[0]:
            ratio = max(ratio, abs(ustar) / S.u_max[k])
            ustar = min(max(ustar, -S.u_max[k]), S.u_max[k])
        y[k] = ustar
    if S.u_max.shape[0] and S.freeze:
        hold = min(1.0, max(0.0, (1.0 + S.aw_layer - ratio) / S.aw_layer))
    # the adaptation switch scales the learning (theta, psi), not eta
    learn = hold * (1.0 if adapt > 1.0 else (0.0 if adapt < 0.0 else adapt))

    # eta' = e
    for j in range(n):
        dxc[j] = hold * e[j]
    # (27): theta' = Gamma (xi s_j q_m - sigma (theta - theta_0)), sigma per network
    dtheta = dxc[n:n + nw]
    for i in range(S.net_row.shape[0]):
        w0, w1, f0 = S.net_weights[i], S.net_weights[i] + S.net_size[i], S.net_features[i]
        theta_i, xi_i, dtheta_i = theta[w0:w1], xi[f0:f0 + w1 - w0], dtheta[w0:w1]
        theta0_i, rate_i, sigma_i = S.theta0[w0:w1], P.rate[w0:w1], P.sigma_theta[w0:w1]
        j = S.net_row[i]
        sq, leak = s[j] * q[S.net_channel[i]], W.leak[j]
        for v in range(theta_i.shape[0]):
            dtheta_i[v] = learn * rate_i[v] * (
                xi_i[v] * sq - leak * sigma_i[v] * (theta_i[v] - theta0_i[v]))
    # smooth box projection (Lavretsky-Wise) of the projected weights: the
    # outward part of the update fades from 1 to 0 across a layer inside the box
    for wi in S.projected:
        d = dtheta[wi]
        room = S.proj_upper[wi] - theta[wi] if d > 0.0 else theta[wi] - S.proj_lower[wi]
        dtheta[wi] = d * min(1.0, max(0.0, room * S.proj_inv_layer[wi]))
    for i in range(n * (n + 1)):
        dxc[n + nw + i] = learn * W.dpsi[i]                  # (28)

    # the diagnostic outputs
    if S.diagnostics:
        excess = 0.0                                 # how far x is outside the domain
        for j in range(n):
            y[n + j] = s[j]
            y[2 * n + j] = u[j]
            y[3 * n + j] = u_s[j]
        for i in range(S.domain_lower.shape[0]):     # every plant state, n or 2 n
            excess = max(excess, S.domain_lower[i] - x[i], x[i] - S.domain_upper[i])
        y[4 * n] = excess
        y[4 * n + 1] = clipped
        if S.u_max.shape[0]:
            y[4 * n + 2] = 1.0 - hold if S.freeze else 0.0
    if trace.shape[0]:
        for j in range(n):
            trace[j] = f_hat[j]
            trace[n + 2 * n * n + j] = e[j]
            for k in range(n):
                trace[n + j * n + k] = G_raw[j, k]
                trace[n + n * n + j * n + k] = G_hat[j, k]


# -- the entry points from Python ------------------------------------------------------
#
# F, S, P (and the engine's other records) arrive as structs
# (:func:`~adaptive_nn_control._numba.as_struct`): one pointer each.

@njit(cache=True, error_model="numpy")
def law_fresh(F, S, P, xc, x, xd, xd_dot, adapt, f_nominal, G_nominal, xi_external, dxc, y,
              trace):
    """:func:`law` with its own scratch, for one evaluation from Python (tests, analysis)."""
    law(F, S, P, xc, x, xd, xd_dot, adapt, f_nominal, G_nominal, xi_external,
        struct_from(work(F, S)), dxc, y, trace)


@njit(cache=True, error_model="numpy")
def step(F, S, P, xc, x, r, f_nominal, G_nominal, xi_external, n_outputs):
    """The law at one instant: ``(dxc, y)``. This is what the python-control blocks call.

    ``r`` = ``(x_d, xdot_d)``, then ``adapt`` if the law reads it; for a
    mechanical plant (order 2, ``x = (q, qdot)``) ``r = (q_d, qdot_d,
    qddot_d)``, so that the desired state is ``r[:2n]`` and its derivative
    ``r[n:3n]``.
    """
    n, nx = S.n, x.shape[0]                          # nx = order * n plant states
    dxc = np.empty(xc.shape[0])
    y = np.empty(n_outputs)
    adapt = r[n + nx] if S.adapt_input else 1.0
    law(F, S, P, xc, x, r[:nx], r[n:n + nx], adapt, f_nominal, G_nominal, xi_external,
        struct_from(work(F, S)), dxc, y, xi_external[:0])
    return dxc, y


@njit(cache=True, error_model="numpy")
def sampled_step(F, S, P, xc, x, r, f_nominal, G_nominal, xi_external, n_outputs, Ts):
    """One sample of the sampled-data law: ``(xc(k+1), y(k))``.

    :func:`step`, then :func:`sampled_update` over the period ``Ts``.
    """
    dxc, y = step(F, S, P, xc, x, r, f_nominal, G_nominal, xi_external, n_outputs)
    xc_next = np.empty(xc.shape[0])
    sampled_update(S, Ts, xc, dxc, xc_next)
    return xc_next, y


# -- the discrete form ------------------------------------------------------------

@internal
def sampled_update(S, Ts, xc, dxc, xc_next):
    """One sample period of the sampled-data controller: ``xc_next`` from ``xc`` and :func:`law`'s ``dxc``.

    Forward Euler, as an embedded controller updates: ``eta(k+1) = eta(k) +
    Ts e(k)`` (exact for the held error), ``theta(k+1) = theta(k) + Ts
    theta'(k)`` (27) and ``psi(k+1) = psi(k) + Ts psi'(k)`` (28), then the
    projections that the continuous law keeps by its vector field and a
    step can overshoot: the projected weights into their box, psi onto
    psi >= 0.
    """
    for i in range(xc.shape[0]):
        xc_next[i] = xc[i] + Ts * dxc[i]
    n = S.n
    nw = S.theta0.shape[0]
    for wi in S.projected:
        v = xc_next[n + wi]
        xc_next[n + wi] = min(max(v, S.proj_lower[wi]), S.proj_upper[wi])
    for i in range(n + nw, xc.shape[0]):
        if xc_next[i] < 0.0:
            xc_next[i] = 0.0
