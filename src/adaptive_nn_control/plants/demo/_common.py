"""What the demo plants share: read-only constants and their arguments' checks."""

import numpy as np

from ..._checks import real_array, real_scalar

__all__ = []


def _readonly(a):
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


# -- validation helpers ------------------------------------------------------

def _finite(value, name):
    return real_scalar(value, name, "a finite number")


def _coeffs(value, name, size):
    c = real_array(value, name, f"{size} finite numbers")
    if c.shape != (size,) or not np.all(np.isfinite(c)):
        raise ValueError(f"{name}: expected {size} finite numbers; received {value!r}")
    return c


def _fraction(value, name):
    v = _finite(value, name)
    if not 0.0 <= v < 1.0:
        raise ValueError(f"{name}: expected 0 <= {name} < 1; received {value!r}")
    return v


def _check_margin(margin):
    return _fraction(margin, "margin")


def _check_domain(domain, n, name="domain"):
    try:
        lo, hi = domain
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected (lower, upper) arrays of length {n}; "
                         f"received {domain!r}") from None
    lo = real_array(lo, name, f"(lower, upper) arrays of length {n}").reshape(-1)
    hi = real_array(hi, name, f"(lower, upper) arrays of length {n}").reshape(-1)
    if lo.shape != (n,) or hi.shape != (n,):
        raise ValueError(f"{name}: expected (lower, upper) arrays of length {n}; "
                         f"received shapes {lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise ValueError(f"{name}: expected finite lower < upper; received "
                         f"lower={lo.tolist()}, upper={hi.tolist()}")
    return lo, hi
