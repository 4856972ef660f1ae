"""Bounds on G widened by a safety margin, outwards from each entry's range.

Every plant that ships bounds on ``G`` (the paper's, the demo plants, the
arm) and :func:`~adaptive_nn_control.law.bounds.bounds_report` widen the
range they computed by the same rule, so that a designer's error in the
model stays inside the bounds.
"""

import numpy as np

__all__ = ["widen_bounds"]


def widen_bounds(gmin, gmax, margin):
    """Bounds that contain each entry's range ``[gmin, gmax]``, widened outwards.

    ``lower = gmin - m_lo |gmin|`` and ``upper = gmax + m_hi |gmax|``, with
    ``margin = m`` (both sides) or a pair ``(m_lo, m_hi)``: each side moves
    away from the range by its margin times its own magnitude, whatever the
    signs (so a negative entry's interval widens too, and a range that
    contains 0 keeps it inside).

    >>> L, U = widen_bounds(np.array([-2.0, 1.0]), np.array([-1.0, 3.0]), 0.5)
    >>> L.tolist(), U.tolist()
    ([-3.0, 0.5], [-0.5, 4.5])
    """
    m_lo, m_hi = (margin, margin) if np.ndim(margin) == 0 else margin
    gmin, gmax = np.asarray(gmin, dtype=float), np.asarray(gmax, dtype=float)
    return gmin - m_lo * np.abs(gmin), gmax + m_hi * np.abs(gmax)
