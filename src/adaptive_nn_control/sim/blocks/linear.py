"""Linear blocks: ``ct.StateSpace`` (and so ``ct.ss``, ``ct.tf`` in a loop, static gains,
``ct.summing_junction``): ``xdot = A x + B u`` (or ``x[k+1]``), ``y = C x + D u``.

Constants: ``c = [A, B, C, D]`` row by row, ``k = [n, m, p]``.
"""

import control as ct
import numpy as np
from numba import carray

from .base import CompiledBlock, address

__all__ = ["linear_block"]


def _output(t, xp, up, cp, kp, yp):
    """y = C x + D u."""
    ks = carray(kp, 3)
    n, m, p = ks[0], ks[1], ks[2]
    x, u, y = carray(xp, n), carray(up, m), carray(yp, p)
    c = carray(cp, n * n + n * m + p * n + p * m)
    C0 = n * n + n * m
    D0 = C0 + p * n
    for i in range(p):
        acc = 0.0
        for j in range(n):
            acc += c[C0 + i * n + j] * x[j]
        for j in range(m):
            acc += c[D0 + i * m + j] * u[j]
        y[i] = acc


def _update(t, xp, up, cp, kp, dxp):
    """xdot (or x[k+1]) = A x + B u."""
    ks = carray(kp, 3)
    n, m = ks[0], ks[1]
    x, u, dx = carray(xp, n), carray(up, m), carray(dxp, n)
    c = carray(cp, n * n + n * m)
    B0 = n * n
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += c[i * n + j] * x[j]
        for j in range(m):
            acc += c[B0 + i * m + j] * u[j]
        dx[i] = acc


def linear_block(sys, params):
    """The compiled form of a ``ct.StateSpace``, or None for another kind of block."""
    if not isinstance(sys, ct.StateSpace):
        return None
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n, m, p = sys.nstates, sys.ninputs, sys.noutputs
    out_addr, out_fn = address(_output) if p else (0, None)
    upd_addr, upd_fn = address(_update) if n else (0, None)
    kind = "discrete" if sys.isdtime(strict=True) else "continuous"
    return CompiledBlock(
        sys.name, n, m, p, feedthrough=bool(np.any(D != 0)),
        c=np.concatenate([A.ravel(), B.ravel(), C.ravel(), D.ravel()]), k=(n, m, p),
        output=out_addr, update=upd_addr, discrete=kind == "discrete",
        keep=(out_fn, upd_fn), source=f"linear ({kind}, {n} states)")
