"""Uniform ultimate boundedness as numbers: theta*, psi*, V(t), lambda and mu (29)-(30).

When the truth is known (the paper's example ships it), the best weights
theta* (8) are estimated by a least-squares fit of the truth on the
networks' bases over the domain, and psi* (11) by the largest remaining
reconstruction error on a dense grid. Then

    V = 1/2 s^T s + sum_i |theta_i - theta*_i|^2 / (2 Gamma_i)
                  + sum_jm (psi_jm - psibar*_jm)^2 / (2 gamma_psi_jm)       (16)
    V' <= -c V + lambda,   c = min(2 min k, sigma * min(Gamma, gamma_psi))  (30)
    lambda = sum_jm kappa eps psibar*_jm
             + sigma/2 (sum_i |theta*_i - theta0_i|^2 + sum_jm |psibar*_jm - psi0_jm|^2)

so ``V(t) <= V(0) e^{-ct} + lambda/c (1 - e^{-ct})`` and ``|s(t)| <= sqrt(2 V(t))``;
eventually ``|s| <= mu = sqrt(2 lambda / c)``. This holds while the state
stays in the domain, G stays in its bounds, and the sliding term is the
paper-exact one (the smooth variant adds its residual to lambda).
"""

import numbers
from dataclasses import dataclass

import numpy as np

from .._checks import checked_value, real_vector

from .gains import KAPPA

__all__ = ["best_weights", "UUBBound", "uub_bound"]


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
        The domain Omega (a box of plant states).
    num : int, optional
        Grid points per state (default: 401 for n = 1, 121 for n = 2,
        31 for n = 3, fewer above).

    Returns
    -------
    theta_star : ndarray, shape (n_theta,)
        Laid out like the controller's theta states.
    psi_star : ndarray, shape (n, n+1)
        Largest |truth - (nominal + networks at theta*)| on the grid, per
        function (row j, channel m); for a function with no network, the
        nominal model's error.
    """
    _check_ctrl(ctrl)
    law = ctrl.law
    n = law.n
    lower = _domain_end(lower, n, "lower")
    upper = _domain_end(upper, n, "upper")
    if np.any(lower >= upper):
        raise ValueError(f"lower, upper: expected lower < upper in every state; received "
                         f"lower={lower.tolist()}, upper={upper.tolist()}")
    if num is None:
        num = {1: 401, 2: 121, 3: 31}.get(n, 11)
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


@dataclass
class UUBBound:
    """The Lyapunov bound (29)-(30) of one controller on one truth model.

    Attributes
    ----------
    theta_star, psi_star, psibar_star
        Best weights, reconstruction bounds and ``max(psi*, psi0)`` (12).
    lam, c, mu : float
        lambda and c of (30), and ``mu = sqrt(2 lambda / c)``.
    """

    ctrl: object
    theta_star: np.ndarray
    psi_star: np.ndarray
    psibar_star: np.ndarray
    lam: float
    c: float
    mu: float
    rates: np.ndarray
    gamma_psi: np.ndarray

    def V(self, s, xc):
        """Lyapunov function (16) at sliding variables s and controller state xc.

        Both may be trajectories: s (n, T) and xc (nstates, T).
        """
        law = self.ctrl.law
        s = np.asarray(s, float)
        xc = np.asarray(xc, float)
        th = xc[law.sl_theta] - (self.theta_star if xc.ndim == 1 else self.theta_star[:, None])
        psi = xc[law.sl_psi]
        pb = self.psibar_star.ravel()
        dpsi = psi - (pb if xc.ndim == 1 else pb[:, None])
        gth = self.rates if xc.ndim == 1 else self.rates[:, None]
        gps = self.gamma_psi.ravel() if xc.ndim == 1 else self.gamma_psi.ravel()[:, None]
        return (0.5 * np.sum(s * s, axis=0) + 0.5 * np.sum(th * th / gth, axis=0)
                + 0.5 * np.sum(dpsi * dpsi / gps, axis=0))

    def dissipation_bound(self, s, xc, params=None):
        """Right-hand side of (29): an upper bound on V' along a trajectory.

        ``-|s|^2 + kappa eps sum psibar* - sigma sum theta~^T (theta - theta0)
        - sigma sum psi~ (psi - psi0)``, before the squares are completed, so
        ``V(t) - V(0) <= integral of this`` is a sharp check of the law.
        """
        law = self.ctrl.law
        P = law.parse_params({**self.ctrl.params, **(params or {})})
        s = np.asarray(s, float)
        xc = np.asarray(xc, float)
        col = (lambda v: v) if xc.ndim == 1 else (lambda v: v[:, None])
        theta = xc[law.sl_theta]
        psi = xc[law.sl_psi]
        th_err = theta - col(self.theta_star)
        psi_err = psi - col(self.psibar_star.ravel())
        sig = P["sigma"]
        k = P["k"] if s.ndim == 1 else P["k"][:, None]
        return (-np.sum(k * s * s, axis=0) + KAPPA * P["eps"] * self.psibar_star.sum()
                - sig * np.sum(th_err * (theta - col(law.theta0)), axis=0)
                - sig * np.sum(psi_err * (psi - col(P["psi0"].ravel())), axis=0))

    def envelope(self, t, V0):
        """``V(0) e^{-ct} + lambda/c (1 - e^{-ct})``: the bound on V(t)."""
        decay = np.exp(-self.c * np.asarray(t, float))
        return V0 * decay + self.lam / self.c * (1.0 - decay)


def uub_bound(ctrl, f, G, lower, upper, params=None, num=None):
    """theta*, psi*, lambda, c and mu of a controller on a known truth.

    Every adaptation rate (networks and psi) must be > 0, since V divides
    by them, and sigma must be > 0 for c > 0.

    Parameters
    ----------
    ctrl : NeuralSMCController
    f, G : callable
        Truth of the full state.
    lower, upper : array_like, shape (n,)
        Domain Omega.
    params : dict, optional
        Overrides of the controller's params.

    Returns
    -------
    UUBBound
    """
    _check_ctrl(ctrl)
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict of overrides; received "
                        f"{type(params).__name__}")
    law = ctrl.law
    P = law.parse_params({**ctrl.params, **(params or {})})
    rates = P["rate_theta"]
    gpsi = P["gamma_psi"]
    if np.any(rates <= 0) or np.any(gpsi <= 0) or P["sigma"] <= 0:
        raise ValueError("uub_bound: every rate, every gamma_psi and sigma must be > 0 "
                         "(V divides by the rates; c = min(2, sigma * rate) needs sigma > 0)")
    theta_star, psi_star = best_weights(ctrl, f, G, lower, upper, num=num)
    psibar = np.maximum(psi_star, P["psi0"])
    sigma = P["sigma"]
    lam = (KAPPA * P["eps"] * psibar.sum()
           + 0.5 * sigma * (np.sum((theta_star - law.theta0) ** 2)
                            + np.sum((psibar - P["psi0"]) ** 2)))
    c = min(2.0 * P["k"].min(), sigma * min(rates.min(), gpsi.min()))
    return UUBBound(ctrl=ctrl, theta_star=theta_star, psi_star=psi_star, psibar_star=psibar,
                    lam=float(lam), c=float(c), mu=float(np.sqrt(2 * lam / c)),
                    rates=rates, gamma_psi=gpsi)
