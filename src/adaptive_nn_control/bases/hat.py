"""Hat functions (linear B-splines) on a uniform grid."""

import numpy as np

from .base import Basis, _check_size, _integer, compiled_in_kernel

__all__ = ["HatBasis"]


@compiled_in_kernel
class HatBasis(Basis):
    r"""Linear B-splines ("hat" functions) on uniform knots, endpoints included.

    .. math:: \xi_i(z) = \max\big(0,\; 1 - |z - c_i| / h\big)

    The functions form a partition of unity on the domain; outside it the
    input is clamped to the nearest end, so the partition holds everywhere.
    A network on this basis is the piecewise-linear interpolant of its weights.

    Parameters
    ----------
    lower, upper : float
        The domain (scalar input), finite with lower < upper.
    num : int
        Number of knots (>= 2).
    max_features : int, optional
        Refuse more knots than this; default
        :data:`~adaptive_nn_control.bases.base.MAX_FEATURES` (100 000).

    Raises
    ------
    TypeError
        If ``num`` is not an integer (a bool, a float such as 3.0, a string).
    ValueError
        If the domain is not finite with lower < upper, ``num < 2``, ``num``
        exceeds ``max_features``, or the knot spacing is too small to divide
        by (knots that coincide in floating point).

    Examples
    --------
    >>> b = HatBasis(0.0, 1.0, 3)
    >>> b(0.25).tolist()
    [0.5, 0.5, 0.0]
    """

    partition_of_unity = True

    def __init__(self, lower, upper, num, *, max_features=None):
        super().__init__(lower, upper)
        if self.n_inputs != 1:
            raise ValueError(
                "HatBasis: lower, upper: expected scalars (one input); received "
                f"{self.n_inputs} inputs; use TensorProductBasis for several inputs")
        num = _integer(num, "num", 2)
        _check_size(num, "num", f"num={num} knots", max_features)
        self.knots = np.linspace(self.lower[0], self.upper[0], num)
        self.h = self.knots[1] - self.knots[0]
        with np.errstate(divide="ignore", over="ignore"):
            self._inv_h = 1.0 / self.h
        if not (np.all(np.diff(self.knots) > 0) and np.isfinite(self._inv_h)):
            raise ValueError(
                f"HatBasis: lower, upper, num: expected knots far enough apart to divide by "
                f"their spacing; received {num} knots on [{float(self.lower[0])!r}, "
                f"{float(self.upper[0])!r}], spacing {float(self.h)!r}")
        self.n_features = num

    def _evaluate(self, Z):
        z = np.clip(Z[:, 0], self.lower[0], self.upper[0])
        return np.maximum(0.0, 1.0 - np.abs(z[:, None] - self.knots[None, :]) * self._inv_h)

    def _evaluate_point(self, z):
        zc = min(max(z[0], self.lower[0]), self.upper[0])
        return np.maximum(0.0, 1.0 - np.abs(zc - self.knots) * self._inv_h)

    def _kernel_factors(self):
        k = self.knots.size
        return [dict(kind="hat", centre=self.knots[:, None], inv_width=np.full((k, 1), self._inv_h),
                     bias=False, lower=self.lower, upper=self.upper)]
