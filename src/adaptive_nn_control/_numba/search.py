"""Searching a sorted array in compiled code."""

from .decorators import internal

__all__ = ["bisect_left"]


@internal
def bisect_left(a, x):
    """The first index i with ``a[i] >= x`` (``len(a)`` if none; 0 for a NaN ``x``): Python's
    ``bisect.bisect_left`` and numpy's ``searchsorted(a, x, side="left")``, written out."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo
