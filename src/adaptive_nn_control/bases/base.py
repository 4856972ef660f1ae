"""The basis interface that every network basis implements.

A basis maps a point ``z`` of its input space (``n_inputs`` states) to a
feature vector ``xi(z)`` of length ``n_features``. A network is then the
linear-in-the-parameters function ``theta^T xi(z)`` (7).

Required of a subclass
----------------------
``n_inputs`` : int
    Dimension of the input point.
``n_features`` : int
    Length of the feature vector, k in the paper (>= 1).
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
``_check_sample(Z, Xi)``
    A check of the basis's own on the features ``Xi`` at the sample points
    ``Z`` of :func:`~adaptive_nn_control.bases.claims.check_basis` (raise
    ValueError); the default does nothing.

Checked at construction
-----------------------
Every basis, a user's subclass included, is checked by
:func:`~adaptive_nn_control.bases.claims.check_basis` as soon as its
constructor returns: ``n_features`` is an integer >= 1, the claims it
declares (``partition_of_unity``) hold, and its features are real, finite
and of the declared count at a seeded sample of its domain: its corners,
its centre and 32 random points, at most 97 points (see
:func:`~adaptive_nn_control.bases.claims.sample_points`). A basis that
fails is never returned to the caller. :class:`~adaptive_nn_control.Network`
checks its basis again, in case a claim was changed after construction.

Sizes
-----
The shipped bases refuse more than :data:`MAX_FEATURES` features (100 000)
before allocating anything, with the requested size in the message; pass
``max_features=`` to their constructors to go beyond it. Memory grows with
the features times the points evaluated at once (and, for a Gaussian, the
inputs), and the controller carries one weight per feature as a state.
:meth:`Basis.domain_grid` refuses more than :data:`MAX_GRID_POINTS` points
and :func:`check_batch` (used by ``fit_weights``) a dense evaluation of more
than :data:`MAX_BATCH_ENTRIES` numbers.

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

from abc import ABC, ABCMeta, abstractmethod
import numbers

import numpy as np

from .._checks import real_array
from .claims import check_basis, checked_features, sample_points  # noqa: F401 (re-exported)

__all__ = ["Basis", "MAX_BATCH_ENTRIES", "MAX_FEATURES", "MAX_GRID_POINTS", "check_basis",
           "check_batch", "grid_num_within", "sample_points"]

#: Default limit on a shipped basis's number of features (``max_features=`` overrides it).
MAX_FEATURES = 100_000
#: Limit on the points of :meth:`Basis.domain_grid` (num ** n_inputs).
MAX_GRID_POINTS = 2_000_000
#: Limit on one dense evaluation (points x features x inputs), e.g. by ``fit_weights``.
MAX_BATCH_ENTRIES = 50_000_000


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


def _integer(value, argname, minimum):
    """An integer >= ``minimum`` as an int: TypeError for a bool, float or string."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{argname}: expected an integer >= {minimum}; received {value!r} "
                        f"({type(value).__name__})")
    if value < minimum:
        raise ValueError(f"{argname}: expected an integer >= {minimum}; received {value!r}")
    return int(value)


def _check_size(n_features, argname, how, max_features=None):
    """ValueError unless ``n_features`` (an exact int, known before allocating) is in the limit.

    ``how`` says how the count arises from ``argname`` (for the message);
    ``n_features=None`` means too many to count (always refused).
    ``max_features`` is the caller's limit, None for :data:`MAX_FEATURES`.
    """
    limit = MAX_FEATURES if max_features is None else _integer(max_features, "max_features", 1)
    if n_features is None or n_features > limit:
        count = "" if n_features is None else f" = {n_features} features"
        raise ValueError(
            f"{argname}: expected at most {limit} features (max_features); received {how}"
            f"{count}; pass max_features= to go beyond the limit if memory allows (it grows "
            "with the features times the points evaluated at once)")


def _batch_entries(basis, n_points):
    """Entries of a dense evaluation of ``basis`` at ``n_points`` points (exact int)."""
    return int(n_points) * int(basis.n_features) * int(basis.n_inputs)


def check_batch(basis, n_points, argname, how):
    """ValueError before evaluating ``basis`` at ``n_points`` points at once, if too large.

    The limit is :data:`MAX_BATCH_ENTRIES` entries (points x features x
    inputs); ``how`` says where the points come from, for the message.
    """
    entries = _batch_entries(basis, n_points)
    if entries > MAX_BATCH_ENTRIES:
        raise ValueError(
            f"{argname}: expected at most {MAX_BATCH_ENTRIES} entries (MAX_BATCH_ENTRIES) in one "
            f"evaluation of the basis; received {how}: {n_points} points x "
            f"{basis.n_features} features x {basis.n_inputs} inputs = {entries}; use fewer points")


def grid_num_within(basis, num, max_points=None):
    """The largest grid size <= ``num`` per input whose :meth:`Basis.domain_grid` is in the limits.

    At most ``max_points`` points (default :data:`MAX_GRID_POINTS`) and
    :data:`MAX_BATCH_ENTRIES` entries in one evaluation; at least 2.
    """
    max_points = min(MAX_GRID_POINTS, MAX_GRID_POINTS if max_points is None else max_points)
    while num > 2 and (num ** basis.n_inputs > max_points
                       or _batch_entries(basis, num ** basis.n_inputs) > MAX_BATCH_ENTRIES):
        num -= 1
    return num


