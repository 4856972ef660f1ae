r"""The features xi(x) of every network, compiled: the bases of (7) as tables.

:class:`FeatureMap` holds every shipped basis (Gaussian, normalized
Gaussian, hat, and tensor products of them) as flat tables; :func:`features`
evaluates all of them at one plant state, group after group. A user's own
basis arrives precomputed, as ``xi_external``. The law
(:mod:`adaptive_nn_control.law.kernel`) reads the result.
"""

from math import exp
from typing import NamedTuple

import numpy as np
from numba import njit

from .._numba import internal

__all__ = ["FeatureMap", "GAUSSIAN", "NORMALIZED_GAUSSIAN", "HAT", "features", "features_into"]

# kinds of basis factor
GAUSSIAN, NORMALIZED_GAUSSIAN, HAT = 0, 1, 2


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



# -- the features xi(x) ---------------------------------------------------------

# The factor functions take the few arrays they read, not the whole FeatureMap:
# a record of many arrays costs a reference count per array at every call.

@internal
def _exponents(x, state, centre, inv_width, i0, d, par, m, phi):
    """-1/2 sum_d ((z_d - c_id) / w_id)^2 of the m Gaussians of a factor, into phi."""
    for i in range(m):
        a = 0.0
        for k in range(d):
            r = (x[state[i0 + k]] - centre[par + i * d + k]) * inv_width[par + i * d + k]
            a += r * r
        phi[i] = -0.5 * a


@internal
def _gaussian(x, state, centre, inv_width, i0, d, par, m, phi):
    """xi_i(z) = exp(-1/2 sum_d ((z_d - c_id) / w_id)^2)."""
    if d == 1:                                       # one input, the common case
        z = x[state[i0]]
        for i in range(m):
            r = (z - centre[par + i]) * inv_width[par + i]
            phi[i] = exp(-0.5 * (r * r))
        return
    for i in range(m):
        a = 0.0
        for k in range(d):
            r = (x[state[i0 + k]] - centre[par + i * d + k]) * inv_width[par + i * d + k]
            a += r * r
        phi[i] = exp(-0.5 * a)


@internal
def _normalize(phi, m):
    """xi_i = phi_i / sum_l phi_l from the exponents, relative to the largest (never 0 / 0)."""
    top = phi[0]
    for i in range(1, m):
        top = max(top, phi[i])
    total = 0.0
    for i in range(m):
        phi[i] = exp(phi[i] - top)
        total += phi[i]
    for i in range(m):
        phi[i] /= total


@internal
def _hat(z, lower, upper, knots, inv_h, par, m, phi):
    """xi_i(z) = max(0, 1 - |z - c_i| / h), z clamped into the domain."""
    z = min(max(z, lower), upper)
    for i in range(m):
        phi[i] = max(0.0, 1.0 - abs(z - knots[par + i]) * inv_h[par + i])


@internal
def _factor(F, f, x, phi):
    """Features of factor ``f`` at plant state ``x``, into ``phi``."""
    m = F.factor_size[f] - F.factor_bias[f]         # functions besides the bias
    i0 = F.factor_inputs[f]
    d = F.factor_inputs[f + 1] - i0
    par = F.factor_params[f]
    kind = F.factor_kind[f]
    if kind == GAUSSIAN:
        _gaussian(x, F.input_state, F.centre, F.inv_width, i0, d, par, m, phi)
    elif kind == NORMALIZED_GAUSSIAN:
        _exponents(x, F.input_state, F.centre, F.inv_width, i0, d, par, m, phi)
        _normalize(phi, m)
    else:
        _hat(x[F.input_state[i0]], F.input_lower[i0], F.input_upper[i0], F.centre,
             F.inv_width, par, m, phi)
    if F.factor_bias[f]:
        phi[m] = 1.0


@njit(cache=True, error_model="numpy")
def features(F, x, xi_external):
    """``xi(x)`` of every group, group after group (7)."""
    xi = np.empty(F.n_features)
    features_into(F, x, xi_external, xi, np.empty(F.factor_size.max() if F.factor_size.size else 0))
    return xi


@internal
def features_into(F, x, xi_external, xi, phi):
    """:func:`features` into ``xi`` (``phi``: scratch for one factor)."""
    for g in range(F.group_start.shape[0]):
        start = F.group_start[g]
        if F.group_external[g] >= 0:                 # computed in Python
            for i in range(F.group_size[g]):
                xi[start + i] = xi_external[F.group_external[g] + i]
            continue
        f0, f1 = F.group_factors[g], F.group_factors[g + 1]
        if f1 - f0 == 1:                             # one factor: its features
            _factor(F, f0, x, xi[start:start + F.group_size[g]])
            continue
        # the tensor product of the factors: xi <- xi (x) phi_f, in place
        size = 1
        xi[start] = 1.0
        for f in range(f0, f1):
            _factor(F, f, x, phi)
            m = F.factor_size[f]
            for i in range(size - 1, -1, -1):
                a = xi[start + i]
                for j in range(m - 1, -1, -1):
                    xi[start + i * m + j] = a * phi[j]
            size *= m
