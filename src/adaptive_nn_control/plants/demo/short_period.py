"""The aircraft short-period plant: angle of attack and pitch rate, two pitch effectors.

:func:`short_period_plant` (lift loss, a stall pitch-up break, elevator and
canard whose effectiveness falls off past the stall) and
:func:`short_period_bounds` (documented elementwise bounds on G over
:data:`SHORT_PERIOD_DOMAIN`, the input of
:func:`~adaptive_nn_control.law.gains.find_pairing`).
"""

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import expit

from ..affine import control_affine_plant
from ..margins import widen_bounds
from ._common import _check_domain, _check_margin, _coeffs, _finite, _fraction, _readonly

__all__ = ["SHORT_PERIOD_DEFAULTS", "SHORT_PERIOD_DOMAIN", "short_period_bounds",
           "short_period_plant"]


#: Domain of :func:`short_period_plant`, ``(lower, upper)`` for
#: ``(alpha [rad], q [rad/s])``: alpha in [-0.2, 0.4] rad (about -11.5 to
#: 23 deg, through the stall at 0.25 rad), q in [-1, 1] rad/s.
SHORT_PERIOD_DOMAIN = (_readonly([-0.2, -1.0]), _readonly([0.4, 1.0]))


#: Defaults of :func:`short_period_plant` (see its docstring for sources).
SHORT_PERIOD_DEFAULTS = {
    "Z_coeffs": (-0.877, 0.47, 3.846),
    "M_coeffs": (-0.396, -4.208, -0.47),
    "Mq": -0.881,
    "alpha_stall": 0.25,
    "stall_width": 0.025,
    "pitch_up": 12.0,
    "elevator_Z": (-0.215, 0.28),
    "elevator_M": (-20.967, 6.265),
    "elevator_loss": 0.3,
    "canard_Z": -0.5,
    "canard_M": 3.0,
    "canard_loss": 0.2,
}


def _short_period_model(Z_coeffs, M_coeffs, Mq, alpha_stall, stall_width, pitch_up,
                        elevator_Z, elevator_M, elevator_loss, canard_Z, canard_M,
                        canard_loss):
    """Validate the keywords; return the model (:class:`_ShortPeriodModel`)."""
    z = _coeffs(Z_coeffs, "Z_coeffs", 3)
    m = _coeffs(M_coeffs, "M_coeffs", 3)
    Mq = _finite(Mq, "Mq")
    a_s = _finite(alpha_stall, "alpha_stall")
    w = _finite(stall_width, "stall_width")
    if w <= 0:
        raise ValueError(f"stall_width: expected a number > 0; received {stall_width!r}")
    k_pu = _finite(pitch_up, "pitch_up")
    if k_pu < 0:
        raise ValueError(f"pitch_up: expected a number >= 0; received {pitch_up!r}")
    ez = _coeffs(elevator_Z, "elevator_Z", 2)
    em = _coeffs(elevator_M, "elevator_M", 2)
    e_loss = _fraction(elevator_loss, "elevator_loss")
    cz = _finite(canard_Z, "canard_Z")
    cm = _finite(canard_M, "canard_M")
    c_loss = _fraction(canard_loss, "canard_loss")

    return _ShortPeriodModel(z, m, Mq, a_s, w, k_pu, ez, em, e_loss, cz, cm, c_loss)


def _A(alpha):
    return np.asarray(alpha, dtype=float)


