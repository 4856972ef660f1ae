"""The paper's truth model (47)-(48) as a plant block."""

import numpy as np

from .._checks import real_array
from .affine import control_affine_plant

__all__ = ["paper_plant", "PAPER_A", "PAPER_W2", "PAPER_W3", "PAPER_W5", "PAPER_W6"]


#: Truth model (47) of the paper: A and the entries of B(x).
PAPER_A = np.array([[-0.839, 1.000], [-2.556, -1.696]])
PAPER_W2, PAPER_W6 = 0.00208, 0.02          # constant entries of B
PAPER_W3 = (0.02, 0.0012)                   # w3(x) = 0.02 + 0.0012 x^2
PAPER_W5 = (0.13, -0.0017)                  # w5(x) = 0.13 - 0.0017 x^2


# -- the model's functions: small classes holding their constants, so plants pickle --

class _Constant:
    """``w(s) = v`` (vectorized)."""

    def __init__(self, v):
        self.v = v

    def __call__(self, s):
        return np.full(np.shape(s), self.v, dtype=float)


class _Linear:
    """``w(s) = a s``."""

    def __init__(self, a):
        self.a = a

    def __call__(self, s):
        return self.a * np.asarray(s, float)


class _Quadratic:
    """``w(s) = a + b s^2``."""

    def __init__(self, a, b):
        self.a, self.b = a, b

    def __call__(self, s):
        return self.a + self.b * np.asarray(s, float) ** 2


class _PaperModel:
    """f(x) = A x and G(x) of (47), and f + G u written out (``dynamics``)."""

    def __init__(self, A, w2, a3, b3, a5, b5, w6):
        self.A = A
        self.w2, self.a3, self.b3, self.a5, self.b5, self.w6 = w2, a3, b3, a5, b5, w6
        self.A_entries = tuple(A.ravel().tolist())

    def f(self, x):
        return self.A @ x

    def G(self, x):
        x2 = float(x[0]) ** 2
        return np.array([[self.w2, self.a3 + self.b3 * x2], [self.a5 + self.b5 * x2, self.w6]])

    def dynamics(self, x, u):
        # f(x) + G(x) u of (47), in floats: a tenth of the numpy version's cost
        A00, A01, A10, A11 = self.A_entries
        xv, zv = x.tolist()
        u0, u1 = u.tolist()
        x2 = xv * xv
        return np.array([A00 * xv + A01 * zv + self.w2 * u0 + (self.a3 + self.b3 * x2) * u1,
                         A10 * xv + A11 * zv + (self.a5 + self.b5 * x2) * u0 + self.w6 * u1])


def paper_plant(name="plant", *, A=None, G_scale=None):
    r"""The paper's truth model (47)-(48), an aircraft-derived 2 x 2 plant.

    .. math::
        \dot x = -0.839 x + z + 0.00208 u_1 + (0.02 + 0.0012 x^2) u_2 \\
        \dot z = -2.556 x - 1.696 z + (0.13 - 0.0017 x^2) u_1 + 0.02 u_2

    States ``x`` and ``z``; inputs ``u[0]``, ``u[1]`` (u1*, u2*). ``truth``
    holds the functions of (48), each of one scalar argument (vectorized):
    ``w1x(x) = -0.839 x``, ``w1z(z) = z``, ``w2 = 0.00208``,
    ``w3(x) = 0.02 + 0.0012 x^2``, ``w4x(x) = -2.556 x``,
    ``w4z(z) = -1.696 z``, ``w5(x) = 0.13 - 0.0017 x^2``, ``w6 = 0.02``.

    Parameters
    ----------
    name : str
        System name.
    A : array_like (2, 2), optional
        Another A in place of (47)'s (a perturbed truth for robustness
        studies); the truth functions w1x ... w4z follow it.
    G_scale : float or array_like (2, 2), optional
        Multiplies G(x) elementwise (0.7: a 30% loss of effectiveness); the
        truth functions w2 ... w6 follow it.

    The plant has a compiled right-hand side (``plant.compiled()``), so the
    compiled engine runs it, perturbed or not.

    Source: "Stable Local Neural Control of Uncertain Systems", section 4,
    equations (47)-(48).

    Examples
    --------
    >>> plant = paper_plant()
    >>> plant.state_labels
    ['x', 'z']
    >>> round(float(plant.truth['w3'](2.0)), 6)
    0.0248
    """
    A = PAPER_A.copy() if A is None else real_array(A, "A", "a 2 x 2 array of numbers",
                                                        finite=True)
    if A.shape != (2, 2):
        raise ValueError(f"A: expected shape (2, 2); received shape {A.shape}")
    S = np.ones((2, 2)) if G_scale is None else real_array(
        G_scale, "G_scale", "a number or a 2 x 2 array of numbers", finite=True)
    if S.shape not in ((), (2, 2)):
        raise ValueError(f"G_scale: expected a number or shape (2, 2); received shape {S.shape}")
    S = np.broadcast_to(S, (2, 2))
    w2, w6 = PAPER_W2 * S[0, 0], PAPER_W6 * S[1, 1]
    a3, b3 = PAPER_W3[0] * S[0, 1], PAPER_W3[1] * S[0, 1]
    a5, b5 = PAPER_W5[0] * S[1, 0], PAPER_W5[1] * S[1, 0]

    truth = {"w1x": _Linear(A[0, 0]), "w1z": _Linear(A[0, 1]), "w2": _Constant(w2),
             "w3": _Quadratic(a3, b3), "w4x": _Linear(A[1, 0]), "w4z": _Linear(A[1, 1]),
             "w5": _Quadratic(a5, b5), "w6": _Constant(w6)}
    model = _PaperModel(A, w2, a3, b3, a5, b5, w6)
    (A00, A01), (A10, A11) = A.tolist()
    constants = [A00, A01, A10, A11, w2, a3, b3, a5, b5, w6]        # see paper_rhs
    return control_affine_plant(model.f, model.G, 2, states=["x", "z"],
                                inputs=["u[0]", "u[1]"], name=name, truth=truth,
                                dynamics=model.dynamics,
                                _compiled_rhs=("paper_rhs", constants))
