r"""Demo plants with literature defaults, in the style of ControlSystems.jl ``demo_systems``.

Two square control-affine plants ``xdot = f(x) + G(x) u``, each with a
function giving documented elementwise bounds on ``G`` over a stated domain
(the input of :func:`adaptive_nn_control.law.gains.find_pairing`):

- :func:`short_period_plant` / :func:`short_period_bounds`: a 2-state
  aircraft short-period model (angle of attack, pitch rate) with lift loss,
  a stall pitch-up break and two pitch effectors (elevator, canard) whose
  effectiveness falls off past the stall. Domain :data:`SHORT_PERIOD_DOMAIN`.
- :func:`rigid_body_plant` / :func:`rigid_body_bounds`: rigid-body angular
  rates (Euler's equations) with a full inertia matrix, torques as inputs.
  Domain :data:`RIGID_BODY_DOMAIN`.

Keyword arguments carry the literature defaults; bad values raise
:class:`ValueError` naming the argument.
"""

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import expit

from ..._checks import real_array, real_scalar
from ..affine import control_affine_plant

__all__ = [
    "RIGID_BODY_DOMAIN",
    "SHORT_PERIOD_DEFAULTS",
    "SHORT_PERIOD_DOMAIN",
    "WIE_INERTIA",
    "rigid_body_bounds",
    "rigid_body_plant",
    "short_period_bounds",
    "short_period_plant",
    "widen_bounds",
]


def _readonly(a):
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


#: Domain of :func:`short_period_plant`, ``(lower, upper)`` for
#: ``(alpha [rad], q [rad/s])``: alpha in [-0.2, 0.4] rad (about -11.5 to
#: 23 deg, through the stall at 0.25 rad), q in [-1, 1] rad/s.
SHORT_PERIOD_DOMAIN = (_readonly([-0.2, -1.0]), _readonly([0.4, 1.0]))

#: Domain of :func:`rigid_body_plant`, ``(lower, upper)`` for
#: ``(p, q, r)`` in rad/s: every body rate in [-1, 1] rad/s.
RIGID_BODY_DOMAIN = (_readonly([-1.0, -1.0, -1.0]), _readonly([1.0, 1.0, 1.0]))

#: Spacecraft inertia matrix [kg m^2] of Wie, Weiss and Arapostathis (1989),
#: with products of inertia; see :func:`rigid_body_plant`.
WIE_INERTIA = _readonly([[1200.0, 100.0, -200.0],
                         [100.0, 2200.0, 300.0],
                         [-200.0, 300.0, 3100.0]])


# -- validation helpers ------------------------------------------------------

def _finite(value, name):
    return real_scalar(value, name, "a finite number")


def _coeffs(value, name, size):
    c = real_array(value, name, f"{size} finite numbers")
    if c.shape != (size,) or not np.all(np.isfinite(c)):
        raise ValueError(f"{name}: expected {size} finite numbers; received {value!r}")
    return c


def _fraction(value, name):
    v = _finite(value, name)
    if not 0.0 <= v < 1.0:
        raise ValueError(f"{name}: expected 0 <= {name} < 1; received {value!r}")
    return v


def _check_margin(margin):
    return _fraction(margin, "margin")


def _check_domain(domain, n, name="domain"):
    try:
        lo, hi = domain
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected (lower, upper) arrays of length {n}; "
                         f"received {domain!r}") from None
    lo = real_array(lo, name, f"(lower, upper) arrays of length {n}").reshape(-1)
    hi = real_array(hi, name, f"(lower, upper) arrays of length {n}").reshape(-1)
    if lo.shape != (n,) or hi.shape != (n,):
        raise ValueError(f"{name}: expected (lower, upper) arrays of length {n}; "
                         f"received shapes {lo.shape} and {hi.shape}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise ValueError(f"{name}: expected finite lower < upper; received "
                         f"lower={lo.tolist()}, upper={hi.tolist()}")
    return lo, hi


