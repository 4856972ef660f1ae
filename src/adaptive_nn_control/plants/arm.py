r"""A planar two-link arm: a mechanical plant ``M(q) qddot + C(q, qdot) qdot + g(q) = tau``.

The model is the standard two-link planar revolute arm of Spong, Hutchinson
and Vidyasagar, *Robot Modeling and Control* (Wiley, 2006), section 7.4
(the two-link planar elbow manipulator), written with the usual lumped
parameters (the form of Slotine and Li, *Applied Nonlinear Control*,
Prentice Hall, 1991, section 9.1):

.. math::
    M(q) = \begin{bmatrix} a + 2 b \cos q_2 & c + b \cos q_2 \\
                           c + b \cos q_2 & c \end{bmatrix}, \qquad
    C(q, \dot q) \dot q = b \sin q_2 \begin{bmatrix}
        -2 \dot q_1 \dot q_2 - \dot q_2^2 \\ \dot q_1^2 \end{bmatrix},

    g(q) = g_0 \begin{bmatrix} d_1 \cos q_1 + d_2 \cos(q_1 + q_2) \\
                               d_2 \cos(q_1 + q_2) \end{bmatrix},

with ``a = I_1 + I_2 + m_1 l_{c1}^2 + m_2 (l_1^2 + l_{c2}^2)``, ``b = m_2
l_1 l_{c2}``, ``c = I_2 + m_2 l_{c2}^2``, ``d_1 = m_1 l_{c1} + m_2 l_1``,
``d_2 = m_2 l_{c2}`` and ``q_1`` measured from the horizontal. The defaults
(:data:`TWO_LINK_ARM`) are two uniform rods of 1 kg and 1 m (``I_i = m_i
l_i^2 / 12``, ``l_{ci} = l_i / 2``): ``a = 5/3``, ``b = 1/2``, ``c = 1/3``,
``d_1 = 3/2``, ``d_2 = 1/2``, moving in a vertical plane (``g_0 = 9.81``;
0 for a horizontal plane), with optional viscous joint friction.

In the form of the toolbox, ``qddot = f(q, qdot) + G(q) tau`` with ``G =
M^-1`` and ``f = -M^-1 (C qdot + g + F_v qdot)``. Elementwise bounds on
``M^-1`` over the elbow's range fail the M-matrix condition (its
off-diagonal entries are as large as its diagonal ones), so the arm is
driven through a nominal inertia model: ``tau = M_hat(q) v`` with ``M_hat``
of the same structure and parameters ``(a, b, c) (1 + error)``, and the
plant the controller sees is ``G' = M^-1 M_hat``, close to the identity
(:func:`two_link_arm` with ``model_error``; :func:`two_link_arm_bounds`).
"""

from types import MappingProxyType

import numpy as np

from .._checks import real_array, real_scalar
from ._portable import Portable
from .margins import widen_bounds
from .mechanical import mechanical_plant

__all__ = ["TWO_LINK_ARM", "TWO_LINK_ARM_DOMAIN", "arm_inertia", "two_link_arm",
           "two_link_arm_G", "two_link_arm_bounds"]

#: The default parameters of :func:`two_link_arm`: two uniform rods of 1 kg
#: and 1 m in a vertical plane, no friction.
TWO_LINK_ARM = MappingProxyType({"a": 5.0 / 3.0, "b": 0.5, "c": 1.0 / 3.0, "d1": 1.5,
                                 "d2": 0.5, "g": 9.81, "friction": 0.0})      # read-only

#: The box of :func:`two_link_arm_bounds` by default, ``(lower, upper)`` for
#: ``(q1, q2, qdot1, qdot2)``: the shoulder anywhere in [-pi, pi], the elbow
#: in [0.3, 2.8] rad (bent one way, away from the stretched-out singular
#: configuration of the Jacobian; the inertia matrix is regular everywhere),
#: rates within 3 rad/s.
TWO_LINK_ARM_DOMAIN = (np.array([-np.pi, 0.3, -3.0, -3.0]), np.array([np.pi, 2.8, 3.0, 3.0]))
for _a in TWO_LINK_ARM_DOMAIN:
    _a.flags.writeable = False

