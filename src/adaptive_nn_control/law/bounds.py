"""Bounds on G over a box of states, and how much model error the M-matrix condition tolerates.

The controller needs elementwise bounds on G that hold over the domain and
pass the M-matrix condition (46) under some pairing
(:func:`~adaptive_nn_control.law.gains.find_pairing`). When G is the plant
seen through a known input transform, ``G' = G(x) T(x)`` (a robot arm
driven through a nominal inertia model, ``G' = M^-1 M_hat``), the bounds
depend on how wrong the transform's parameters may be. This module
computes them on a grid of the box, for a set of parameter errors, reports
the comparison matrix's Jacobi spectral radius rho (the condition holds
when rho < 1; ``1 - rho`` is the margin), and finds the largest error along
a direction that the condition tolerates.

A grid gives each entry's range at its points only; between them the
entry may reach a little further, which the relative ``margin`` (applied
as :func:`~adaptive_nn_control.plants.margins.widen_bounds` does) is there to
cover. ``tests/test_mechanical.py`` checks the bounds against a dense
random sample.
"""

import itertools
from typing import NamedTuple

import numpy as np

from .._checks import real_array, real_scalar, real_values
from ..plants.margins import widen_bounds
from .gains import MAX_AUTO_PAIRING_N, _comparison_matrix, _m_matrix_margin, check_bounds

__all__ = ["BoundsReport", "bounds_report", "largest_tolerated_error", "MAX_GRID_POINTS"]

#: The largest grid :func:`bounds_report` evaluates (points over all dimensions).
MAX_GRID_POINTS = 1_000_000


class BoundsReport(NamedTuple):
    """What :func:`bounds_report` found: the bounds and the M-matrix condition on them."""

    G_lower: np.ndarray            # (n, n), widened by the margin
    G_upper: np.ndarray
    pairing: tuple                 # the best pairing, None if every one has a 0 in a paired interval
    rho: float                     # its Jacobi spectral radius (inf without a pairing)
    holds: bool                    # rho < 1: the controller accepts these bounds

    @property
    def margin(self):
        """``1 - rho``: how far the bounds are from failing the condition (< 0: failed)."""
        return 1.0 - self.rho


def best_pairing(lower, upper):
    """``(pairing, rho)`` of the pairing with the smallest Jacobi radius, ``(None, inf)`` if none.

    Unlike :func:`~adaptive_nn_control.law.gains.find_pairing` it does not
    raise when the condition fails: it says by how much.
    """
    L, U = check_bounds(lower, upper)
    best = (None, np.inf)
    for p in itertools.permutations(range(L.shape[0])):
        M = _comparison_matrix(L, U, p)
        if M is not None:
            rho = _m_matrix_margin(M)
            if rho < best[1]:
                best = (tuple(int(i) for i in p), float(rho))
    return best


def _grid(lower, upper, points):
    lo = real_array(lower, "lower", "the box's lower corner (numbers)")
    hi = real_array(upper, "upper", "the box's upper corner (numbers)")
    if lo.ndim != 1 or lo.shape != hi.shape or lo.size == 0:
        raise ValueError(f"lower, upper: expected two 1-D arrays of one length; received shapes "
                         f"{lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise ValueError(f"lower, upper: expected finite corners with lower <= upper; received "
                         f"{lo.tolist()} and {hi.tolist()}")
    pts = np.broadcast_to(np.asarray(points), lo.shape) if np.ndim(points) == 0 else \
        np.asarray(points)
    if (pts.shape != lo.shape or pts.dtype.kind not in "iu" or np.any(pts < 2)):
        raise ValueError(f"points: expected an integer >= 2, or one per dimension; received "
                         f"{np.asarray(points).tolist()}")
    total = 1                              # Python ints: no overflow, nothing allocated yet
    for a, b, k in zip(lo, hi, pts):
        total *= 1 if a == b else int(k)
    if total > MAX_GRID_POINTS:
        raise ValueError(f"points: the grid would have {total} points, over the limit of "
                         f"{MAX_GRID_POINTS}; give fewer points, or lower == upper on the "
                         "dimensions G does not depend on")
    axes = [np.array([a]) if a == b else np.linspace(a, b, int(k))
            for a, b, k in zip(lo, hi, pts)]
    return itertools.product(*axes)


