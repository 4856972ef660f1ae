"""Uniform ultimate boundedness as numbers: V(t), lambda and mu (29)-(30).

When the truth is known (the paper's example ships it), the best weights
theta* (8) and the bounds psi* (11) come from
:func:`~adaptive_nn_control.law.truth_fit.best_weights` (a least-squares
fit of the truth on the networks' bases over the domain, and the largest
remaining reconstruction error on a dense grid). Then

    V = 1/2 s^T s + sum_i |theta_i - theta*_i|^2 / (2 Gamma_i)
                  + sum_jm (psi_jm - psibar*_jm)^2 / (2 gamma_psi_jm)       (16)
    V' <= -c V + lambda,   c = min(2 min k, sigma * min(Gamma, gamma_psi))  (30)
    lambda = sum_jm kappa eps psibar*_jm
             + sigma/2 (sum_i |theta*_i - theta0_i|^2 + sum_jm |psibar*_jm - psi0_jm|^2)

so ``V(t) <= V(0) e^{-ct} + lambda/c (1 - e^{-ct})`` and ``|s(t)| <= sqrt(2 V(t))``;
eventually ``|s| <= mu = sqrt(2 lambda / c)``. This holds while the state
stays in the domain, G stays in its bounds, and the sliding term is the
paper-exact one.

Each network may leak with its own sigma_i (``Network(..., sigma=)``,
params ``<name>_sigma_<network>``); then ``c = min(2 min k, min_i sigma_i
Gamma_i, sigma min gamma_psi)`` and lambda sums ``sigma_i |theta*_i -
theta0_i|^2``.

Learning modifications. The leakage of (27)-(28) is ``-l_j sigma (theta -
theta0)``, with ``l_j = 1`` ('sigma', the paper's), ``|s_j|`` ('e') or 0
('none'). In every case the learning terms cancel in V' as in (25)-(26), and

    V' <= -s^T K s + kappa eps sum psibar*
          - sum_i l_j(i) sigma_i theta~_i (theta_i - theta0_i)
          - sum_jm l_j sigma psi~_jm (psi_jm - psi0_jm)                      (29)

(:meth:`LyapunovFunction.dissipation_bound`, from :func:`lyapunov_function`).

- 'sigma': with ``-theta~ (theta - theta0) <= -theta~^2 / 2 + (theta* -
  theta0)^2 / 2``, (29) gives ``V' <= -c V + lambda`` (30): the envelope
  above, and the ultimate bound mu (:func:`uub_bound`). Each weight also
  obeys ``d/dt (theta_v - theta0_v)^2 <= 2 Gamma |theta_v - theta0_v|
  (|xi_v s_j q_m| - sigma |theta_v - theta0_v|)``, so ``|theta_v -
  theta0_v|`` never exceeds its start or ``sup |xi_v s_j q_m| / sigma``.
- 'e': the same per-weight inequality has ``|s_j|`` as a factor,
  ``2 Gamma |s_j| |theta_v - theta0_v| (|xi_v q_m| - sigma |theta_v -
  theta0_v|)``, so ``|theta_v - theta0_v|`` never exceeds its start or
  ``sup |xi_v q_m| / sigma``, and psi likewise ``psi0 + sup |q_m| / sigma``:
  the weights are bounded whatever s does, and with them s is ultimately
  bounded through s' = -K s + (bounded terms). Unlike sigma-modification
  the leakage fades as s does, so at rest it does not pull the weights
  away from what they learned; but (29) has no constant c, so there is no
  exponential envelope.
- 'none': (29) reads ``V' <= -s^T K s + kappa eps sum psibar*``; V falls
  while ``|s|^2 > kappa eps sum psibar* / min k``, but inside that ball
  nothing stops the weights and psi from drifting (psi' >= 0 always), the
  parameter drift that the leakage exists to prevent.

The smooth variant (``sliding='smooth'``, not in the paper) replaces
``sgn(s_k)`` by ``tanh(s_k / delta)``; since ``|s| - s tanh(s / delta) <=
kappa delta``, inequality (23) then holds up to a residual in each row,

    r_j = kappa delta gbar_j sum_m a_jm |q_m|,   a = M^-1 (psi * |tanh(s q^T / eps)|),

with ``gbar_j`` the largest magnitude the paired entry ``g_{j,p(j)}`` can
take within its bounds and ``q = (1, u)`` the channels of the
certainty-equivalent control. The residual is not a constant of the
design: it grows with psi and |u|. :func:`smooth_residual` bounds its sum
along a trajectory (with ``|tanh| <= 1``), and ``uub_bound(...,
residual=r)`` adds it to lambda: an *a posteriori* bound for that run.

The theory page of the documentation (``docs/theory.md``, "The ultimate
bound (29)-(30)") states what these numbers mean and where they hold.
"""

