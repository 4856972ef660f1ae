"""Plug in your own basis from a function."""

import numpy as np

from .._checks import flag
from .base import Basis, _check_size
from .claims import _array, checked_features, sample_points

__all__ = ["FunctionBasis"]


class FunctionBasis(Basis):
    """A basis from a user function of a batch of points.

    This is the quick way to plug in a basis of your own; for anything
    reused, subclass :class:`~adaptive_nn_control.bases.Basis` instead.

    Parameters
    ----------
    func : callable
        ``func(Z) -> ndarray`` with ``Z`` of shape (N, n_inputs) and a result
        of shape (N, n_features) of real numbers. It must be vectorized and
        pure. Its number of features is read from its result at the domain's
        sample points (:func:`~adaptive_nn_control.bases.base.sample_points`).
    lower, upper : array_like, shape (n_inputs,)
        Domain.
    partition_of_unity : bool
        Declare True only if the features are nonnegative and sum to one at
        every point; the controller then projects weights to bound outputs.
        The claim is checked at the sample points (up to 97: the domain's
        corners, its centre and 32 seeded random points).
    max_features : int, optional
        Refuse more features than this; default
        :data:`~adaptive_nn_control.bases.base.MAX_FEATURES` (100 000).

    Raises
    ------
    TypeError
        If ``func`` is not callable, ``partition_of_unity`` is not a bool, or
        ``func`` returns anything but real numbers (complex included).
    ValueError
        If ``func`` fails, or does not return a finite array of shape
        (N, n_features) with ``1 <= n_features <= max_features`` at the
        sample points, or the declared partition of unity does not hold
        there. The same checks apply whenever the basis is evaluated.

    Examples
    --------
    >>> import numpy as np
    >>> poly = FunctionBasis(lambda Z: np.hstack([Z**0, Z, Z**2]), -1.0, 1.0)
    >>> poly.n_features
    3
    >>> poly(0.5).tolist()
    [1.0, 0.5, 0.25]
    """

    def __init__(self, func, lower, upper, partition_of_unity=False, *, max_features=None):
        if not callable(func):
            raise TypeError(f"func: expected a callable; received {type(func).__name__}")
        partition_of_unity = flag(partition_of_unity, "partition_of_unity")
        super().__init__(lower, upper)
        self.func = func
        self.partition_of_unity = partition_of_unity
        probe = sample_points(self.lower, self.upper)
        out = _array(self._call(probe), "func").shape
        if len(out) != 2 or out[0] != probe.shape[0] or out[1] == 0:
            raise ValueError(
                "func: expected an array of shape (N, n_features) with n_features >= 1 "
                f"for N={probe.shape[0]} probe points; received shape {out}")
        _check_size(out[1], "func", "a result of shape " + str(out), max_features)
        self.n_features = out[1]

    def _call(self, Z):
        try:
            return self.func(Z)
        except Exception as exc:  # report the user's failure with the points
            raise ValueError(f"func: failed on a batch of shape {Z.shape} (first point "
                             f"z = {Z[0].tolist()}): {exc}") from exc

    def _evaluate(self, Z):
        return checked_features(self._call(Z), Z, self.n_features, "func")
