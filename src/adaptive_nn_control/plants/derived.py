"""The compiled right-hand side of a plant derived from another by the package's variants.

:func:`~adaptive_nn_control.plants.variants.with_effectiveness_loss` and
:func:`~adaptive_nn_control.plants.variants.scaled_model` make a plant from
another one's ``f`` and ``G``. Its compiled form calls the other's compiled
callback, by its address, with one callback for every such plant
(:func:`derived_rhs`, compiled once and cached on disk):

- a loss of effectiveness, ``G(t, x) = eta(t) G(x)``: the other's
  right-hand side at the input ``eta(t) u`` (the plant is affine in u);
- a scaled model, ``f = f_s * f_o(x)`` (or ``A x``), ``G = G_s * G_o(x)``
  (elementwise): ``f_o`` is the other's derivative at ``u = 0``, column j
  of ``G_o`` its derivative at ``u = e_j`` less ``f_o``.

Its constants ``p``: a header of integers stored bit for bit among the
floats (the mode, the other's callback address, the sizes), the other's
constants, the variant's data, scratch.
"""

import numpy as np
from numba import carray, cfunc

from .._numba.calls import as_ints, call_plant
from .compiled import PLANT_SIGNATURE, CompiledPlant

__all__ = ["LOSS", "SCALED", "derived_rhs", "derived"]

LOSS, SCALED = 0, 1
# the header: mode, base address, nx (states), m (inputs), base p length, len p
_H = 6


def derived_rhs(t, xp, up, pp, dxp):
    """dx of the derived plant (see the module's docstring)."""
    h = carray(as_ints(pp), _H)
    mode, addr, nx, m, nb, n_p = h[0], h[1], h[2], h[3], h[4], h[5]
    p = carray(pp, n_p)
    x, u, dx = carray(xp, nx), carray(up, m), carray(dxp, nx)
    base = p[_H:_H + nb]
    d0 = _H + nb                                 # the variant's data
    if mode == LOSS:                             # data: t_loss, factor; scratch: u (m)
        eta = p[d0 + 1] if t >= p[d0] else 1.0
        v = p[d0 + 2:d0 + 2 + m]
        for j in range(m):
            v[j] = eta * u[j]
        call_plant(addr, t, x, v, base, dx)
        return
    # SCALED (first order, nx = m = n): data: has_A, f_s (n), A (n n), G_s (n n);
    # scratch: u (n), d (n), f (n)
    n = nx
    fs, A, Gs = p[d0 + 1:d0 + 1 + n], p[d0 + 1 + n:d0 + 1 + n + n * n], \
        p[d0 + 1 + n + n * n:d0 + 1 + n + 2 * n * n]
    s0 = d0 + 1 + n + 2 * n * n
    v, d, f = p[s0:s0 + n], p[s0 + n:s0 + 2 * n], p[s0 + 2 * n:s0 + 3 * n]
    for j in range(n):
        v[j] = 0.0
    call_plant(addr, t, x, v, base, f)           # f_o(x)
    for i in range(n):
        if p[d0] != 0.0:                         # f = A x
            acc = 0.0
            for j in range(n):
                acc += A[i * n + j] * x[j]
            dx[i] = acc
        else:                                    # f = f_s f_o(x)
            dx[i] = fs[i] * f[i]
    for j in range(n):                           # + sum_j (G_s G_o(x))_ij u_j
        v[j] = 1.0
        call_plant(addr, t, x, v, base, d)
        v[j] = 0.0
        for i in range(n):
            dx[i] += Gs[i * n + j] * (d[i] - f[i]) * u[j]


_CALLBACK = []


def _callback():
    if not _CALLBACK:
        _CALLBACK.append(cfunc(PLANT_SIGNATURE, cache=True, error_model="numpy")(derived_rhs))
    return _CALLBACK[0]


class DerivedPlant(CompiledPlant):
    """A :class:`CompiledPlant` made from another's: a wrong shape of the other's functions
    is recorded in the other's constants, inside this one's."""

    def __init__(self, base, params, source):
        super().__init__(_callback(), params, base.n, source)
        self.base = base

    def shape_fault(self, p, block):
        return self.base.shape_fault(p[_H:_H + self.base.params.size], block)


def derived(base, mode, data, m):
    """The :class:`DerivedPlant` of ``mode`` (LOSS: ``data = (t_loss, factor)``; SCALED:
    ``data = (f_s, A or None, G_s)``) from the other plant's compiled form ``base``."""
    nx = base.n
    if mode == LOSS:
        t_loss, factor = data
        body = np.array([t_loss, factor] + [0.0] * m)
        source = f"{base.source}, with its effectiveness {factor:g} from t = {t_loss:g} s"
    else:
        fs, A, Gs = data
        n = nx
        body = np.concatenate([[0.0 if A is None else 1.0],
                               np.broadcast_to(np.asarray(fs, dtype=float), (n,)),
                               np.zeros(n * n) if A is None else np.asarray(A, float).ravel(),
                               np.broadcast_to(np.asarray(Gs, dtype=float), (n, n)).ravel(),
                               np.zeros(3 * n)])
        source = f"{base.source}, scaled"
    n_p = _H + base.params.size + body.size
    header = np.array([mode, base.callback.address, nx, m, base.params.size, n_p],
                      dtype=np.int64).view(np.float64)
    return DerivedPlant(base, np.concatenate([header, base.params, body]), source)