from dataclasses import dataclass

import numpy as np

from .._checks import real_array, real_scalar

from .gains import KAPPA
from .truth_fit import _check_ctrl, best_weights

__all__ = ["LyapunovFunction", "UUBBound", "lyapunov_function", "uub_bound", "smooth_residual"]


@dataclass
class LyapunovFunction:
    """The Lyapunov function (16) of one controller on one truth model, and the bound (29) on V'.

    Holds for every learning modification; :func:`lyapunov_function` makes
    it. With sigma-modification :func:`uub_bound` adds the envelope (30)
    (:class:`UUBBound`).

    Attributes
    ----------
    theta_star, psi_star, psibar_star
        Best weights, reconstruction bounds and ``max(psi*, psi0)`` (12).
    residual : float
        The smooth variant's residual (0 for the paper-exact law).
    """

    ctrl: object
    theta_star: np.ndarray
    psi_star: np.ndarray
    psibar_star: np.ndarray
    rates: np.ndarray
    gamma_psi: np.ndarray
    residual: float = 0.0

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

        ``-s^T K s + kappa eps sum psibar* - sum_i l_j(i) sigma_i theta~_i
        (theta_i - theta0_i) - sum_jm l_j sigma psi~_jm (psi_jm - psi0_jm)``
        (plus the smooth variant's residual), before the squares are
        completed, so ``V(t) - V(0) <= integral of this`` is a sharp check
        of the law. ``sigma_i`` is the leakage of weight i's network; the
        modification sets ``l_j``: 1 for 'sigma', ``|s_j|`` for 'e', 0 for
        'none' (the learning terms cancel exactly, (25)-(26), and what is
        left is the leakage). For a run with the adaptation switch at 1.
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
        leak = {"sigma": np.ones_like(s), "e": np.abs(s), "none": np.zeros_like(s)}[
            law.modification]                                    # l_j, (n,) or (n, T)
        rows = np.repeat([d["row"] for d in law.networks],
                         [d["theta"].stop - d["theta"].start for d in law.networks]).astype(int)
        leak_theta = leak[rows] * col(P["sigma_theta"])
        leak_psi = np.repeat(leak, law.n + 1, axis=0) * P["sigma"]
        k = P["k"] if s.ndim == 1 else P["k"][:, None]
        return (-np.sum(k * s * s, axis=0) + KAPPA * P["eps"] * self.psibar_star.sum()
                + self.residual
                - np.sum(leak_theta * th_err * (theta - col(law.theta0)), axis=0)
                - np.sum(leak_psi * psi_err * (psi - col(P["psi0"].ravel())), axis=0))


@dataclass
class UUBBound(LyapunovFunction):
    """The Lyapunov bound (29)-(30) of one controller on one truth model (sigma-modification).

    Attributes
    ----------
    lam, c, mu : float
        lambda and c of (30), and ``mu = sqrt(2 lambda / c)``.

    and those of :class:`LyapunovFunction`.
    """

    lam: float = 0.0
    c: float = 1.0
    mu: float = 0.0

    def envelope(self, t, V0):
        """``V(0) e^{-ct} + lambda/c (1 - e^{-ct})``: the bound on V(t)."""
        decay = np.exp(-self.c * np.asarray(t, float))
        return V0 * decay + self.lam / self.c * (1.0 - decay)


def smooth_residual(ctrl, psi, u_ce, params=None):
    """The largest total residual ``sum_j r_j`` of the smooth variant over samples of a run.

    Parameters
    ----------
    ctrl : NeuralSMCController
        With ``sliding='smooth'``.
    psi : array_like, shape (n * (n + 1), T) or (n, n + 1, T)
        The adaptive bounds along the run (``ctrl.psi(xc)`` of its states).
    u_ce : array_like, shape (n, T)
        The certainty-equivalent control along the run (the ``u_ce[k]``
        outputs of a controller built with ``diagnostics=True``).
    params : dict, optional
        Overrides of the controller's params (``delta``).

    Returns
    -------
    float
        ``max_t kappa delta sum_j gbar_j sum_m (M^-1 psi(t))_jm |q_m(t)|``,
        an upper bound of the residual along the samples (``|tanh| <= 1``).
    """
    _check_ctrl(ctrl)
    law = ctrl.law
    if law.sliding != "smooth":
        raise ValueError(f"ctrl: expected a controller with sliding='smooth'; received one "
                         f"with sliding={law.sliding!r} (the paper-exact law has no residual)")
    n = law.n
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict of overrides; received "
                        f"{type(params).__name__}")
    P = law.parse_params({**ctrl.params, **(params or {})})
    u = real_array(u_ce, "u_ce", f"finite values of shape ({n}, T)", finite=True)
    if u.ndim == 1:
        u = u[:, None]
    if u.ndim != 2 or u.shape[0] != n or u.shape[1] == 0:
        raise ValueError(f"u_ce: expected finite values of shape ({n}, T), T >= 1; received "
                         f"shape {np.shape(u_ce)}")
    what = f"finite values of shape ({n * (n + 1)}, {u.shape[1]}) matching u_ce"
    ps = real_array(psi, "psi", what, finite=True)
    if ps.size != n * (n + 1) * u.shape[1] or ps.ndim not in (2, 3) or \
            ps.shape[-1] != u.shape[1]:
        raise ValueError(f"psi: expected {what}; received shape {ps.shape}")
    ps = ps.reshape(n, n + 1, -1)
    q = np.abs(np.vstack([np.ones((1, u.shape[1])), u]))             # |q_m(t)|
    a = np.einsum("kj,jmt->kmt", law.Minv, np.maximum(ps, 0.0))      # M^-1 psi, |tanh| <= 1
    b = np.einsum("kmt,mt->kt", a, q)                                # sum_m a_km |q_m|
    rows = np.arange(n)
    paired = (law.G_lower[rows, law.pairing], law.G_upper[rows, law.pairing])
    gbar = np.maximum(np.abs(paired[0]), np.abs(paired[1]))
    return float(np.max(KAPPA * P["delta"] * gbar @ b))