def bounds_report(G, lower, upper, errors=None, *, points=11, margin=0.05):
    """Elementwise bounds of ``G(x)`` (or ``G(x, error)``) over a box, and the condition on them.

    Parameters
    ----------
    G : callable
        ``G(x) -> (n, n)``, or ``G(x, error)`` when ``errors`` is given.
    lower, upper : array_like (m,)
        The box of states. A dimension with ``lower == upper`` is held
        there (one point), so a G of few states is cheap on a large state.
    errors : iterable, optional
        Parameter errors; the bounds hold for every one of them.
    points : int or array_like of int
        Grid points per dimension (ends included), >= 2.
    margin : float
        Relative widening of each entry's range, ``0 <= margin < 1``.

    Returns
    -------
    BoundsReport
        ``G_lower``, ``G_upper``, the best ``pairing``, its ``rho`` and
        whether the condition ``holds`` (rho < 1).

    Examples
    --------
    >>> import numpy as np
    >>> rep = bounds_report(lambda x: np.array([[1.0 + 0.2 * np.cos(x[0]), 0.3],
    ...                                          [0.1, 0.8]]), [-1.0], [1.0], margin=0.0)
    >>> rep.pairing, round(rep.rho, 4), rep.holds
    ((0, 1), 0.184, True)
    """
    if not callable(G):
        raise TypeError(f"G: expected a callable G(x) or G(x, error); received "
                        f"{type(G).__name__}")
    margin = real_scalar(margin, "margin", finite=True)
    if not 0.0 <= margin < 1.0:
        raise ValueError(f"margin: expected 0 <= margin < 1; received {margin!r}")
    if errors is None:
        cases = [None]
    elif isinstance(errors, (str, bytes)) or np.ndim(errors) == 0:
        raise TypeError(f"errors: expected a list of parameter errors (each one passed to "
                        f"G(x, error)); received {errors!r}")
    else:
        cases = list(errors)
    if not cases:
        raise ValueError("errors: expected at least one parameter error; received none")
    values = []
    for x in _grid(lower, upper, points):
        x = np.array(x)
        for err in cases:
            at = f" at x = {x.tolist()}" + ("" if err is None else f", error = {err!r}")
            g = real_values(G(x) if err is None else G(x, err), "G", at)
            if (g.ndim != 2 or g.shape[0] != g.shape[1] or g.size == 0
                    or not np.all(np.isfinite(g))):
                raise ValueError(f"G: expected a finite square matrix; received "
                                 f"{g.tolist()}{at}")
            if values and g.shape != values[0].shape:
                raise ValueError(f"G: expected the same shape {values[0].shape} at every "
                                 f"point; received shape {g.shape}{at}")
            if g.shape[0] > MAX_AUTO_PAIRING_N:
                raise ValueError(f"G: the pairing search tries all n! pairings only for n <= "
                                 f"{MAX_AUTO_PAIRING_N}; received a {g.shape[0]} x "
                                 f"{g.shape[1]} matrix{at}")
            values.append(g)
    values = np.array(values)
    L, U = widen_bounds(values.min(axis=0), values.max(axis=0), margin)
    pairing, rho = best_pairing(L, U)
    return BoundsReport(L, U, pairing, rho, bool(rho < 1.0 - 1e-12))


def largest_tolerated_error(G, direction, lower, upper, *, points=11, margin=0.05,
                            scale_max=1.0, steps=16, tol=1e-3):
    """The largest scale s in [0, scale_max] up to which the bounds for ``s * direction`` hold.

    :func:`bounds_report` with ``errors=[s * direction]`` on ``steps``
    equal steps of s, then bisection between the last scale that holds and
    the first that fails. The result is the first failure along the
    direction (to ``tol``): beyond it the condition may hold again under
    another pairing, which does not make those errors tolerated. Returns
    ``scale_max`` if it holds at every step.

    Raises
    ------
    ValueError
        If the condition fails already without error (s = 0).

    Examples
    --------
    >>> import numpy as np
    >>> G = lambda x, e: np.array([[1.0, e[0]], [0.5, 1.0]])
    >>> s = largest_tolerated_error(G, [1.0], [0.0], [0.0], margin=0.0, scale_max=4.0)
    >>> round(s, 2)
    2.0
    """
    d = real_array(direction, "direction", "a direction of parameter errors (numbers)")
    if d.ndim != 1 or not np.all(np.isfinite(d)) or not np.any(d):
        raise ValueError(f"direction: expected a finite nonzero 1-D array; received "
                         f"{np.asarray(direction).tolist()}")
    scale_max = real_scalar(scale_max, "scale_max", finite=True)
    tol = real_scalar(tol, "tol", finite=True)
    if scale_max <= 0 or tol <= 0:
        raise ValueError(f"scale_max, tol: expected values > 0; received {scale_max!r}, {tol!r}")
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps: expected an integer >= 1; received {steps!r}")

    def holds(s):
        return bounds_report(G, lower, upper, [s * d], points=points, margin=margin).holds

    if not holds(0.0):
        raise ValueError("G: the bounds fail the M-matrix condition already without error")
    a = 0.0
    for s in np.linspace(0.0, scale_max, int(steps) + 1)[1:]:
        if not holds(s):
            b = s
            break
        a = s
    else:
        return float(scale_max)
    while b - a > tol:
        mid = 0.5 * (a + b)
        if not a < mid < b:                # a and b adjacent floats: tol below their spacing
            break
        a, b = (mid, b) if holds(mid) else (a, mid)
    return float(a)
