"""The basis interface that every network basis implements.

A basis maps a point ``z`` of its input space (``n_inputs`` states) to a
feature vector ``xi(z)`` of length ``n_features``. A network is then the
linear-in-the-parameters function ``theta^T xi(z)`` (7).

Required of a subclass
----------------------
``n_inputs`` : int
    Dimension of the input point.
``n_features`` : int
    Length of the feature vector, k in the paper.
``lower``, ``upper`` : ndarray, shape (n_inputs,)
    The domain Omega on which the basis is meant to approximate.
``_evaluate(Z)``
    Features at a batch of points: ``Z`` has shape (N, n_inputs) and the
    result shape (N, n_features). It must be vectorized (no Python loop over
    points or features).

Optional
--------
``partition_of_unity`` : bool
    True when every feature is nonnegative and the features sum to one at
    every point. Then ``theta^T xi`` lies in ``[min theta, max theta]``, so a
    box projection of theta keeps the network's output inside an interval
    (used to keep the estimate of G inside its known bounds).
``_evaluate_point(z)``
    A fast path for a single point (shape (n_inputs,)), used in the
    simulation's right-hand side. The default calls ``_evaluate``.
"""

from abc import ABC, abstractmethod

import numpy as np

__all__ = ["Basis"]


class Basis(ABC):
    """Base class of a feature map ``xi: R^n_inputs -> R^n_features``.

    See the module docstring for the methods a subclass must provide.
    """

    partition_of_unity = False

    def __init__(self, lower, upper):
        lower = np.atleast_1d(np.asarray(lower, dtype=float))
        upper = np.atleast_1d(np.asarray(upper, dtype=float))
        if lower.ndim != 1 or lower.shape != upper.shape:
            raise ValueError(
                f"{type(self).__name__}: lower and upper must be 1-D and of one "
                f"shape; received shapes {lower.shape} and {upper.shape}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError(
                f"{type(self).__name__}: domain bounds must be finite; received "
                f"lower={lower.tolist()}, upper={upper.tolist()}")
        if np.any(lower >= upper):
            raise ValueError(
                f"{type(self).__name__}: domain needs lower < upper in every "
                f"input; received lower={lower.tolist()}, upper={upper.tolist()}")
        self.lower = lower
        self.upper = upper

    # -- required ------------------------------------------------------
    n_features: int

    @property
    def n_inputs(self):
        """Dimension of the input point."""
        return self.lower.size

    @abstractmethod
    def _evaluate(self, Z):
        """Features at points ``Z`` of shape (N, n_inputs) -> (N, n_features)."""

    # -- provided ------------------------------------------------------
    def _evaluate_point(self, z):
        return self._evaluate(z[None, :])[0]

    def __call__(self, z):
        """Evaluate the features.

        Parameters
        ----------
        z : array_like, shape (n_inputs,) or (N, n_inputs)
            One point, or a batch of points. For ``n_inputs == 1`` a 1-D array
            of N values is read as a batch of N scalar points.

        Returns
        -------
        xi : ndarray, shape (n_features,) or (N, n_features)
        """
        z = np.asarray(z, dtype=float)
        if z.ndim == 0:
            z = z.reshape(1)
        if z.ndim == 1:
            if z.size == self.n_inputs:
                return self._evaluate_point(z)
            if self.n_inputs == 1:
                return self._evaluate(z[:, None])
        elif z.ndim == 2 and z.shape[1] == self.n_inputs:
            return self._evaluate(z)
        raise ValueError(
            f"{type(self).__name__}: expected a point of {self.n_inputs} inputs "
            f"or a batch of shape (N, {self.n_inputs}); received shape {z.shape}")

    def contains(self, z):
        """True where the point(s) ``z`` lie in the domain [lower, upper]."""
        z = np.asarray(z, dtype=float).reshape(-1, self.n_inputs)
        return np.all((z >= self.lower) & (z <= self.upper), axis=1)

    def domain_grid(self, num=201):
        """A regular grid over the domain, shape (num**n_inputs, n_inputs)."""
        axes = [np.linspace(lo, hi, num) for lo, hi in zip(self.lower, self.upper)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def __repr__(self):
        return (f"{type(self).__name__}(n_inputs={self.n_inputs}, "
                f"n_features={self.n_features}, domain="
                f"{list(zip(self.lower.tolist(), self.upper.tolist()))})")