class _ShortPeriodModel:
    """The short-period model's functions of alpha (vectorized), f(x) and G(x).

    A class holding its constants, not closures, so that the plant pickles.
    """

    def __init__(self, z, m, Mq, a_s, w, k_pu, ez, em, e_loss, cz, cm, c_loss):
        self.z, self.m, self.Mq_coeff, self.a_s, self.w, self.k_pu = z, m, Mq, a_s, w, k_pu
        self.ez, self.em, self.e_loss, self.cz, self.cm, self.c_loss = (ez, em, e_loss, cz,
                                                                        cm, c_loss)
        self.hinge0 = w * np.logaddexp(0.0, -a_s / w)
        # the same model for the compiled right-hand side (plants/compiled.py)
        self.constants = [*z, *m, Mq, a_s, w, k_pu, self.hinge0, *ez, *em, e_loss, cz, cm,
                          c_loss]

    def truth(self):
        """The named truth functions of the plant."""
        return {"Z": self.Z, "M": self.M, "Mq": self.Mq, "g00": self.g00, "g01": self.g01,
                "g10": self.g10, "g11": self.g11}

    def stall(self, alpha):                 # smooth step 0 -> 1 around alpha_stall
        return expit((_A(alpha) - self.a_s) / self.w)

    def hinge(self, alpha):                 # smooth max(0, alpha - alpha_stall), 0 at alpha = 0
        return self.w * np.logaddexp(0.0, (_A(alpha) - self.a_s) / self.w) - self.hinge0

    def Z(self, alpha):
        a, z = _A(alpha), self.z
        return z[0] * a + z[1] * a ** 2 + z[2] * a ** 3

    def M(self, alpha):
        a, m = _A(alpha), self.m
        return m[0] * a + m[1] * a ** 2 + m[2] * a ** 3 + self.k_pu * self.hinge(a)

    def Mq(self, q):
        return self.Mq_coeff * _A(q)

    def eta_e(self, alpha):
        return 1.0 - self.e_loss * self.stall(alpha)

    def eta_c(self, alpha):
        return 1.0 - self.c_loss * self.stall(alpha)

    def g00(self, alpha):
        return (self.ez[0] + self.ez[1] * _A(alpha) ** 2) * self.eta_e(alpha)

    def g01(self, alpha):
        return self.cz * self.eta_c(alpha)

    def g10(self, alpha):
        return (self.em[0] + self.em[1] * _A(alpha) ** 2) * self.eta_e(alpha)

    def g11(self, alpha):
        return self.cm * self.eta_c(alpha)

    def f(self, x):
        alpha, q = x[0], x[1]
        return np.array([q + self.Z(alpha), self.M(alpha) + self.Mq(q)], dtype=float)

    def G(self, x):
        alpha = x[0]
        return np.array([[self.g00(alpha), self.g01(alpha)],
                         [self.g10(alpha), self.g11(alpha)]], dtype=float)


