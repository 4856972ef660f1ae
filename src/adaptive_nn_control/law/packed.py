"""The law's records in three buffers, for cheap calls from Python.

Calling a compiled function from Python costs about 60 ns per array
argument (numba checks and unboxes each one); the records of the law hold
some fifty arrays, so a python-control callback would spend more time
handing them over than the law spends computing. :func:`pack` lays every
field of one or more records into an int64 buffer, a float64 buffer and a
header (one row per field: offset, dimensions, shape); inside compiled code
:func:`unpack_law` and :func:`unpack_tunables` rebuild the records as views
of the buffers, at no cost. The header's order is the records' field order
(``typing.NamedTuple._fields``), so the two sides cannot drift apart: a
test packs and unpacks every record and compares.
"""

import numpy as np
from numba import njit

from .._numba import borrowed
from .kernel import FeatureMap, LawSpec, Tunables, law, sampled_update, work

__all__ = ["pack", "unpack_law", "unpack_tunables", "step", "sampled_step"]

_INT, _FLOAT = 0, 1


def pack(*records):
    """``(ints, floats, header)`` holding every field of ``records``, in order.

    ``header[i] = (buffer, offset, ndim, rows, cols)``: buffer 0 is the int64
    buffer (integer and boolean fields), 1 the float64 buffer.
    """
    ints, floats, header = [], [], []
    for rec in records:
        for name in rec._fields:
            value = getattr(rec, name)
            arr = np.asarray(value)
            kind = _INT if arr.dtype.kind in "biu" else _FLOAT
            buf = ints if kind == _INT else floats
            shape = arr.shape + (1,) * (2 - arr.ndim)
            header.append((kind, len(buf), arr.ndim, shape[0], shape[1]))
            buf.extend(arr.ravel().tolist())
    return (np.array(ints, dtype=np.int64), np.array(floats, dtype=np.float64),
            np.array(header, dtype=np.int64).reshape(-1, 5))


# -- views of the buffers (compiled) ---------------------------------------------------

@njit(cache=True)
def _ivec(I, H, i):
    return I[H[i, 1]:H[i, 1] + H[i, 3]]


@njit(cache=True)
def _fvec(X, H, i):
    return X[H[i, 1]:H[i, 1] + H[i, 3]]


@njit(cache=True)
def _fmat(X, H, i):
    return X[H[i, 1]:H[i, 1] + H[i, 3] * H[i, 4]].reshape((H[i, 3], H[i, 4]))


@njit(cache=True)
def _int(I, H, i):
    return I[H[i, 1]]


@njit(cache=True)
def _float(X, H, i):
    return X[H[i, 1]]


@njit(cache=True)
def unpack_law(I, X, H):
    """The :class:`FeatureMap` and :class:`LawSpec` packed by ``pack(feature_map, spec)``."""
    F = FeatureMap(
        _ivec(I, H, 0), _ivec(I, H, 1), _ivec(I, H, 2), _ivec(I, H, 3), _ivec(I, H, 4),
        _ivec(I, H, 5), _ivec(I, H, 6), _ivec(I, H, 7), _ivec(I, H, 8), _fvec(X, H, 9),
        _fvec(X, H, 10), _ivec(I, H, 11), _fvec(X, H, 12), _fvec(X, H, 13), _int(I, H, 14))
    s = 15
    S = LawSpec(
        _int(I, H, s), _ivec(I, H, s + 1), _ivec(I, H, s + 2), _ivec(I, H, s + 3),
        _ivec(I, H, s + 4), _ivec(I, H, s + 5), _fvec(X, H, s + 6), _fmat(X, H, s + 7),
        _fmat(X, H, s + 8), _fvec(X, H, s + 9), _fvec(X, H, s + 10), _fvec(X, H, s + 11),
        _ivec(I, H, s + 12), _fmat(X, H, s + 13), _ivec(I, H, s + 14), _fvec(X, H, s + 15),
        _int(I, H, s + 16), _fvec(X, H, s + 17), _int(I, H, s + 18) != 0,
        _float(X, H, s + 19), _int(I, H, s + 20) != 0, _fvec(X, H, s + 21),
        _fvec(X, H, s + 22), _int(I, H, s + 23), _int(I, H, s + 24) != 0, _int(I, H, s + 25))
    return F, S


@njit(cache=True)
def unpack_tunables(I, X, H):
    """The :class:`Tunables` packed by ``pack(tunables)``."""
    return Tunables(_fvec(X, H, 0), _fvec(X, H, 1), _float(X, H, 2), _float(X, H, 3),
                    _float(X, H, 4), _fmat(X, H, 5), _fmat(X, H, 6), _fvec(X, H, 7),
                    _fvec(X, H, 8), _fvec(X, H, 9))


@njit(cache=True, error_model="numpy")
def step(LI, LX, LH, PI, PX, PH, xc, x, r, f_nominal, G_nominal, xi_external, n_outputs):
    """The law at one instant from packed records: ``(dxc, y)``.

    ``r`` = ``(x_d, xdot_d)``, then ``adapt`` if the law reads it; for a
    mechanical plant (order 2, ``x = (q, qdot)``) ``r = (q_d, qdot_d,
    qddot_d)``, so that the desired state is ``r[:2n]`` and its derivative
    ``r[n:3n]``. This is what the python-control blocks call.
    """
    LI, LX, LH, PI, PX, PH = (borrowed(LI), borrowed(LX), borrowed(LH), borrowed(PI),
                              borrowed(PX), borrowed(PH))
    F, S = unpack_law(LI, LX, LH)
    P = unpack_tunables(PI, PX, PH)
    n, nx = S.n, x.shape[0]                          # nx = order * n plant states
    dxc = np.empty(xc.shape[0])
    y = np.empty(n_outputs)
    adapt = r[n + nx] if S.adapt_input else 1.0
    law(F, S, P, xc, x, r[:nx], r[n:n + nx], adapt, f_nominal, G_nominal, xi_external,
        work(F, S), dxc, y, xi_external[:0])
    return dxc, y


@njit(cache=True, error_model="numpy")
def sampled_step(LI, LX, LH, PI, PX, PH, xc, x, r, f_nominal, G_nominal, xi_external,
                 n_outputs, Ts):
    """One sample of the sampled-data law from packed records: ``(xc(k+1), y(k))``.

    :func:`step`, then :func:`~adaptive_nn_control.law.kernel.sampled_update`
    over the period ``Ts``.
    """
    dxc, y = step(LI, LX, LH, PI, PX, PH, xc, x, r, f_nominal, G_nominal, xi_external,
                  n_outputs)
    S = unpack_law(borrowed(LI), borrowed(LX), borrowed(LH))[1]
    xc_next = np.empty(xc.shape[0])
    sampled_update(S, Ts, xc, dxc, xc_next)
    return xc_next, y