#: The largest grid over q2 :func:`two_link_arm_bounds` takes (as ``bounds_report``'s).
_MAX_POINTS = 1_000_000


def _params(kwargs, name="two_link_arm"):
    unknown = set(kwargs) - set(TWO_LINK_ARM)
    if unknown:
        raise TypeError(f"{name}: unexpected keyword(s) {sorted(unknown)}; known: "
                        f"{sorted(TWO_LINK_ARM)}")
    p = {**TWO_LINK_ARM, **kwargs}
    for key, val in p.items():
        p[key] = real_scalar(val, key, finite=True)
    for key in ("a", "b", "c"):
        if p[key] <= 0:
            raise ValueError(f"{key}: expected an inertia parameter > 0; received {p[key]!r}")
    if p["a"] * p["c"] <= p["b"] ** 2 + p["c"] ** 2:
        raise ValueError(f"a, b, c: expected a positive definite inertia matrix for every "
                         f"elbow angle (a c > b^2 + c^2); received a = {p['a']!r}, "
                         f"b = {p['b']!r}, c = {p['c']!r}")
    if p["friction"] < 0:
        raise ValueError(f"friction: expected a viscous coefficient >= 0; received "
                         f"{p['friction']!r}")
    return p


def _errors(model_error, argname="model_error"):
    """``(e_a, e_b, e_c)``: relative errors of the nominal model's a, b, c, each > -1."""
    e = real_array(model_error, argname, "three relative errors (e_a, e_b, e_c)")
    if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e <= -1.0):
        raise ValueError(f"{argname}: expected three finite relative errors > -1 of the "
                         f"model's (a, b, c), e.g. (0.1, -0.1, 0.1) for +10%, -10%, +10%; "
                         f"received {np.asarray(model_error).tolist()}")
    return e


def arm_inertia(q2, a, b, c):
    """The inertia matrix ``M(q)`` (it depends on the elbow angle q2 only), shape (2, 2)."""
    c2 = np.cos(q2)
    return np.array([[a + 2.0 * b * c2, c + b * c2], [c + b * c2, c]])


def two_link_arm_G(q2, model_error=(0.0, 0.0, 0.0), **params):
    """``G' = M(q2)^-1 M_hat(q2)``: the arm's input matrix seen through an inertia model.

    ``M_hat`` has the parameters ``(a (1 + e_a), b (1 + e_b), c (1 + e_c))``;
    ``params`` are the arm's, as for :func:`two_link_arm` (default
    :data:`TWO_LINK_ARM`). The identity when the model is exact.

    >>> bool(np.allclose(two_link_arm_G(1.0), np.eye(2)))
    True
    """
    return _seen_G(q2, _errors(model_error), _params(params, "two_link_arm_G"))


def _seen_G(q2, e, p):
    """:func:`two_link_arm_G` on checked errors and parameters."""
    return np.linalg.solve(arm_inertia(q2, p["a"], p["b"], p["c"]),
                           arm_inertia(q2, p["a"] * (1 + e[0]), p["b"] * (1 + e[1]),
                                       p["c"] * (1 + e[2])))


class _ArmDrift(Portable):
    """``f(x) = -M^-1 (C qdot + g + F_v qdot)``."""

    def __init__(self, p):
        self.p = dict(p)

    def __call__(self, x):
        p = self.p
        q1, q2, w1, w2 = x
        h = p["b"] * np.sin(q2)
        g12 = p["g"] * p["d2"] * np.cos(q1 + q2)
        rhs = np.array([h * (2.0 * w1 * w2 + w2 * w2) - p["g"] * p["d1"] * np.cos(q1) - g12
                        - p["friction"] * w1,
                        -h * w1 * w1 - g12 - p["friction"] * w2])
        return np.linalg.solve(arm_inertia(q2, p["a"], p["b"], p["c"]), rhs)


