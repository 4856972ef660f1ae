"""Networks on several states: tensor products of one-input bases."""

import math

import numpy as np

from .base import Basis, _check_size, compiled_in_kernel, kernel_factors

__all__ = ["TensorProductBasis"]


@compiled_in_kernel
class TensorProductBasis(Basis):
    r"""Tensor product of bases: features ``xi_a(z_a) (x) xi_b(z_b) (x) ...``.

    The inputs are the concatenation of the factors' inputs, in order. The
    product of partitions of unity is a partition of unity.

    Parameters
    ----------
    *factors : Basis
        Two or more bases.
    max_features : int, optional
        Refuse a product of more features than this (the product of the
        factors' sizes, computed before anything is allocated); default
        :data:`~adaptive_nn_control.bases.base.MAX_FEATURES` (100 000).

    Examples
    --------
    >>> from adaptive_nn_control.bases import HatBasis
    >>> b = TensorProductBasis(HatBasis(-1, 1, 3), HatBasis(0, 2, 5))
    >>> b.n_inputs, b.n_features, b.partition_of_unity
    (2, 15, True)
    """

    def __init__(self, *factors, max_features=None):
        if len(factors) < 2 or not all(isinstance(b, Basis) for b in factors):
            raise TypeError(
                "TensorProductBasis: factors: expected two or more Basis instances; "
                f"received {[type(b).__name__ for b in factors]}")
        sizes = [int(b.n_features) for b in factors]
        _check_size(math.prod(sizes), "factors", f"factors of {' x '.join(map(str, sizes))}",
                    max_features)
        super().__init__(np.concatenate([b.lower for b in factors]),
                         np.concatenate([b.upper for b in factors]))
        self.factors = tuple(factors)
        self._slices = []
        start = 0
        for b in factors:
            self._slices.append(slice(start, start + b.n_inputs))
            start += b.n_inputs
        self.n_features = math.prod(sizes)
        self.partition_of_unity = all(b.partition_of_unity for b in factors)

    def _evaluate(self, Z):
        out = np.ones((Z.shape[0], 1))
        for b, sl in zip(self.factors, self._slices):
            out = (out[:, :, None] * b._evaluate(Z[:, sl])[:, None, :]).reshape(Z.shape[0], -1)
        return out

    def _evaluate_point(self, z):
        out = np.ones(1)
        for b, sl in zip(self.factors, self._slices):
            out = np.multiply.outer(out, b._evaluate_point(z[sl])).ravel()
        return out

    def _kernel_factors(self):
        parts = [kernel_factors(b) for b in self.factors]
        return None if any(p is None for p in parts) else [f for p in parts for f in p]
