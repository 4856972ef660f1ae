"""What a comparison runs: a :class:`Scenario` (truth plant and designer's model) and a
:class:`ControllerSpec` (how to build one controller for it, and how to simulate it).

A controller spec builds its block from the scenario (the neural
controllers ignore the model and use only their bounds on G), and a spec
with ``levels`` is built at any of them (:meth:`ControllerSpec.make`).
"""

from dataclasses import dataclass, field

import control as ct
import numpy as np

from .._checks import flag, name_string, real_array, real_scalar
from ..sim.simulate import DEFAULT_SOLVER, SOLVE_IVP_METHODS

__all__ = ["Scenario", "ControllerSpec"]


def _real_array(value, argname, what):
    return real_array(value, argname, what, finite=True)


@dataclass
class Scenario:
    """A truth plant and the designer's model of it.

    ``reference`` (``reference(t) -> (xd, xd_dot)``) and ``x0`` are
    optional: a :class:`~adaptive_nn_control.Study` uses them
    instead of its own, for a scenario that needs another operating range.
    """

    name: str
    plant: object
    model: object
    description: str = ""
    reference: object = None
    x0: object = None

    def __post_init__(self):
        name_string(self.name, "name")
        for obj, nm in ((self.plant, "plant"), (self.model, "model")):
            if not isinstance(obj, ct.NonlinearIOSystem) and not (nm == "model" and obj is None):
                raise TypeError(f"{nm}: expected a plant block (a control.NonlinearIOSystem, "
                                f"e.g. from control_affine_plant); received "
                                f"{type(obj).__name__}")
        if self.model is not None and self.model.nstates != self.plant.nstates:
            raise ValueError(f"model: expected {self.plant.nstates} states like the plant; "
                             f"received {self.model.nstates}")
        if not isinstance(self.description, str):
            raise TypeError(f"description: expected a string; received "
                            f"{type(self.description).__name__}")
        if self.reference is not None and not callable(self.reference):
            raise TypeError(f"reference: expected None or a callable reference(t) -> (xd, "
                            f"xd_dot); received {type(self.reference).__name__}")
        if self.x0 is not None:
            n = self.plant.nstates
            self.x0 = real_array(self.x0, "x0", "the initial plant state (numbers)",
                                 finite=True)
            if self.x0.shape != (n,):
                raise ValueError(f"x0: expected shape ({n},) like the plant's state; "
                                 f"received shape {self.x0.shape}")


@dataclass
class ControllerSpec:
    """How to build one controller for a scenario, and how to simulate it.

    Parameters
    ----------
    label : str
    build : callable
        ``build(scenario) -> block`` for a single-tuning spec (no ``levels``);
        ``build(scenario, level) -> block`` when ``levels`` is given, level
        1 being the nominal tuning.
    solver : dict
        solve_ivp settings (``method``, ``rtol``, ...).
    levels : sequence of float, optional
        The aggressiveness levels the effort-matched comparison runs (each
        > 0, distinct, 1 among them): multipliers of the nominal tuning,
        whose meaning ``knob`` states.
    knob : str
        What a level scales, in words (e.g. ``"k and c"``).
    uses_model : bool
        False if ``build`` never reads ``scenario.model`` (the neural
        controllers): scenarios that differ only in the model share its runs.
    """

    label: str
    build: object
    solver: dict = field(default_factory=lambda: dict(DEFAULT_SOLVER))
    levels: tuple = None
    knob: str = ""
    uses_model: bool = True

    def __post_init__(self):
        name_string(self.label, "label")
        if not callable(self.build):
            raise TypeError(f"build: expected a callable build(scenario) -> block; received "
                            f"{type(self.build).__name__}")
        if not isinstance(self.solver, dict):
            raise TypeError(f"solver: expected a dict of solve_ivp settings (method, rtol, "
                            f"...); received {type(self.solver).__name__}")
        self.solver = dict(self.solver)     # the spec's own: the caller's dict is not kept
        method = self.solver.get("method", "RK45")
        if isinstance(method, str) and method not in SOLVE_IVP_METHODS:
            raise ValueError(f"solver['method']: expected one of {list(SOLVE_IVP_METHODS)}; "
                             f"received {method!r}")
        for key in ("rtol", "atol"):
            if key in self.solver:
                tol = _real_array(self.solver[key], f"solver[{key!r}]", "a number > 0")
                if np.any(tol <= 0):
                    raise ValueError(f"solver[{key!r}]: expected a value > 0; received "
                                     f"{self.solver[key]!r}")
        if self.levels is not None:
            what = "distinct levels > 0, 1 among them (1-D)"
            lev = _real_array(self.levels, "levels", what)
            if lev.ndim != 1 or lev.size == 0 or np.any(lev <= 0) or \
                    np.unique(lev).size != lev.size or 1.0 not in lev:
                raise ValueError(f"levels: expected {what}; received {self.levels!r}")
            self.levels = tuple(float(v) for v in np.sort(lev))
        if not isinstance(self.knob, str):
            raise TypeError(f"knob: expected a string; received {type(self.knob).__name__}")
        self.uses_model = flag(self.uses_model, "uses_model")

    @property
    def sweep_levels(self):
        """The levels an effort sweep runs: ``levels``, or ``(1.0,)`` for a single tuning."""
        return (1.0,) if self.levels is None else self.levels

    def make(self, scenario, level=1.0):
        """The controller block for ``scenario`` at ``level`` (1: the nominal tuning)."""
        level = real_scalar(level, "level", "a finite level > 0", low=0.0, strict=True)
        if self.levels is None and level != 1.0:
            raise ValueError(f"level: spec {self.label!r} has a single tuning (no "
                             f"levels); received level {level!r}")
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario: expected a Scenario; received "
                            f"{type(scenario).__name__}")
        if self.levels is None:
            return self.build(scenario)
        return self.build(scenario, level)


def _check_list(items, cls, argname):
    if isinstance(items, cls):
        raise TypeError(f"{argname}: expected a list of {cls.__name__}; received one "
                        f"{cls.__name__} (wrap it in a list)")
    try:
        items = list(items)
    except TypeError:
        raise TypeError(f"{argname}: expected a list of {cls.__name__}; received "
                        f"{type(items).__name__}") from None
    for i, it in enumerate(items):
        if not isinstance(it, cls):
            raise TypeError(f"{argname}[{i}]: expected a {cls.__name__}; received "
                            f"{type(it).__name__}")
    return items