def short_period_plant(*, Z_coeffs=SHORT_PERIOD_DEFAULTS["Z_coeffs"],
                       M_coeffs=SHORT_PERIOD_DEFAULTS["M_coeffs"],
                       Mq=SHORT_PERIOD_DEFAULTS["Mq"],
                       alpha_stall=SHORT_PERIOD_DEFAULTS["alpha_stall"],
                       stall_width=SHORT_PERIOD_DEFAULTS["stall_width"],
                       pitch_up=SHORT_PERIOD_DEFAULTS["pitch_up"],
                       elevator_Z=SHORT_PERIOD_DEFAULTS["elevator_Z"],
                       elevator_M=SHORT_PERIOD_DEFAULTS["elevator_M"],
                       elevator_loss=SHORT_PERIOD_DEFAULTS["elevator_loss"],
                       canard_Z=SHORT_PERIOD_DEFAULTS["canard_Z"],
                       canard_M=SHORT_PERIOD_DEFAULTS["canard_M"],
                       canard_loss=SHORT_PERIOD_DEFAULTS["canard_loss"],
                       name="short_period"):
    r"""Nonlinear aircraft short-period model with elevator and canard.

    .. math::
        \dot\alpha = q + Z(\alpha) + g_{00}(\alpha) u_0 + g_{01}(\alpha) u_1 \\
        \dot q = M(\alpha) + M_q q + g_{10}(\alpha) u_0 + g_{11}(\alpha) u_1

    with, writing :math:`\sigma(\alpha) = 1/(1 + e^{-(\alpha - \alpha_s)/w})`
    (smooth stall step) and :math:`h(\alpha) = w \log(1 + e^{(\alpha -
    \alpha_s)/w}) - w \log(1 + e^{-\alpha_s/w})` (smooth hinge, ``h(0) = 0``):

    - lift: :math:`Z(\alpha) = z_1 \alpha + z_2 \alpha^2 + z_3 \alpha^3`;
    - pitching moment: :math:`M(\alpha) = m_1 \alpha + m_2 \alpha^2 + m_3
      \alpha^3 + k_{pu} h(\alpha)`, a break to pitch-up (statically
      unstable, :math:`dM/d\alpha > 0`) past :math:`\alpha_s`;
    - elevator ``u[0]`` (rad): :math:`g_{00} = (e_{z0} + e_{z2}\alpha^2)
      \eta_e`, :math:`g_{10} = (e_{m0} + e_{m2}\alpha^2)\eta_e`, with
      :math:`\eta_e = 1 - \ell_e \sigma(\alpha)`;
    - canard ``u[1]`` (rad): :math:`g_{01} = c_z \eta_c`, :math:`g_{11} =
      c_m \eta_c`, :math:`\eta_c = 1 - \ell_c \sigma(\alpha)`.

    Sign convention: positive deflection is trailing edge down, adding lift
    (so ``alpha`` falls: ``g00, g01 < 0``); the aft elevator then pitches the
    nose down (``g10 < 0``), the forward canard up (``g11 > 0``). The two
    effectors thus have very different force-to-moment ratios, which is what
    makes G robustly invertible: the M-matrix condition holds with the
    pairing ``(1, 0)`` (canard drives the ``alpha`` row, elevator the ``q``
    row); see :func:`short_period_bounds`.

    Parameters
    ----------
    Z_coeffs : (z1, z2, z3)
        Lift terms of the alpha equation [1/s]; default (-0.877, 0.47, 3.846).
    M_coeffs : (m1, m2, m3)
        Static pitching-moment polynomial [1/s^2]; default (-0.396, -4.208, -0.47).
    Mq : float
        Pitch damping [1/s]; default -0.881.
    alpha_stall : float
        Stall angle of attack [rad]; default 0.25 (about 14 deg).
    stall_width : float
        Width of the smooth stall break [rad], > 0; default 0.025.
    pitch_up : float
        Pitch-up moment slope added past the stall [1/s^2 per rad], >= 0;
        default 12.0.
    elevator_Z, elevator_M : (c0, c2)
        Elevator effectiveness ``c0 + c2 alpha^2`` in the alpha and q
        equations; defaults (-0.215, 0.28) [1/s] and (-20.967, 6.265) [1/s^2].
    elevator_loss : float
        Fraction of elevator effectiveness lost past the stall, in [0, 1);
        default 0.3.
    canard_Z, canard_M : float
        Canard effectiveness in the alpha [1/s] and q [1/s^2] equations;
        defaults -0.5 and 3.0.
    canard_loss : float
        Fraction of canard effectiveness lost past the stall, in [0, 1);
        default 0.2.
    name : str
        System name.

    Returns
    -------
    ControlAffinePlant
        States ``['alpha', 'q']``, inputs ``['u[0]', 'u[1]']`` (elevator,
        canard). ``truth`` holds vectorized functions ``Z(alpha)``,
        ``M(alpha)``, ``Mq(q) = Mq * q`` and the entries ``g00, g01, g10,
        g11`` of G (``gjk = G[j, k]``), each of alpha.

    Raises
    ------
    ValueError
        On a non-finite or out-of-range keyword, naming it.

    Notes
    -----
    Structure: the classical two-state short-period approximation (constant
    airspeed, level flight), e.g. Stevens, Lewis and Johnson, *Aircraft
    Control and Simulation*, 3rd ed., Wiley, 2016, and Nelson, *Flight
    Stability and Automatic Control*, 2nd ed., McGraw-Hill, 1998.

    Data: ``Z_coeffs``, ``M_coeffs``, ``Mq``, ``elevator_Z`` and
    ``elevator_M`` are the alpha-only and the input-affine elevator terms of
    the cubic F-8 Crusader model of Garrard and Jordan, "Design of nonlinear
    automatic flight control systems", *Automatica* 13(5), 497-505, 1977
    (its cubic alpha term is the lift loss: ``Z`` has its minimum, the
    maximum of lift, near alpha = 0.24 rad). We drop that model's alpha*q
    and alpha^2*q terms, its gravity term in pitch angle (a third state) and
    its terms of second and third order in the elevator, so that the plant
    is control-affine in two states.

    Illustrative choices, not data: the pitch-up break (``alpha_stall``,
    ``stall_width``, ``pitch_up``), the elevator loss past the stall
    (``elevator_loss``), the whole canard (``canard_Z``, ``canard_M``,
    ``canard_loss``) and :data:`SHORT_PERIOD_DOMAIN`. The polynomial fits
    are not claimed to be accurate over the whole domain; this is a
    benchmark with realistic magnitudes and a genuinely nonlinear f, not a
    simulation-grade aircraft.

    Examples
    --------
    >>> plant = short_period_plant()
    >>> plant.state_labels, plant.input_labels
    (['alpha', 'q'], ['u[0]', 'u[1]'])
    >>> bool(plant.truth['M'](0.4) > 0 > plant.truth['M'](0.2))   # pitch-up past stall
    True
    """
    model = _short_period_model(Z_coeffs, M_coeffs, Mq, alpha_stall, stall_width, pitch_up,
                                elevator_Z, elevator_M, elevator_loss, canard_Z, canard_M,
                                canard_loss)
    return control_affine_plant(model.f, model.G, 2, states=["alpha", "q"],
                                inputs=["u[0]", "u[1]"], name=name, truth=model.truth(),
                                _compiled_rhs=("short_period_rhs", model.constants))


