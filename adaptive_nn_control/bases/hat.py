"""Hat functions (linear B-splines) on a uniform grid."""

import numpy as np

from .base import Basis

__all__ = ["HatBasis"]


class HatBasis(Basis):
    r"""Linear B-splines ("hat" functions) on uniform knots, endpoints included.

    .. math:: \xi_i(z) = \max\big(0,\; 1 - |z - c_i| / h\big)

    The functions form a partition of unity on the domain; outside it the
    input is clamped to the nearest end, so the partition holds everywhere.
    A network on this basis is the piecewise-linear interpolant of its weights.

    Parameters
    ----------
    lower, upper : float
        The domain (scalar input).
    num : int
        Number of knots (>= 2).

    Examples
    --------
    >>> b = HatBasis(0.0, 1.0, 3)
    >>> b(0.25).tolist()
    [0.5, 0.5, 0.0]
    """

    partition_of_unity = True

    def __init__(self, lower, upper, num):
        super().__init__(lower, upper)
        if self.n_inputs != 1:
            raise ValueError(
                "HatBasis: lower, upper: expected scalars (one input); received "
                f"{self.n_inputs} inputs; use TensorProductBasis for several inputs")
        if (isinstance(num, (bool, np.bool_))
                or not (isinstance(num, (int, np.integer)) and num >= 2)):
            raise ValueError(f"num: expected an integer >= 2; received {num!r}")
        self.knots = np.linspace(self.lower[0], self.upper[0], int(num))
        self.h = self.knots[1] - self.knots[0]
        self._inv_h = 1.0 / self.h
        self.n_features = int(num)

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
