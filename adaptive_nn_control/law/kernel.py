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
  per-weight rates (from ``params``, so they can change from run to run).

The controller state is ``xc = [eta (n), theta (all weights), psi (n (n+1))]``,
``psi[j, m]`` in row-major order. Symbols: ``e = x - x_d``, ``s`` the
sliding variable, ``q = (1, u_1, ..., u_n)`` the channels, ``t_jm =
tanh(s_j q_m / eps)``.
"""

from math import exp, tanh
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["FeatureMap", "LawSpec", "Tunables", "GAUSSIAN", "NORMALIZED_GAUSSIAN", "HAT",
           "EXACT", "SMOOTH", "OFF", "features", "law", "n_outputs"]

# kinds of basis factor
GAUSSIAN, NORMALIZED_GAUSSIAN, HAT = 0, 1, 2
# kinds of sliding term
EXACT, SMOOTH, OFF = 0, 1, 2


class FeatureMap(NamedTuple):
    """The features ``xi(x)`` of every network group, as tables.

    A *group* is the networks that share one basis on the same inputs; its
    features are computed once. A group is the product of one or more
    *factors* (a tensor-product basis has several; any other basis one),
    and a factor is a Gaussian, normalized-Gaussian or hat basis. A group
    whose basis the kernel does not know is *external*: its features come
    from Python in ``xi_external``.
    """

    group_start: np.ndarray        # (G,) first feature of the group in xi
    group_size: np.ndarray         # (G,) its number of features
    group_factors: np.ndarray      # (G + 1,) factors of g: group_factors[g] .. [g + 1] - 1
    group_external: np.ndarray     # (G,) -1, or the group's offset in xi_external
    factor_kind: np.ndarray        # (F,) GAUSSIAN, NORMALIZED_GAUSSIAN or HAT
    factor_size: np.ndarray        # (F,) features of the factor, its bias included
    factor_bias: np.ndarray        # (F,) 1 if the last feature is the constant 1 (MRA)
    factor_inputs: np.ndarray      # (F + 1,) inputs of f: input_state[factor_inputs[f] ..]
    input_state: np.ndarray        # plant state read by each factor input
    input_lower: np.ndarray        # domain of each factor input (hat: clamp)
    input_upper: np.ndarray
    factor_params: np.ndarray      # (F,) first entry of f in centre / inv_width
    centre: np.ndarray             # Gaussian: c_id, function i, input d; hat: knots
    inv_width: np.ndarray          # Gaussian: 1 / w_id; hat: 1 / h
    n_features: int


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


class Tunables(NamedTuple):
    """The tunables of one run, from ``params``."""

    c: np.ndarray                  # (n,) integral gains C (15)
    k: np.ndarray                  # (n,) gain K on s in (19)-(20); the paper: 1
    eps: float                     # boundary layer of tanh (23)
    sigma: float                   # leakage (27)-(28)
    delta: float                   # smooth variant's width
    gamma_psi: np.ndarray          # (n, n + 1) rates of psi (28)
    psi0: np.ndarray               # (n, n + 1) leakage targets of psi
    rate: np.ndarray               # per weight: Gamma of its network (27)


def n_outputs(n, diagnostics, limited):
    """The block's number of outputs: u*, then s, u_ce, u_s, domain_excess, G_clipped, aw_hold."""
    return n + (3 * n + 2 + int(limited) if diagnostics else 0)


# -- the features xi(x) ---------------------------------------------------------

