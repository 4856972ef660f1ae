"""The designer's model as the baselines take it: its checks and its equilibrium input."""

import control as ct
import numpy as np

from .._checks import real_vector, string_keys

from ._design import design_step

__all__ = ["equilibrium_input"]


def _check_model(model, name="model"):
    if not (hasattr(model, "f") and hasattr(model, "G")
            and isinstance(model, ct.NonlinearIOSystem)):
        raise TypeError(f"{name}: expected a ControlAffinePlant (from control_affine_plant "
                        f"or paper_plant); received {type(model).__name__}")
    return model.nstates


def _first_order(model):
    if getattr(model, "order", 1) != 1:
        raise ValueError(f"model: expected a first-order model xdot = f(x) + G(x) u; received "
                         f"the mechanical model {model.name!r} (lqr_baseline and "
                         f"computed_torque_baseline take mechanical models)")


def _state_vector(x, n, argname):
    """``x`` as a finite float array of shape (n,), or a clear error naming ``argname``."""
    return real_vector(x, n, argname, "a state of the model", "a state of the model")


def equilibrium_input(model, x, params=None, *, argname="x"):
    """The input that holds ``x`` at rest in the model: ``u = -G(x)^-1 f(x)``."""
    n = _check_model(model)
    x = _state_vector(x, n, argname)
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict; received {type(params).__name__}")
    p = {**model.params, **string_keys(params or {})}
    at = f"the model {model.name!r} at x = {x.tolist()}"
    with design_step(argname, f"evaluating {at}") as step:
        rows = n // getattr(model, "order", 1)        # a mechanical model's f, G: (n_q,)
        Gx = step.real("G(x)", model.G(0.0, x, p), (rows, model.ninputs))
        fx = step.real("f(x)", model.f(0.0, x, p), (rows,))
        step.finite(**{"G(x)": Gx, "f(x)": fx})
        sv = np.linalg.svd(Gx, compute_uv=False)
    if not sv[-1] > sv[0] * n * np.finfo(float).eps:
        raise ValueError(f"{argname}: the model's G(x) is singular at x = {x.tolist()}, so "
                         "no input holds the state at rest")
    with design_step(argname, f"solving for the input that holds {at} at rest") as step:
        u = -np.linalg.solve(Gx, fx)
        step.finite(u=u)
    return u
