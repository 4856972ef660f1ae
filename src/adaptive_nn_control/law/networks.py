"""Linear-in-the-parameters networks: ``theta^T xi(inputs)`` (7).

A :class:`Network` is a *specification*: a basis, which states it reads,
its prior weights ``theta_0`` (initial value and sigma-modification target,
(27)) and its adaptation rate. The weights themselves are controller states
during a simulation; a Network never changes.

The networks' role in the law is on the theory page of the documentation
(``docs/theory.md``, "The networks (7)").
"""

import numbers

import numpy as np

from ..bases import Basis
from .._checks import real_array as _real_array, real_scalar
from ..bases.base import check_basis, check_batch, grid_num_within

__all__ = ["Network", "fit_weights"]


def fit_weights(basis, func, num=201, points=None):
    """Least-squares weights of ``basis`` for a function, on a grid of its domain.

    This estimates the best approximation theta* of (8) (least squares on a
    dense grid instead of the sup norm, which is what the paper's analysis
    needs only up to the reconstruction error).

    Parameters
    ----------
    basis : Basis
    func : callable or float
        ``func(Z)`` with ``Z`` of shape (N, n_inputs), returning N values; a
        number means the constant function.
    num : int
        Grid points per input when ``points`` is not given.
    points : array_like, shape (N, n_inputs), optional
        Where to fit.

    Returns
    -------
    theta : ndarray, shape (n_features,)

    Examples
    --------
    >>> from adaptive_nn_control.bases import HatBasis
    >>> (fit_weights(HatBasis(0.0, 1.0, 3), lambda Z: 2 * Z[:, 0]).round(6) + 0.0).tolist()
    [0.0, 1.0, 2.0]
    """
    if not isinstance(basis, Basis):
        raise TypeError(f"basis: expected an adaptive_nn_control.bases.Basis; received "
                        f"{type(basis).__name__}")
    is_const = isinstance(func, numbers.Real) and not isinstance(func, (bool, np.bool_))
    if not (is_const or callable(func)):
        raise TypeError(f"func: expected a callable of Z (shape (N, {basis.n_inputs})) or a "
                        f"number; received {type(func).__name__}")
    if is_const and not np.isfinite(func):
        raise ValueError(f"func: expected a finite constant; received {func!r}")
    if points is None:
        if (isinstance(num, (bool, np.bool_)) or not isinstance(num, numbers.Integral)
                or num < 2):
            raise ValueError(f"num: expected an integer >= 2 (grid points per input); "
                             f"received {num!r}")
        check_batch(basis, num ** basis.n_inputs, "num",
                    f"a grid of num={num} per input for {basis.n_inputs} inputs")
        Z = basis.domain_grid(num)
    else:
        P = _real_array(points, "points", f"an array of shape (N, {basis.n_inputs})")
        if P.size == 0 or P.size % basis.n_inputs:
            raise ValueError(f"points: expected a non-empty array of shape (N, "
                             f"{basis.n_inputs}); received shape {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError("points: expected finite values")
        Z = P.reshape(-1, basis.n_inputs)
        check_batch(basis, Z.shape[0], "points", f"{Z.shape[0]} points")
    Xi = basis._evaluate(Z)
    if is_const:
        y = np.full(Z.shape[0], float(func))
    else:
        try:
            y = np.asarray(func(Z), dtype=float).reshape(-1)
        except Exception as exc:
            raise ValueError(f"func: failed when called on points of shape {Z.shape}: "
                             f"{exc}") from exc
        if y.shape[0] != Z.shape[0]:
            raise ValueError(
                f"func: expected {Z.shape[0]} values for {Z.shape[0]} points; "
                f"received shape {np.shape(y)}")
        if not np.all(np.isfinite(y)):
            raise ValueError("func: returned non-finite values on the points")
    theta, *_ = np.linalg.lstsq(Xi, y, rcond=None)
    return theta


class Network:
    """One linear-in-the-parameters network on a subset of the states.

    Parameters
    ----------
    basis : Basis
        Its feature map xi.
    inputs : int, str or sequence of them
        The plant states it reads, by index or by state label, in the order
        the basis expects. Length must equal ``basis.n_inputs``. Default 0.
    theta0 : None, float or array_like, shape (n_features,)
        Prior weights theta_0: the initial weights and the target of the
        sigma-modification leakage in (27). None means zeros; a number means
        the best fit of that constant (exact for a basis with a bias or a
        partition of unity) on a grid of the domain: 201 points per input
        for one or two inputs, fewer for more (at most 201**2 points; see
        :func:`~adaptive_nn_control.bases.base.grid_num_within`).
    rate : float
        Adaptation rate Gamma (>= 0) of this network. Override it per run
        with the controller parameter ``<prefix>rate_<name>``.
    name : str, optional
        A readable name, used for the controller's state labels and params.
        The controller assigns one when omitted.
    sigma : float, optional
        This network's own leakage sigma (>= 0) in (27); None (default)
        means the controller's ``sigma``. The weights leak towards theta0
        with time constant ``1 / (sigma rate)``, so networks of very
        different rates want different sigmas. Override it per run with the
        controller parameter ``<prefix>sigma_<name>`` (None: inherit).

    Examples
    --------
    >>> from adaptive_nn_control.bases import MultiResolutionRBF
    >>> net = Network(MultiResolutionRBF(), inputs=0, theta0=0.05, rate=1e-4, name="w3")
    >>> round(float(net([2.0])), 12)
    0.05
    """

    def __init__(self, basis, inputs=0, theta0=None, rate=1.0, name=None, sigma=None):
        if not isinstance(basis, Basis):
            raise TypeError(
                f"basis: expected an adaptive_nn_control.bases.Basis; received "
                f"{type(basis).__name__}")
        check_basis(basis)          # its claims, again: they may have been changed since
        if isinstance(inputs, (numbers.Integral, str)):
            inputs = (inputs,)
        try:
            inputs = tuple(inputs)
        except TypeError:
            raise TypeError(f"inputs: expected a state index, a state label or a sequence of "
                            f"them; received {inputs!r}") from None
        if len(inputs) != basis.n_inputs:
            raise ValueError(
                f"inputs: the basis takes {basis.n_inputs} input(s); received "
                f"{len(inputs)}: {inputs!r}")
        for i in inputs:
            if not isinstance(i, (numbers.Integral, str)) or isinstance(i, bool):
                raise TypeError(
                    f"inputs: expected state indices or labels; received {i!r}")
        if isinstance(theta0, (bool, np.bool_)):
            raise TypeError(f"theta0: expected None, a number or an array of "
                            f"{basis.n_features} weights; received {theta0!r}")
        if theta0 is None:
            theta0 = np.zeros(basis.n_features)
        elif isinstance(theta0, numbers.Real):
            if not np.isfinite(theta0):
                raise ValueError(f"theta0: expected a finite number; received {theta0!r}")
            theta0 = fit_weights(basis, float(theta0),
                                 num=grid_num_within(basis, 201, max_points=201 ** 2))
        else:
            theta0 = _real_array(theta0, "theta0", f"None, a number or an array of "
                                 f"{basis.n_features} weights").copy()
            if theta0.shape != (basis.n_features,):
                raise ValueError(
                    f"theta0: expected shape ({basis.n_features},); received "
                    f"{theta0.shape}")
        if not np.all(np.isfinite(theta0)):
            raise ValueError("theta0: every prior weight must be finite")
        rate = real_scalar(rate, "rate", "a finite number >= 0", low=0.0)
        if sigma is not None:
            sigma = real_scalar(sigma, "sigma", "None or a finite number >= 0", low=0.0)
        if name is not None and (not isinstance(name, str) or not name.isidentifier()):
            raise ValueError(
                f"name: expected an identifier-like string; received {name!r}")
        self.basis = basis
        self.inputs = inputs
        self.theta0 = theta0
        self.theta0.setflags(write=False)
        self.rate = float(rate)
        self.name = name
        self.sigma = None if sigma is None else float(sigma)

    @property
    def n_weights(self):
        """Number of weights, k."""
        return self.basis.n_features

    def __call__(self, z, theta=None):
        """The network's output ``theta^T xi(z)`` at its input point(s) ``z``.

        ``z`` holds this network's inputs only (not the whole state). The
        default weights are the prior ``theta0``.
        """
        theta = self.theta0 if theta is None else np.asarray(theta, dtype=float)
        return self.basis(z) @ theta

    def with_(self, **changes):
        """A copy with some fields changed (``basis``, ``inputs``, ``theta0``, ...)."""
        kw = dict(basis=self.basis, inputs=self.inputs, theta0=self.theta0,
                  rate=self.rate, name=self.name, sigma=self.sigma)
        kw.update(changes)
        return Network(**kw)

    def __repr__(self):
        return (f"Network(name={self.name!r}, inputs={self.inputs!r}, "
                f"basis={self.basis!r}, rate={self.rate!r}"
                + ("" if self.sigma is None else f", sigma={self.sigma!r}") + ")")
