"""One rule for the baselines' design steps: a failed design names the argument that failed it.

A design step runs the numerical libraries (``ct.linearize``, ``ct.lqr``,
``np.linalg``, scipy) and the designer's model on the user's arguments. What
they raise (``LinAlgError``, ``OverflowError``, ``FloatingPointError``,
python-control's and scipy's ``ValueError``, ``ct.ControlArgument``, ...), any
other ``Exception`` (what the designer's model raises: ``KeyError``,
``TypeError``, ...), a value of the model's that is not real or of a wrong
shape (:meth:`design_step.real`) and a result that is not finite all become
one ``ValueError`` that names the
argument (``Q``, ``R``, ``Qi``, ``x_op``, ``points[k]``, ...), says which step
failed, and carries the library's reason, in the message and as
``__cause__``::

    with design_step("x_op", f"linearizing the model at x_op = {x}") as step:
        lin = ct.linearize(model, x, u)
        step.finite(A=lin.A, B=lin.B)

Where the argument to blame is only known once the step has failed (an LQR
design on the weights Q, R and Qi), ``blame`` finds it: a function returning
``(argname, note)``, called on failure only. Inside a step numpy's
floating-point warnings are off: an overflow there shows as a non-finite
result, which :meth:`design_step.finite` reports.
"""

import control as ct
import numpy as np
from scipy.spatial import QhullError

#: What the numerical libraries raise when a design fails: ``LinAlgError`` and
#: python-control's ``ControlDimension`` are ValueErrors; ``OverflowError``,
#: ``ZeroDivisionError`` and ``FloatingPointError`` are ArithmeticErrors; a
#: ``RuntimeWarning`` (scipy's ``LinAlgWarning``) is raised where warnings are errors.
LIBRARY_ERRORS = (ArithmeticError, ValueError, ct.ControlArgument, QhullError, RuntimeWarning)


class _NonFinite(Exception):
    """A non-finite result, raised by :meth:`design_step.finite` inside the step."""


class _Refused(Exception):
    """A value the step refuses (not real, a wrong shape), raised by :meth:`design_step.real`."""


class design_step:
    """Context manager: one step of a design, whose failure names ``argname``.

    Parameters
    ----------
    argname : str
        The argument the message names (the start of the message).
    what : str
        The step, as the message says it ("linearizing the model 'm' at x_op = [...]").
    blame : callable, optional
        ``blame() -> (argname, note)``, called when the step fails: the argument
        to name instead of ``argname`` and a note on why (may be empty).
    """

    def __init__(self, argname, what, blame=None):
        self.argname, self.what, self.blame = argname, what, blame
        self._quiet = np.errstate(all="ignore")

    def __enter__(self):
        self._quiet.__enter__()
        return self

    def __exit__(self, kind, err, tb):
        try:
            # any Exception: the libraries' (LIBRARY_ERRORS) and whatever the designer's
            # model raises (KeyError, TypeError, ...); never a BaseException (Ctrl-C)
            if err is None or not isinstance(err, Exception):
                return False
            argname, note = self.argname, ""
            if self.blame is not None:
                argname, note = self.blame()
        finally:
            self._quiet.__exit__(None, None, None)
        note = f" ({note})" if note else ""
        if isinstance(err, _NonFinite):
            raise ValueError(f"{argname}: {self.what} gave {err}{note}") from None
        if isinstance(err, _Refused):
            raise ValueError(f"{argname}: {self.what}: {err}{note}") from None
        raise ValueError(f"{argname}: {self.what} failed{note}: {type(err).__name__}: "
                         f"{err}") from err

    @staticmethod
    def finite(**values):
        """Fail the step unless every value (named by its keyword) is finite."""
        for name, value in values.items():
            v = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(v)):
                shown = np.array2string(v, precision=4, threshold=12)
                raise _NonFinite(f"a non-finite {name} = {' '.join(shown.split())}")

    @staticmethod
    def real(name, value, shape):
        """``value`` (what the model returned, ``name``) as a float array of ``shape``;
        fail the step if it is not real numbers (complex, bool) or of another shape."""
        v = np.asarray(value)
        if v.dtype.kind not in "fiu":
            raise _Refused(f"{name} is not real (received {v.dtype})")
        if v.shape != shape:
            raise _Refused(f"{name} has shape {v.shape}; expected {shape}")
        return v.astype(float)