def _domain(lower, upper, where=""):
    """``(lower, upper)`` as finite 1-D float arrays with lower < upper and a finite width.

    ``where`` prefixes the messages (e.g. ``"HatBasis: "``).
    """
    what = "a number or a 1-D array of numbers (the domain)"
    lower = np.atleast_1d(_real_array(lower, "lower", what))
    upper = np.atleast_1d(_real_array(upper, "upper", what))
    received = f"received lower={lower.tolist()}, upper={upper.tolist()}"
    if lower.ndim != 1 or lower.shape != upper.shape:
        raise ValueError(f"{where}lower, upper: expected 1-D arrays of one shape; received "
                         f"shapes {lower.shape} and {upper.shape}")
    if lower.size == 0:
        raise ValueError(f"{where}lower, upper: expected at least one input; received empty "
                         "arrays")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(f"{where}lower, upper: expected finite domain bounds; {received}")
    if np.any(lower >= upper):
        raise ValueError(f"{where}lower, upper: expected a domain with lower < upper in every "
                         f"input; {received}")
    with np.errstate(over="ignore"):
        width = upper - lower
    if not np.all(np.isfinite(width)):
        raise ValueError(f"{where}lower, upper: expected a domain whose width upper - lower "
                         f"is a finite number; {received}")
    return lower, upper


class _CheckedAtConstruction(ABCMeta):
    """The metaclass of :class:`Basis`: ``check_basis`` once ``__init__`` has returned."""

    def __call__(cls, *args, **kwargs):
        return check_basis(super().__call__(*args, **kwargs))


class Basis(ABC, metaclass=_CheckedAtConstruction):
    """Base class of a feature map ``xi: R^n_inputs -> R^n_features``.

    See the module docstring for the methods a subclass must provide, the
    checks made when a basis is constructed and the limit on its size
    (:data:`MAX_FEATURES` features unless ``max_features=`` says more).
    """

    partition_of_unity = False

    def __init__(self, lower, upper):
        self.lower, self.upper = _domain(lower, upper, f"{type(self).__name__}: ")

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

    def _check_sample(self, Z, Xi):
        """Raise ValueError if the features ``Xi`` at the sample ``Z`` show a degenerate basis."""

    def _kernel_factors(self):
        """The basis as factors the compiled law evaluates, or None (features from Python).

        A list of dicts ``kind`` ('gaussian', 'normalized_gaussian', 'hat'),
        ``centre`` and ``inv_width`` (shape (functions, inputs)), ``bias``
        (a constant feature last), ``lower``, ``upper``. Only the shipped
        bases give one, and only for their own class (a subclass may
        override the features): see :func:`kernel_factors`.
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
        z = _real_array(z, "z", "a point or a batch of points (numbers)")
        if z.size % self.n_inputs:
            raise ValueError(f"{type(self).__name__}: z: expected points of {self.n_inputs} "
                             f"inputs; received shape {z.shape}")
        z = z.reshape(-1, self.n_inputs)
        return np.all((z >= self.lower) & (z <= self.upper), axis=1)

    def domain_grid(self, num=201):
        """A regular grid over the domain, shape (num**n_inputs, n_inputs).

        At most :data:`MAX_GRID_POINTS` points (ValueError before allocating).
        """
        num = _integer(num, "num", 1)
        points = num ** self.n_inputs
        if points > MAX_GRID_POINTS:
            raise ValueError(
                f"num: expected a grid of at most {MAX_GRID_POINTS} points (MAX_GRID_POINTS); "
                f"received num={num} per input for {self.n_inputs} inputs = {points} points")
        axes = [np.linspace(lo, hi, num) for lo, hi in zip(self.lower, self.upper)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def __repr__(self):
        return (f"{type(self).__name__}(n_inputs={self.n_inputs}, "
                f"n_features={self.n_features}, domain="
                f"{list(zip(self.lower.tolist(), self.upper.tolist()))})")


#: The classes whose features the compiled law evaluates itself (filled by
#: :func:`compiled_in_kernel`, which each shipped basis class is decorated with).
_COMPILED_CLASSES = set()


def compiled_in_kernel(cls):
    """Class decorator: the compiled law evaluates this exact class (``cls._kernel_factors``).

    The shipped bases register themselves; a subclass is not registered by
    inheritance, since it may change the features.
    """
    _COMPILED_CLASSES.add(cls)
    return cls


def kernel_factors(basis):
    """``basis._kernel_factors()`` for the shipped bases, None for any other class.

    A subclass of a shipped basis may change its features, so only the
    exact shipped classes (those registered by :func:`compiled_in_kernel`)
    are compiled; the rest are evaluated in Python and their features
    handed to the compiled law.
    """
    if type(basis) not in _COMPILED_CLASSES:
        return None
    return basis._kernel_factors()