@njit(cache=True)
def _factor(F, f, x, phi):
    """Features of factor ``f`` at plant state ``x``, into ``phi``."""
    size = F.factor_size[f]
    m = size - F.factor_bias[f]                     # functions besides the bias
    i0, i1 = F.factor_inputs[f], F.factor_inputs[f + 1]
    d = i1 - i0
    par = F.factor_params[f]
    kind = F.factor_kind[f]
    if kind == HAT:
        # xi_i(z) = max(0, 1 - |z - c_i| / h), z clamped into the domain
        z = min(max(x[F.input_state[i0]], F.input_lower[i0]), F.input_upper[i0])
        for i in range(m):
            phi[i] = max(0.0, 1.0 - abs(z - F.centre[par + i]) * F.inv_width[par + i])
        return
    # Gaussian: xi_i(z) = exp(-1/2 sum_d ((z_d - c_id) / w_id)^2)
    top = -np.inf
    for i in range(m):
        a = 0.0
        for k in range(d):
            r = (x[F.input_state[i0 + k]] - F.centre[par + i * d + k]) * F.inv_width[par + i * d + k]
            a += r * r
        phi[i] = -0.5 * a                            # the exponent, for now
        top = max(top, phi[i])
    if kind == NORMALIZED_GAUSSIAN:
        # xi_i = phi_i / sum_l phi_l, relative to the largest (never 0 / 0)
        total = 0.0
        for i in range(m):
            phi[i] = exp(phi[i] - top)
            total += phi[i]
        for i in range(m):
            phi[i] /= total
    else:
        for i in range(m):
            phi[i] = exp(phi[i])
    if F.factor_bias[f]:
        phi[m] = 1.0


@njit(cache=True)
def features(F, x, xi_external):
    """``xi(x)`` of every group, group after group (7)."""
    xi = np.empty(F.n_features)
    phi = np.empty(F.factor_size.max() if F.factor_size.size else 0)
    for g in range(F.group_start.shape[0]):
        start = F.group_start[g]
        if F.group_external[g] >= 0:                 # computed in Python
            for i in range(F.group_size[g]):
                xi[start + i] = xi_external[F.group_external[g] + i]
            continue
        # the tensor product of the factors: xi <- xi (x) phi_f, in place
        size = 1
        xi[start] = 1.0
        for f in range(F.group_factors[g], F.group_factors[g + 1]):
            _factor(F, f, x, phi)
            m = F.factor_size[f]
            for i in range(size - 1, -1, -1):
                a = xi[start + i]
                for j in range(m - 1, -1, -1):
                    xi[start + i * m + j] = a * phi[j]
            size *= m
    return xi


# -- the law --------------------------------------------------------------------

@njit(cache=True)
def _solve(A, b):
    """``A^-1 b`` by Gaussian elimination with partial pivoting (A is small)."""
    n = b.shape[0]
    M = A.copy()
    v = b.copy()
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
    u = np.empty(n)
    for r in range(n - 1, -1, -1):
        acc = v[r]
        for c in range(r + 1, n):
            acc -= M[r, c] * u[c]
        u[r] = acc / M[r, r]
    return u


