"""The networks fitted to a known truth: the best weights theta* (8) and the bounds psi* (11).

Where the truth ``f``, ``G`` is known (the paper's example ships it),
:func:`best_weights` fits each network's weights to it by least squares
over a grid of the domain and takes psi* as the largest remaining
reconstruction error; :mod:`~adaptive_nn_control.law.analysis` builds the
Lyapunov function and the ultimate bound on them.
"""

import numbers

import numpy as np

from .._checks import checked_value, real_vector

__all__ = ["best_weights"]


def _state_grid(lower, upper, num):
    axes = [np.linspace(lo, hi, num) for lo, hi in zip(lower, upper)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def best_weights(ctrl, f, G, lower, upper, num=None):
    """Least-squares best weights theta* and reconstruction bounds psi*.

    Parameters
    ----------
    ctrl : NeuralSMCController
    f, G : callable
        Truth ``f(x) -> (n,)`` and ``G(x) -> (n, n)`` of the full state.
    lower, upper : array_like, shape (n,)
        The domain Omega (a box of plant states; for a mechanical plant of
        all 2 n states, q and qdot).
    num : int, optional
        Grid points per state (default: 401 for n = 1, 121 for n = 2,
        31 for n = 3, fewer above).

    Returns
    -------
    theta_star : ndarray, shape (n_theta,)
        Laid out like the controller's theta states.
    psi_star : ndarray, shape (n, n+1)
        Largest ``|truth - (nominal + networks at theta*)|`` on the grid, per
        function (row j, channel m); for a function with no network, the
        nominal model's error.
    """
    _check_ctrl(ctrl)
    law = ctrl.law
    n, nx = law.n, law.nx                    # rows; plant states (2 n for a mechanical plant)
    lower = _domain_end(lower, nx, "lower")
    upper = _domain_end(upper, nx, "upper")
    if np.any(lower >= upper):
        raise ValueError(f"lower, upper: expected lower < upper in every state; received "
                         f"lower={lower.tolist()}, upper={upper.tolist()}")
    if num is None:
        num = {1: 401, 2: 121, 3: 31}.get(nx, 11)
    if isinstance(num, (bool, np.bool_)) or not isinstance(num, numbers.Integral) or num < 2:
        raise ValueError(f"num: expected an integer >= 2 (grid points per state); "
                         f"received {num!r}")
    for fun, nm in ((f, "f"), (G, "G")):
        if not callable(fun):
            raise TypeError(f"{nm}: expected a callable of the full state x; received "
                            f"{type(fun).__name__}")
    X = _state_grid(lower, upper, num)
    F = _truth_values(f, X, (n,), "f")                          # (N, n)
    Gx = _truth_values(G, X, (n, n), "G")                       # (N, n, n)
    if law.f0 is not None:
        F = F - np.array([law.f0(x) for x in X])
    if law.G0 is not None:
        Gx = Gx - np.array([law.G0(x) for x in X])
    theta_star = np.zeros(law.n_theta)
    psi_star = np.zeros((n, n + 1))
    for j in range(n):
        for m in range(n + 1):
            y = F[:, j] if m == 0 else Gx[:, j, m - 1]
            members = [d for d in law.networks if d["row"] == j and d["channel"] == m]
            if not members:
                psi_star[j, m] = np.abs(y).max()
                continue
            Phi = np.hstack([d["network"].basis._evaluate(X[:, list(d["inputs"])])
                             for d in members])
            w, *_ = np.linalg.lstsq(Phi, y, rcond=None)
            psi_star[j, m] = np.abs(y - Phi @ w).max()
            start = 0
            for d in members:
                k = d["theta"].stop - d["theta"].start
                theta_star[d["theta"]] = w[start:start + k]
                start += k
    return theta_star, psi_star


def _check_ctrl(ctrl):
    from .controller import NeuralSMCController
    if not isinstance(ctrl, NeuralSMCController):
        raise TypeError(f"ctrl: expected a NeuralSMCController; received {type(ctrl).__name__}")


def _domain_end(value, n, argname):
    return real_vector(value, n, argname, "a corner of the domain", "one bound per state")


def _truth_values(fun, X, shape, name):
    """``fun`` at every grid point, stacked; clear errors on failures and bad shapes."""
    out = np.empty((X.shape[0],) + shape)
    for i, x in enumerate(X):
        out[i] = checked_value(fun, (x,), x, shape, name)
    return out
