"""The rigid body's angular rates (Euler's equations), a full inertia matrix, torques as inputs.

:func:`rigid_body_plant` and :func:`rigid_body_bounds` (bounds on G = J^-1
over :data:`RIGID_BODY_DOMAIN`, widened by a margin).
"""

import numpy as np

from ..affine import control_affine_plant
from ..margins import widen_bounds
from ._common import _check_margin, _readonly

__all__ = ["RIGID_BODY_DOMAIN", "WIE_INERTIA", "rigid_body_bounds", "rigid_body_plant"]


#: Domain of :func:`rigid_body_plant`, ``(lower, upper)`` for
#: ``(p, q, r)`` in rad/s: every body rate in [-1, 1] rad/s.
RIGID_BODY_DOMAIN = (_readonly([-1.0, -1.0, -1.0]), _readonly([1.0, 1.0, 1.0]))

#: Spacecraft inertia matrix [kg m^2] of Wie, Weiss and Arapostathis (1989),
#: with products of inertia; see :func:`rigid_body_plant`.
WIE_INERTIA = _readonly([[1200.0, 100.0, -200.0],
                         [100.0, 2200.0, 300.0],
                         [-200.0, 300.0, 3100.0]])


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