class _ArmInput(Portable):
    """``G(x) = M^-1``, or ``M^-1 M_hat`` through a nominal inertia model."""

    def __init__(self, p, model):
        self.p, self.model = dict(p), model

    def __call__(self, x):
        p = self.p
        M = arm_inertia(x[1], p["a"], p["b"], p["c"])
        if self.model is None:
            return np.linalg.inv(M)
        return np.linalg.solve(M, arm_inertia(x[1], *self.model))


def two_link_arm(model_error=None, *, name="arm", **params):
    """The two-link arm as a mechanical plant block, driven by torques or through ``M_hat``.

    Parameters
    ----------
    model_error : array_like (3,), optional
        None (default): the inputs are the joint torques ``tau[0]``,
        ``tau[1]``, and ``G = M(q)^-1``. Three relative errors ``(e_a, e_b,
        e_c)``: the inputs are ``v[0]``, ``v[1]`` and the torque is ``tau =
        M_hat(q) v``, ``M_hat`` the inertia matrix of the parameters ``(a
        (1 + e_a), b (1 + e_b), c (1 + e_c))``: a known input transform in
        front of the arm (the same as :func:`input_transform` with
        ``M_hat``), so that ``G = M^-1 M_hat``, the identity when the model
        is exact.
    name : str
    **params
        ``a``, ``b``, ``c``, ``d1``, ``d2``, ``g``, ``friction``: see the
        module's docstring and :data:`TWO_LINK_ARM`.

    Returns
    -------
    MechanicalPlant
        States ``q[0]``, ``q[1]``, ``qdot[0]``, ``qdot[1]``; compiled for the
        compiled engine.

    Examples
    --------
    At rest, stretched out horizontally, gravity pulls the arm down:

    >>> arm = two_link_arm()
    >>> arm.input_labels, arm.order
    (['tau[0]', 'tau[1]'], 2)
    >>> qddot = arm.dynamics(0.0, [0.0, 0.0, 0.0, 0.0], [0.0, 0.0])[2:]
    >>> bool(qddot[0] < 0)
    True

    With an exact inertia model, ``G`` is the identity:

    >>> arm = two_link_arm(model_error=(0.0, 0.0, 0.0))
    >>> np.allclose(arm.G(0.0, np.array([0.0, 1.0, 0.0, 0.0]), {}), np.eye(2))
    True
    """
    p = _params(params)
    if model_error is None:
        model, inputs = None, ["tau[0]", "tau[1]"]
    else:
        e = _errors(model_error)
        model = (p["a"] * (1 + e[0]), p["b"] * (1 + e[1]), p["c"] * (1 + e[2]))
        hat = {"a": model[0], "b": model[1], "c": model[2], "d1": 1.0, "d2": 1.0, "g": 0.0,
               "friction": 0.0}
        try:                                   # the nominal model must be an inertia matrix
            _params(hat, "model_error")
        except ValueError as exc:
            raise ValueError(f"model_error: expected errors that leave the nominal model an "
                             f"inertia matrix; received {e.tolist()}, for which {exc}") from None
        inputs = ["v[0]", "v[1]"]
    constants = [p[k] for k in ("a", "b", "c", "d1", "d2", "g", "friction")]
    constants += list(model) + [1.0] if model is not None else [0.0, 0.0, 0.0, 0.0]
    plant = mechanical_plant(_ArmDrift(p), _ArmInput(p, model), 2, inputs=inputs, name=name,
                             _compiled_rhs=("two_link_arm_rhs", np.array(constants)))
    plant.arm_params = dict(p)
    plant.model_error = None if model is None else tuple(float(v) for v in e)
    return plant