def widen_bounds(gmin, gmax, margin):
    """Bounds that contain each entry's range ``[gmin, gmax]``, widened outwards.

    ``lower = gmin - m_lo |gmin|`` and ``upper = gmax + m_hi |gmax|``, with
    ``margin = m`` (both sides) or a pair ``(m_lo, m_hi)``: each side moves
    away from the range by its margin times its own magnitude, whatever the
    signs (so a negative entry's interval widens too, and a range that
    contains 0 keeps it inside).

    >>> L, U = widen_bounds(np.array([-2.0, 1.0]), np.array([-1.0, 3.0]), 0.5)
    >>> L.tolist(), U.tolist()
    ([-3.0, 0.5], [-0.5, 4.5])
    """
    m_lo, m_hi = (margin, margin) if np.ndim(margin) == 0 else margin
    gmin, gmax = np.asarray(gmin, dtype=float), np.asarray(gmax, dtype=float)
    return gmin - m_lo * np.abs(gmin), gmax + m_hi * np.abs(gmax)


# -- short-period aircraft model ---------------------------------------------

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


# -- rigid body ----------------------------------------------------------------

def _check_inertia(J):
    try:
        Jm = np.array(J, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"J: expected a 3 x 3 symmetric positive definite matrix; "
                         f"received {J!r}") from None
    if Jm.shape != (3, 3) or not np.all(np.isfinite(Jm)):
        raise ValueError(f"J: expected a finite 3 x 3 matrix; received shape {Jm.shape}")
    if not np.allclose(Jm, Jm.T, rtol=0.0, atol=1e-12 * np.max(np.abs(Jm))):
        raise ValueError(f"J: expected a symmetric matrix; received {Jm.tolist()}")
    Jm = 0.5 * (Jm + Jm.T)
    lam = np.linalg.eigvalsh(Jm)
    if lam[0] <= 0:
        raise ValueError(f"J: expected a positive definite matrix; its eigenvalues are "
                         f"{lam.tolist()}")
    # principal moments of a real rigid body obey the triangle inequality
    if lam[0] + lam[1] < lam[2] * (1 - 1e-12):
        raise ValueError(f"J: principal moments {lam.tolist()} violate the triangle "
                         "inequality J1 + J2 >= J3 of a rigid body")
    return Jm


