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
    A fast path for a single point (shape (n_inputs,)). The default calls
    ``_evaluate``.

How the controller evaluates a basis
------------------------------------
The shipped bases (:class:`GaussianRBF`, :class:`MultiResolutionRBF`,
:class:`NormalizedGaussianRBF`, :class:`HatBasis` and tensor products of
them) describe themselves to the compiled law (``_kernel_factors``), which
evaluates them in machine code. Any other basis, a :class:`FunctionBasis`
or a subclass of your own (even of a shipped class, since it may change
the features), is evaluated in Python by ``_evaluate_point`` at every
evaluation of the law, and its features are handed to the compiled law.
That works everywhere python-control runs, at a cost per evaluation, and a
controller with such a basis runs on the python-control engine of
:func:`~adaptive_nn_control.simulate`, not the compiled one.
"""

from abc import ABC, abstractmethod
import numbers

import numpy as np

from .._checks import real_array

__all__ = ["Basis"]


def _real_array(value, argname, what="a number or an array of numbers"):
    """``value`` as a float array; TypeError naming ``argname`` if it is not real numbers."""
    return real_array(value, argname, what)


def _positive_real(value, argname):
    """A finite real number > 0 (not a bool), as a float."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{argname}: expected a finite number > 0; received {value!r}")
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{argname}: expected a finite value > 0; received {value!r}")
    return float(value)


class Basis(ABC):
    """Base class of a feature map ``xi: R^n_inputs -> R^n_features``.

    See the module docstring for the methods a subclass must provide.
    """

    partition_of_unity = False

    def __init__(self, lower, upper):
        cls = type(self).__name__
        what = "a number or a 1-D array of numbers (the domain)"
        lower = np.atleast_1d(_real_array(lower, "lower", what))
        upper = np.atleast_1d(_real_array(upper, "upper", what))
        if lower.ndim != 1 or lower.shape != upper.shape:
            raise ValueError(
                f"{cls}: lower, upper: expected 1-D arrays of one shape; received "
                f"shapes {lower.shape} and {upper.shape}")
        if lower.size == 0:
            raise ValueError(f"{cls}: lower, upper: expected at least one input; "
                             "received empty arrays")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError(
                f"{cls}: lower, upper: expected finite domain bounds; received "
                f"lower={lower.tolist()}, upper={upper.tolist()}")
        if np.any(lower >= upper):
            raise ValueError(
                f"{cls}: lower, upper: expected a domain with lower < upper in every "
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

    def _kernel_factors(self):
        """The basis as factors the compiled law evaluates, or None (features from Python).

        A list of dicts ``kind`` ('gaussian', 'normalized_gaussian', 'hat'),
        ``centre`` and ``inv_width`` (shape (functions, inputs)), ``bias``
        (a constant feature last), ``lower``, ``upper``. Only the shipped
        bases give one, and only for their own class (a subclass may
        override the features): see ``law.build.kernel_factors``.
        """
        return None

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
        z = _real_array(z, "z", "a point or a batch of points (numbers)")
        if not np.all(np.isfinite(z)):
            idx = tuple(int(i) for i in np.argwhere(~np.isfinite(z))[0])
            where = "" if z.ndim == 0 else f" at index {idx[0] if z.ndim == 1 else idx}"
            raise ValueError(f"z: expected finite values; received {z[idx]}{where}")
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
            f"{type(self).__name__}: z: expected a point of {self.n_inputs} inputs "
            f"or a batch of shape (N, {self.n_inputs}); received shape {z.shape}")

    def contains(self, z):
        """True where the point(s) ``z`` lie in the domain [lower, upper]."""
        z = np.asarray(z, dtype=float).reshape(-1, self.n_inputs)
        return np.all((z >= self.lower) & (z <= self.upper), axis=1)

    def domain_grid(self, num=201):
        """A regular grid over the domain, shape (num**n_inputs, n_inputs)."""
        if isinstance(num, (bool, np.bool_)) or not isinstance(num, numbers.Integral) \
                or num < 1:
            raise ValueError(f"num: expected an integer >= 1; received {num!r}")
        axes = [np.linspace(lo, hi, num) for lo, hi in zip(self.lower, self.upper)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def __repr__(self):
        return (f"{type(self).__name__}(n_inputs={self.n_inputs}, "
                f"n_features={self.n_features}, domain="
                f"{list(zip(self.lower.tolist(), self.upper.tolist()))})")


def kernel_factors(basis):
    """``basis._kernel_factors()`` for the shipped bases, None for any other class.

    A subclass of a shipped basis may change its features, so only the
    exact shipped classes are compiled; the rest are evaluated in Python
    and their features handed to the compiled law.
    """
    from .gaussian import GaussianRBF, NormalizedGaussianRBF
    from .hat import HatBasis
    from .mra import MultiResolutionRBF
    from .product import TensorProductBasis
    if type(basis) not in (GaussianRBF, NormalizedGaussianRBF, HatBasis, MultiResolutionRBF,
                           TensorProductBasis):
        return None
    return basis._kernel_factors()