@njit(cache=True)
def law(F, S, P, xc, x, xd, xd_dot, f_nominal, G_nominal, xi_external, dxc, y, trace):
    """One instant of the law: the controller state's derivative ``dxc`` and the outputs ``y``.

    ``f_nominal``, ``G_nominal``: the nominal model f0(x), G0(x) (zeros
    without one); ``xi_external``: the features of the groups the kernel
    does not compute. ``y`` has :func:`n_outputs` entries. ``trace``, if
    not empty (length ``2 n (n + 1)``), receives ``f_hat``, ``G_hat`` before
    clipping, ``G_hat`` clipped and ``e`` (for tests and diagnostics).
    """
    n = S.n
    nw = S.theta0.shape[0]
    eta = xc[:n]
    theta = xc[n:n + nw]
    psi = xc[n + nw:]                                # psi[j, m] at j (n + 1) + m

    # (7): every network's output theta^T xi, summed into f_hat and G_hat
    xi = features(F, x, xi_external)
    f_hat = f_nominal.copy()
    G_raw = G_nominal.copy()
    for i in range(S.net_row.shape[0]):
        out = 0.0
        for w in range(S.net_size[i]):
            out += theta[S.net_weights[i] + w] * xi[S.net_features[i] + w]
        if S.net_channel[i] == 0:
            f_hat[S.net_row[i]] += out
        else:
            G_raw[S.net_row[i], S.net_channel[i] - 1] += out

    # bounded estimate: every g_hat_jk clipped into its known interval
    G_hat = np.empty((n, n))
    clipped = 0
    for j in range(n):
        for k in range(n):
            G_hat[j, k] = min(max(G_raw[j, k], S.G_lower[j, k]), S.G_upper[j, k])
            clipped += G_hat[j, k] != G_raw[j, k]

    # (13)-(15): e = x - x_d, s = e + C eta
    e = x - xd
    s = e + P.c * eta
    # (19)-(20), general n: G_hat u = -K s - f_hat + xdot_d - C e
    u = _solve(G_hat, xd_dot - f_hat - P.c * e - P.k * s)
    q = np.empty(n + 1)                              # q = (1, u)
    q[0] = 1.0
    q[1:] = u

    # (28), and w_j = sum_m psi_jm |t_jm| |q_m| for the sliding term (psi >= 0
    # in exact arithmetic; the guard drops solver round-off below 0)
    dpsi = np.empty(n * (n + 1))
    w = np.zeros(n)
    for j in range(n):
        for m in range(n + 1):
            i = j * (n + 1) + m
            sq = s[j] * q[m]
            t = tanh(sq / P.eps)
            dpsi[i] = P.gamma_psi[j, m] * (sq * t - P.sigma * (psi[i] - P.psi0[j, m]))  # (28)
            if psi[i] > 0.0:
                w[j] += psi[i] * abs(t) * abs(q[m])

    # (33)-(34), general n: u_s[p(k)] = -sw_k sgn(g_k,p(k)) (M^-1 w)_k
    u_s = np.zeros(n)
    if S.sliding != OFF:
        for k in range(n):
            if S.sliding == EXACT:
                sw = (s[k] > 0.0) - (s[k] < 0.0)     # sgn(s_k), the paper's
            else:
                sw = tanh(s[k] / P.delta)            # the smooth variant
            a = 0.0
            for j in range(n):
                a += S.Minv[k, j] * w[j]
            u_s[S.pairing[k]] = -sw * S.diag_sign[k] * a
    ustar = u + u_s                                  # (5)-(6)

    # actuator limits: u* clipped; 'freeze' holds the updates while saturated,
    # faded in over aw_layer beyond the limit so the field stays Lipschitz
    hold = 1.0
    u_out = ustar.copy()
    if S.u_max.shape[0]:
        ratio = 0.0
        for k in range(n):
            ratio = max(ratio, abs(ustar[k]) / S.u_max[k])
            u_out[k] = min(max(ustar[k], -S.u_max[k]), S.u_max[k])
        if S.freeze:
            hold = min(1.0, max(0.0, (1.0 + S.aw_layer - ratio) / S.aw_layer))

    # eta' = e
    for j in range(n):
        dxc[j] = hold * e[j]
    # (27): theta' = Gamma (xi s_j q_m - sigma (theta - theta_0)), projected
    for i in range(S.net_row.shape[0]):
        sq = s[S.net_row[i]] * q[S.net_channel[i]]
        for v in range(S.net_size[i]):
            wi = S.net_weights[i] + v
            d = P.rate[wi] * (xi[S.net_features[i] + v] * sq - P.sigma * (theta[wi] - S.theta0[wi]))
            if S.proj_inv_layer[wi] > 0.0:
                # smooth box projection (Lavretsky-Wise): the outward part of the
                # update fades from 1 to 0 across a layer inside the box
                room = S.proj_upper[wi] - theta[wi] if d > 0.0 else theta[wi] - S.proj_lower[wi]
                d *= min(1.0, max(0.0, room * S.proj_inv_layer[wi]))
            dxc[n + wi] = hold * d
    for i in range(n * (n + 1)):
        dxc[n + nw + i] = hold * dpsi[i]

    # outputs: u*, then the diagnostics
    y[:n] = u_out
    if S.diagnostics:
        y[n:2 * n] = s
        y[2 * n:3 * n] = u
        y[3 * n:4 * n] = u_s
        excess = 0.0                                 # how far x is outside the domain
        for j in range(n):
            excess = max(excess, S.domain_lower[j] - x[j], x[j] - S.domain_upper[j])
        y[4 * n] = excess
        y[4 * n + 1] = clipped
        if S.u_max.shape[0]:
            y[4 * n + 2] = 1.0 - hold if S.freeze else 0.0
    if trace.shape[0]:
        trace[:n] = f_hat
        trace[n:n + n * n] = G_raw.ravel()
        trace[n + n * n:n + 2 * n * n] = G_hat.ravel()
        trace[n + 2 * n * n:] = e