def rigid_body_plant(J=WIE_INERTIA, *, name="rigid_body"):
    r"""Rigid-body angular rates with torque inputs (Euler's equations).

    .. math::
        \dot\omega = J^{-1}\left(-\omega \times J\omega + \tau\right), \qquad
        \tau = u,

    so ``f(omega) = -J^-1 (omega x J omega)`` (gyroscopic coupling, quadratic
    in omega) and ``G = J^-1``, constant. With ``u = 0`` the kinetic energy
    ``0.5 omega^T J omega`` and the body angular momentum magnitude
    ``|J omega|`` are conserved.

    Parameters
    ----------
    J : array_like, shape (3, 3)
        Inertia matrix about the centre of mass in body axes [kg m^2]:
        symmetric, positive definite, principal moments obeying the triangle
        inequality. Default :data:`WIE_INERTIA`,
        ``[[1200, 100, -200], [100, 2200, 300], [-200, 300, 3100]]``.
    name : str
        System name.

    Returns
    -------
    ControlAffinePlant
        States ``['p', 'q', 'r']`` (body rates, rad/s), inputs ``['u[0]',
        'u[1]', 'u[2]']`` (body torques, N m). ``truth`` holds ``f(omega)``,
        ``G(omega)``, ``kinetic_energy(omega)`` and
        ``angular_momentum(omega) = J omega``; ``omega`` may be shape (3,) or
        (3, N).

    Raises
    ------
    ValueError
        If ``J`` is not a valid inertia matrix (message names ``J``).

    Notes
    -----
    Equations: Wie, *Space Vehicle Dynamics and Control*, 2nd ed., AIAA,
    2008; Schaub and Junkins, *Analytical Mechanics of Space Systems*, AIAA.
    The default inertia, with products of inertia, is the spacecraft of
    Wie, Weiss and Arapostathis, "Quaternion feedback regulator for
    spacecraft eigenaxis rotations", *J. Guidance, Control, and Dynamics*
    12(3), 375-380, 1989 (a large spacecraft, not a small satellite).

    Check for the sliding-mode design: ``J^-1`` is diagonally dominant
    enough that :func:`rigid_body_bounds` passes
    :func:`~adaptive_nn_control.law.gains.find_pairing` with the identity
    pairing, Jacobi spectral radius about 0.21 for ``margin=0`` and 0.31
    for the default ``margin=0.2`` (it stays < 1 up to ``margin`` of about
    0.65). A J with large products of inertia relative to the spread of its
    moments may fail; check with ``find_pairing``.

    Examples
    --------
    >>> import numpy as np
    >>> plant = rigid_body_plant()
    >>> plant.state_labels, plant.nstates, plant.ninputs
    (['p', 'q', 'r'], 3, 3)
    >>> w = np.array([0.1, -0.2, 0.3])
    >>> bool(np.allclose(plant.G(0, w, {}) @ WIE_INERTIA, np.eye(3)))
    True
    """
    Jm = _check_inertia(J)
    Jinv = np.linalg.inv(Jm)
    Jinv = 0.5 * (Jinv + Jinv.T)

    body = _RigidBody(Jm, Jinv)
    truth = {"f": body.f, "G": body.G, "kinetic_energy": body.kinetic_energy,
             "angular_momentum": body.angular_momentum}
    return control_affine_plant(body.f, body.G, 3, states=["p", "q", "r"],
                                inputs=["u[0]", "u[1]", "u[2]"], name=name, truth=truth,
                                _compiled_rhs=("rigid_body_rhs",
                                               [*Jm.ravel(), *Jinv.ravel()]))


class _RigidBody:
    """Euler's equations of a body of inertia J (a class, not closures, so plants pickle)."""

    def __init__(self, Jm, Jinv):
        self.Jm, self.Jinv = Jm, Jinv

    def f(self, omega):
        w = np.asarray(omega, dtype=float)
        return -self.Jinv @ np.cross(w, self.Jm @ w, axis=0)

    def G(self, omega):
        return self.Jinv.copy()

    def kinetic_energy(self, omega):
        w = np.asarray(omega, dtype=float)
        return 0.5 * np.sum(w * (self.Jm @ w), axis=0)

    def angular_momentum(self, omega):
        return self.Jm @ np.asarray(omega, dtype=float)


def rigid_body_bounds(margin=0.2, J=WIE_INERTIA):
    """Elementwise bounds on ``G = J^-1`` of :func:`rigid_body_plant`.

    G is constant, so the bounds hold on any domain (in particular on
    :data:`RIGID_BODY_DOMAIN`). Each entry ``g`` of ``J^-1`` gets the
    interval ``[g - margin |g|, g + margin |g|]``: the margin stands for an
    inertia known only roughly. With ``margin=0`` the intervals are
    degenerate (the estimates are pinned to the truth).

    Parameters
    ----------
    margin : float
        Relative widening, ``0 <= margin < 1``; default 0.2.
    J : array_like, shape (3, 3)
        Inertia matrix, as for :func:`rigid_body_plant`.

    Returns
    -------
    G_lower, G_upper : ndarray, shape (3, 3)

    Raises
    ------
    ValueError
        On a bad ``margin`` or ``J``, naming it.

    Examples
    --------
    >>> from adaptive_nn_control.law.gains import find_pairing
    >>> L, U = rigid_body_bounds()
    >>> pairing, M, rho = find_pairing(L, U)
    >>> pairing, bool(rho < 1)
    ((0, 1, 2), True)
    """
    margin = _check_margin(margin)
    Jinv = np.linalg.inv(_check_inertia(J))
    Jinv = 0.5 * (Jinv + Jinv.T)
    return widen_bounds(Jinv, Jinv.copy(), margin)