def two_link_arm_bounds(model_error=(0.0, 0.0, 0.0), margin=0.05, domain=None, points=251,
                        effectiveness=1.0, **params):
    """Elementwise bounds on ``G' = M^-1 M_hat`` of :func:`two_link_arm` over the elbow's range.

    ``G'`` depends on the elbow angle q2 only; each entry's range over q2 in
    the domain (a grid of ``points`` angles, its ends included) is taken
    over every model error given, then widened by ``margin`` (relative,
    outwards: :func:`~adaptive_nn_control.plants.margins.widen_bounds`).

    Parameters
    ----------
    model_error : array_like (3,) or (k, 3)
        One model error ``(e_a, e_b, e_c)`` or several (the bounds hold for
        each); ``None`` is not allowed (bounds on ``M^-1`` itself fail the
        M-matrix condition; see :func:`~adaptive_nn_control.bounds_report`).
    margin : float
        Relative widening, ``0 <= margin < 1``.
    domain : (lower, upper), optional
        A box of ``(q1, q2, qdot1, qdot2)``; only q2's range is used.
        Default :data:`TWO_LINK_ARM_DOMAIN`.
    points : int
        Grid size over q2 (>= 2).
    effectiveness : float or array_like
        Factors on the actuators' effectiveness the bounds must admit (``G'``
        times each), e.g. ``(0.7, 1.0)`` for a loss of up to 30%; default 1.

    Returns
    -------
    G_lower, G_upper : ndarray, shape (2, 2)
    """
    p = _params(params, "two_link_arm_bounds")
    errs = real_array(model_error, "model_error", "(e_a, e_b, e_c) or a list of them")
    errs = np.atleast_2d(errs)
    if errs.ndim != 2 or errs.shape[1] != 3:
        raise ValueError(f"model_error: expected (e_a, e_b, e_c) or a list of them; received "
                         f"shape {np.shape(model_error)}")
    errs = np.array([_errors(e) for e in errs])
    margin = real_scalar(margin, "margin", "a relative widening 0 <= margin < 1", low=0.0)
    if not margin < 1.0:
        raise ValueError(f"margin: expected a relative widening 0 <= margin < 1; received "
                         f"{margin!r}")
    if domain is None:
        lo, hi = TWO_LINK_ARM_DOMAIN
    else:
        what = "(lower, upper) of (q1, q2, qdot1, qdot2)"
        if (isinstance(domain, (str, bytes)) or not hasattr(domain, "__len__")
                or np.ndim(domain) == 0 or len(domain) != 2):
            raise ValueError(f"domain: expected {what}, two corners; received {domain!r}")
        lo, hi = (real_array(v, "domain", what) for v in domain)
    if (lo.shape != (4,) or hi.shape != (4,) or not np.all(np.isfinite(lo[1:2]))
            or not np.all(np.isfinite(hi[1:2])) or not lo[1] <= hi[1]):
        raise ValueError(f"domain: expected (lower, upper) of (q1, q2, qdot1, qdot2) with "
                         f"finite q2 and lower <= upper; received {lo.tolist()}, {hi.tolist()}")
    if (isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2
            or points > _MAX_POINTS):
        raise ValueError(f"points: expected an integer >= 2 (at most {_MAX_POINTS}); "
                         f"received {points!r}")
    eff = np.atleast_1d(real_array(effectiveness, "effectiveness", "factors > 0 (numbers)"))
    if (eff.ndim != 1 or eff.size == 0 or not np.all(np.isfinite(eff))
            or np.any(eff <= 0)):
        raise ValueError(f"effectiveness: expected finite factors > 0; received "
                         f"{np.asarray(effectiveness).tolist()}")
    q2 = np.linspace(lo[1], hi[1], int(points))
    Gs = []
    for e in errs:
        Gs += [k * _seen_G(q, e, p) for q in q2 for k in eff]
    Gs = np.array(Gs)
    return widen_bounds(Gs.min(axis=0), Gs.max(axis=0), margin)
