"""Variants of a plant: the plant with a loss of control effectiveness, a designer's scaled model.

The plants' functions are small classes holding their data, so that the
plants pickle (to the sweep's worker processes).
"""

import control as ct
import numpy as np

from .._checks import real_array, real_scalar

from ._portable import Portable
from .affine import control_affine_plant
from .derived import LOSS, SCALED

__all__ = ["with_effectiveness_loss", "scaled_model"]


def _check_plant(plant, argname="plant"):
    """A control-affine plant (it has ``f`` and ``G``), as from control_affine_plant."""
    if not (isinstance(plant, ct.NonlinearIOSystem) and callable(getattr(plant, "f", None))
            and callable(getattr(plant, "G", None))):
        raise TypeError(f"{argname}: expected a ControlAffinePlant (from control_affine_plant "
                        f"or paper_plant); received {type(plant).__name__}")
    return plant


def _finite_real(value, argname, what="a finite number"):
    return real_scalar(value, argname, what)


def _time(value, argname):
    """A real time (inf allowed: never); not NaN."""
    return real_scalar(value, argname, "a time (a number)", finite=False)


# -- the study plants' functions: small classes holding their data, so plants pickle --

class _ScaledFrom(Portable):
    """``fun(t, x, params)``, times ``factor`` from ``t_start`` on."""

    def __init__(self, fun, t_start, factor):
        self.fun, self.t_start, self.factor = fun, t_start, factor

    def __call__(self, t, x, params):
        return (self.factor if t >= self.t_start else 1.0) * self.fun(t, x, params)


class _Scaled(Portable):
    """``scale * fun(t, x, params)``, elementwise."""

    def __init__(self, fun, scale):
        self.fun, self.scale = fun, scale

    def __call__(self, t, x, params):
        return self.scale * self.fun(t, x, params)


class _LinearF:
    """``f(t, x, params) = A x``."""

    def __init__(self, A):
        self.A = A

    def __call__(self, t, x, params):
        return self.A @ x


def with_effectiveness_loss(plant, t_loss, factor, name=None):
    """The plant with its control effectiveness G scaled by ``factor`` from ``t_loss`` on.

    Actuator damage, the classic flight-control case: ``G(t, x) = eta(t) G(x)``
    with ``eta = 1`` before ``t_loss`` and ``factor`` after.
    """
    _check_plant(plant)
    t_loss = _time(t_loss, "t_loss")
    factor = _finite_real(factor, "factor", "a finite value > 0")
    if not factor > 0:
        raise ValueError(f"factor: expected a finite value > 0; received {factor!r}")

    if getattr(plant, "order", 1) == 2:
        from .mechanical import mechanical_plant
        lossy = mechanical_plant(plant.f, _ScaledFrom(plant.G, t_loss, factor), plant.ninputs,
                                 states=plant.state_labels, inputs=plant.input_labels,
                                 name=name or plant.name, params=dict(plant.params),
                                 truth=plant.truth)
    else:
        lossy = control_affine_plant(plant.f, _ScaledFrom(plant.G, t_loss, factor),
                                     plant.nstates, states=plant.state_labels,
                                     inputs=plant.input_labels, name=name or plant.name,
                                     params=dict(plant.params), truth=plant.truth)
    return _derived_from(lossy, plant, LOSS, (t_loss, factor))


def _derived_from(variant, plant, mode, data):
    """``variant`` compiled from ``plant``'s compiled form (:mod:`.derived`), when ``plant``
    has one and its f and G are what the variant's read (the package's plants)."""
    if hasattr(plant, "compiled") and getattr(plant, "_compile", ("no",))[0] != "no":
        variant._compile = ("derived", plant, mode, data)
    return variant


def scaled_model(plant, f_scale=None, G_scale=None, A=None, name=None):
    """A designer's model: the plant with f and G scaled elementwise.

    For the paper's plant, pass ``A`` (the model's own A matrix) to replace
    f entirely; ``G_scale`` multiplies G(x) elementwise.
    """
    _check_plant(plant)
    n = plant.nstates
    Gs = np.ones((n, n)) if G_scale is None else real_array(
        G_scale, "G_scale", f"a number or an ({n}, {n}) array", finite=True)
    fs = np.ones(n) if f_scale is None else real_array(
        f_scale, "f_scale", f"a number or an array of {n} numbers", finite=True)
    if Gs.shape not in ((), (n, n)):
        raise ValueError(f"G_scale: expected a number or shape ({n}, {n}); received shape "
                         f"{Gs.shape}")
    if fs.shape not in ((), (n,)):
        raise ValueError(f"f_scale: expected a number or shape ({n},); received shape "
                         f"{fs.shape}")
    if A is not None:
        A = real_array(A, "A", f"an ({n}, {n}) matrix", finite=True)
        if A.shape != (n, n):
            raise ValueError(f"A: expected shape ({n}, {n}); received shape {A.shape}")
        f = _LinearF(A)
    else:
        f = _Scaled(plant.f, fs)
    model = control_affine_plant(f, _Scaled(plant.G, Gs), n, states=plant.state_labels,
                                 inputs=plant.input_labels, name=name or f"{plant.name}_model",
                                 params=dict(plant.params))
    return _derived_from(model, plant, SCALED, (fs, A, Gs))
