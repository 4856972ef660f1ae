"""Plug in your own basis from a function."""

import numpy as np

from .base import Basis

__all__ = ["FunctionBasis"]


class FunctionBasis(Basis):
    """A basis from a user function of a batch of points.

    This is the quick way to plug in a basis of your own; for anything
    reused, subclass :class:`~adaptive_nn_control.bases.Basis` instead.

    Parameters
    ----------
    func : callable
        ``func(Z) -> ndarray`` with ``Z`` of shape (N, n_inputs) and a result
        of shape (N, n_features). It must be vectorized and pure.
    lower, upper : array_like, shape (n_inputs,)
        Domain.
    partition_of_unity : bool
        Declare True only if the features are nonnegative and sum to one at
        every point; the controller then projects weights to bound outputs.

    Raises
    ------
    TypeError
        If ``func`` is not callable.
    ValueError
        If ``func`` does not return a finite 2-D array of N rows at the
        domain's corners and centre.

    Examples
    --------
    >>> import numpy as np
    >>> poly = FunctionBasis(lambda Z: np.hstack([Z**0, Z, Z**2]), -1.0, 1.0)
    >>> poly.n_features
    3
    >>> poly(0.5).tolist()
    [1.0, 0.5, 0.25]
    """

    def __init__(self, func, lower, upper, partition_of_unity=False):
        if not callable(func):
            raise TypeError(f"func: expected a callable; received {type(func).__name__}")
        super().__init__(lower, upper)
        self.func = func
        self.partition_of_unity = bool(partition_of_unity)
        probe = np.stack([self.lower, 0.5 * (self.lower + self.upper), self.upper])
        try:
            out = np.asarray(func(probe), dtype=float)
        except Exception as exc:  # report the user's failure at construction
            raise ValueError(
                f"func: failed on a probe batch of shape {probe.shape}: {exc}") from exc
        if out.ndim != 2 or out.shape[0] != 3 or out.shape[1] == 0:
            raise ValueError(
                "func: expected an array of shape (N, n_features) with n_features >= 1 "
                f"for N=3 probe points; received shape {out.shape}")
        if not np.all(np.isfinite(out)):
            raise ValueError("func: returned non-finite features on the domain")
        self.n_features = out.shape[1]

    def _evaluate(self, Z):
        return np.asarray(self.func(Z), dtype=float)