def _lyapunov_parts(ctrl, f, G, lower, upper, params, num, residual):
    """The checks both :func:`lyapunov_function` and :func:`uub_bound` make, and theta*, psi*."""
    _check_ctrl(ctrl)
    sliding = ctrl.law.sliding
    if sliding == "off":
        raise ValueError("ctrl: its sliding term is off, so no ultimate bound holds (the "
                         "Lyapunov argument needs (23))")
    if sliding == "smooth" and residual is None:
        raise ValueError("residual: the smooth variant's bound needs the residual of its "
                         "tanh switching; pass residual=smooth_residual(ctrl, psi, u_ce) "
                         "of a run")
    if sliding == "exact" and residual is not None:
        raise ValueError(f"residual: the paper-exact law has no residual; received "
                         f"{residual!r}")
    residual = 0.0 if residual is None else real_scalar(residual, "residual",
                                                        "a finite number >= 0", low=0.0)
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict of overrides; received "
                        f"{type(params).__name__}")
    law = ctrl.law
    P = law.parse_params({**ctrl.params, **(params or {})})
    if np.any(P["rate_theta"] <= 0) or np.any(P["gamma_psi"] <= 0):
        raise ValueError("params: every rate and every gamma_psi must be > 0 (V divides by "
                         "the rates)")
    theta_star, psi_star = best_weights(ctrl, f, G, lower, upper, num=num)
    psibar = np.maximum(psi_star, P["psi0"])
    return P, residual, theta_star, psi_star, psibar