def short_period_bounds(margin=0.2, domain=SHORT_PERIOD_DOMAIN, **kwargs):
    """Elementwise bounds on G of :func:`short_period_plant` over a domain.

    G depends on alpha only. Each entry's range over alpha in the domain
    (a dense grid, its extreme points refined by a bounded scalar search)
    is widened outwards by a relative margin: ``lower = min - margin |min|``,
    ``upper = max + margin |max|``. Every entry keeps its sign on the
    default domain, so the paired intervals stay away from zero.

    With the defaults, :func:`~adaptive_nn_control.law.gains.find_pairing`
    picks the pairing ``(1, 0)`` (canard -> alpha row, elevator -> q row)
    with a Jacobi spectral radius of about 0.51 (about 0.34 with
    ``margin=0``; it stays < 1 up to ``margin`` of about 0.49).

    Parameters
    ----------
    margin : float
        Relative widening, ``0 <= margin < 1``; default 0.2.
    domain : (lower, upper)
        Bounds of ``(alpha, q)``; default :data:`SHORT_PERIOD_DOMAIN`.
    **kwargs
        Plant keywords, as for :func:`short_period_plant` (except ``name``).

    Returns
    -------
    G_lower, G_upper : ndarray, shape (2, 2)

    Raises
    ------
    ValueError
        On a bad ``margin``, ``domain`` or plant keyword, naming it.

    Examples
    --------
    >>> from adaptive_nn_control.law.gains import find_pairing
    >>> L, U = short_period_bounds()
    >>> pairing, M, rho = find_pairing(L, U)
    >>> pairing, bool(rho < 1)
    ((1, 0), True)
    """
    margin = _check_margin(margin)
    lo, hi = _check_domain(domain, 2)
    unknown = set(kwargs) - set(SHORT_PERIOD_DEFAULTS)
    if unknown:
        raise TypeError(f"short_period_bounds: unexpected keyword(s) {sorted(unknown)}")
    params = {**SHORT_PERIOD_DEFAULTS, **kwargs}
    truth = _short_period_model(**params).truth()
    alphas = np.linspace(lo[0], hi[0], 2001)
    gmin, gmax = np.empty((2, 2)), np.empty((2, 2))
    for j in range(2):
        for k in range(2):
            g = truth[f"g{j}{k}"]
            gmin[j, k] = _refined_extremum(g, alphas, +1.0)
            gmax[j, k] = _refined_extremum(g, alphas, -1.0)
    return widen_bounds(gmin, gmax, margin)


def _refined_extremum(g, grid, sign):
    """min (sign = +1) or max (sign = -1) of a smooth g(alpha) over the grid's span.

    The best grid point is refined by a bounded scalar search between its
    neighbours, so the result does not depend on the grid spacing.
    """
    vals = sign * g(grid)
    i = int(np.argmin(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = minimize_scalar(lambda s: sign * float(g(s)), bounds=(a, b), method="bounded",
                          options={"xatol": 1e-13})
    return sign * min(vals[i], res.fun)