def lyapunov_function(ctrl, f, G, lower, upper, params=None, num=None, residual=None):
    """V (16) and the bound (29) on V' of a controller on a known truth, for any modification.

    With sigma-modification (29) gives the exponential envelope (30), which
    :func:`uub_bound` computes. With e-modification the leakage is scaled
    by ``|s_j|``: V' < 0 wherever ``|s|`` or the weight errors are large, so the
    trajectories are ultimately bounded, but V' <= -c V + lambda holds with
    no constant c. With no modification (29) reads ``V' <= -s^T K s +
    kappa eps sum psibar*``: s is driven into a ball, but nothing bounds the
    weights when it is there (they can drift). Arguments as for
    :func:`uub_bound`.

    Returns
    -------
    LyapunovFunction
    """
    P, residual, theta_star, psi_star, psibar = _lyapunov_parts(
        ctrl, f, G, lower, upper, params, num, residual)
    return LyapunovFunction(ctrl=ctrl, theta_star=theta_star, psi_star=psi_star,
                            psibar_star=psibar, rates=P["rate_theta"],
                            gamma_psi=P["gamma_psi"], residual=residual)


def uub_bound(ctrl, f, G, lower, upper, params=None, num=None, residual=None):
    """theta*, psi*, lambda, c and mu of a controller on a known truth.

    For the continuous law only (``dt = 0``): a sampled-data controller's
    forward-Euler updates are not covered by the argument, so it is refused.
    Every adaptation rate (networks and psi) must be > 0, since V divides
    by them, and every leakage (each network's sigma and psi's) must be > 0
    for c > 0, with sigma-modification (the envelope (30) is its result;
    see :func:`lyapunov_function` for 'e' and 'none'), in continuous time
    (a sampled-data controller, ``dt > 0``, is refused). The sliding term must
    be the paper-exact one, or the smooth variant with its ``residual``
    (from :func:`smooth_residual` of a run), which is added to lambda. With
    per-network leakages ``sigma_i``::

        c = min(2 min k, min_i sigma_i Gamma_i, sigma min gamma_psi)
        lambda = kappa eps sum psibar* + residual
                 + 1/2 (sum_i sigma_i |theta*_i - theta0_i|^2 + sigma sum |psibar* - psi0|^2)

    Parameters
    ----------
    ctrl : NeuralSMCController
    f, G : callable
        Truth of the full state.
    lower, upper : array_like, shape (n,)
        Domain Omega.
    params : dict, optional
        Overrides of the controller's params.
    residual : float, optional
        For ``sliding='smooth'`` (required there, refused otherwise): the
        bound on the residual, e.g. ``smooth_residual(ctrl, psi, u_ce)``.

    Returns
    -------
    UUBBound
    """
    _check_ctrl(ctrl)
    law = ctrl.law
    if ctrl.dt:
        raise ValueError(f"ctrl: expected a continuous-time controller (dt = 0); received "
                         f"{ctrl.name!r} sampled at dt = {ctrl.dt!r} s (the envelope (30) is "
                         "the continuous law's; a sampled-data loop has no such bound: take "
                         "it of the same controller built with dt=0)")
    if law.modification != "sigma":
        raise ValueError(f"ctrl: its modification is {law.modification!r}; the envelope (30) "
                         "is sigma-modification's (lyapunov_function gives V and (29) for "
                         "every modification)")
    P, residual, theta_star, psi_star, psibar = _lyapunov_parts(
        ctrl, f, G, lower, upper, params, num, residual)
    rates, gpsi, sig_theta, sigma = P["rate_theta"], P["gamma_psi"], P["sigma_theta"], P["sigma"]
    if sigma <= 0 or np.any(sig_theta <= 0):
        raise ValueError("params: sigma and every network's sigma must be > 0 (c = min(2 k, "
                         "sigma rate) needs leakage everywhere)")
    lam = (KAPPA * P["eps"] * psibar.sum() + residual
           + 0.5 * (np.sum(sig_theta * (theta_star - law.theta0) ** 2)
                    + sigma * np.sum((psibar - P["psi0"]) ** 2)))
    c = min(2.0 * P["k"].min(), float(np.min(sig_theta * rates)) if rates.size else np.inf,
            sigma * gpsi.min())
    return UUBBound(ctrl=ctrl, theta_star=theta_star, psi_star=psi_star, psibar_star=psibar,
                    lam=float(lam), c=float(c), mu=float(np.sqrt(2 * lam / c)),
                    rates=rates, gamma_psi=gpsi, residual=residual)
