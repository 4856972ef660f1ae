"""A continuous plant seen by a computer: sampled at a period, its input held in between.

:func:`sampled_plant` turns a continuous-time python-control block into a
discrete-time one with the same signals. At each sample ``t_k = k Ts`` it
integrates the plant over one period with the input held (a zero-order
hold), using :func:`scipy.integrate.solve_ivp`:

    x(k+1) = x(k) + integral over [t_k, t_k + Ts] of f(t, x(t), u(k)) dt

and outputs the plant's outputs at the sample. A sampled-data loop is then
an ordinary ``ct.interconnect`` of two discrete blocks (this one and a
controller built with ``dt=Ts``), simulated by
:func:`control.input_output_response`. The compiled engine
(:func:`adaptive_nn_control.simulate`) runs the same loop, integrating each
period with its port of scipy's RK23/RK45 at the same settings.
"""

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from .._checks import sample_period
from ..plants._portable import Portable
from .checks import check_solver

__all__ = ["SampledPlant", "sampled_plant", "check_period_solver", "SAMPLED_SOLVER"]

#: How :func:`sampled_plant` integrates a period by default: RK45 at rtol
#: 1e-8, atol 1e-10, tight enough that the sampling, not the integration,
#: is what a sampled-data study measures.
SAMPLED_SOLVER = {"method": "RK45", "rtol": 1e-8, "atol": 1e-10}


class _PeriodFlow:
    """``x(k+1)``: the plant integrated over one period with its input held (pickles)."""

    def __init__(self, plant, dt, solver, name):
        self.plant, self.dt, self.solver, self.name = plant, dt, solver, name

    def __call__(self, t, x, u, params):
        plant, u = self.plant, np.array(u, dtype=float)
        merged = {**plant.params, **(params or {})}

        def rhs(tau, z):
            dz = np.asarray(plant.updfcn(tau, z, u, merged), dtype=float)
            if not np.all(np.isfinite(dz)):          # solve_ivp would shrink its step, or
                raise _NonFinite(tau, z)             # loop for ever from a NaN first step
            return dz

        def failed(why):
            return RuntimeError(
                f"sampled plant {self.name!r}: the integration over the period "
                f"[{t:.6g}, {t + self.dt:.6g}] s failed ({why}); the plant's state at the "
                f"sample was {np.asarray(x).tolist()}, its input {u.tolist()}")

        try:
            sol = solve_ivp(rhs, (t, t + self.dt), np.asarray(x, dtype=float), **self.solver)
        except _NonFinite as bad:
            raise failed(f"its derivative is non-finite at t = {bad.t:.6g} s, state "
                         f"{bad.x.tolist()}") from None
        if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])):
            raise failed(sol.message)
        return sol.y[:, -1]


class _NonFinite(Exception):
    def __init__(self, t, x):
        super().__init__(t)
        self.t, self.x = t, np.array(x)


class _SampledOutput:
    """The plant's outputs at the sample (for a plant with an output function)."""

    def __init__(self, plant):
        self.plant = plant

    def __call__(self, t, x, u, params):
        return self.plant.outfcn(t, x, u, {**self.plant.params, **(params or {})})


class SampledPlant(Portable, ct.NonlinearIOSystem):
    """The discrete-time block of :func:`sampled_plant`; ``plant`` is the continuous one."""

    def __init__(self, plant, dt, solver, name):
        self.plant = plant
        self.solver = dict(solver)
        outfcn = None if plant.outfcn is None else _SampledOutput(plant)
        super().__init__(_PeriodFlow(plant, dt, self.solver, name), outfcn,
                         inputs=list(plant.input_labels), outputs=list(plant.output_labels),
                         states=list(plant.state_labels), params=dict(plant.params),
                         name=name, dt=dt)

    def _pickle_name(self):
        return f"sampled plant {self.name!r}"

    @property
    def truth(self):
        """The continuous plant's truth functions (a copy), if it has them."""
        return dict(getattr(self.plant, "truth", None) or {})

    def compiled(self):
        """The continuous plant's compiled right-hand side (for the compiled engine)."""
        if not hasattr(self.plant, "compiled"):
            from ..plants.compiled import NotCompilable
            raise NotCompilable(f"sampled plant {self.name!r}: its plant "
                                f"{self.plant.name!r} is not a ControlAffinePlant")
        return self.plant.compiled()


#: solve_ivp options a period's integration cannot take: its result is the state
#: at the period's end, computed one state at a time.
_NOT_FOR_A_PERIOD = {"events": "an event would end the period early",
                     "vectorized": "the period's right-hand side takes one state at a time"}


def check_period_solver(solver, n, dt):
    """``solver`` checked as ``simulate``'s, and against one period of ``n`` states.

    Refused here, at construction, rather than at the first sample: the
    options of :data:`_NOT_FOR_A_PERIOD`, a ``first_step`` or ``min_step``
    longer than the period, and tolerances of a shape other than a scalar
    or one per state.
    """
    solver = check_solver(solver)
    for key, why in _NOT_FOR_A_PERIOD.items():
        if solver.get(key) is not None and solver[key] is not False:
            raise ValueError(f"solver: expected no {key!r} for a sampled plant ({why}); "
                             f"received {key}={solver[key]!r}")
    for key in ("first_step", "min_step"):
        if key in solver and solver[key] > dt:
            raise ValueError(f"solver[{key!r}]: expected at most the sample period dt = "
                             f"{dt!r} s; received {solver[key]!r}")
    for key in ("rtol", "atol"):
        shape = np.shape(solver.get(key, 0.0))
        if shape not in ((), (n,)):
            raise ValueError(f"solver[{key!r}]: expected a number or shape ({n},) (one per "
                             f"plant state); received shape {shape}")
    return solver


def sampled_plant(plant, dt, solver=None, name=None):
    """A continuous plant sampled every ``dt`` seconds, its input held in between (ZOH).

    Parameters
    ----------
    plant : control.NonlinearIOSystem
        A continuous-time block (``dt=0``), e.g. from :func:`control_affine_plant`.
    dt : float
        The sample period Ts > 0, in seconds.
    solver : dict, optional
        :func:`scipy.integrate.solve_ivp` options for each period, checked
        as ``simulate``'s are (default :data:`SAMPLED_SOLVER`), and against
        the period (:func:`check_period_solver`). The compiled engine runs
        the loop when the method is RK23 or RK45.
    name : str, optional
        The block's name (default: the plant's, so the loop's signals keep
        their names).

    Returns
    -------
    SampledPlant
        A discrete-time :class:`control.NonlinearIOSystem` with the plant's
        states, inputs, outputs and params; its update is the state one
        period later, its outputs those of the plant at the sample.

    Examples
    --------
    >>> import numpy as np
    >>> import adaptive_nn_control as anc
    >>> plant = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1)
    >>> sp = anc.sampled_plant(plant, 0.1)
    >>> sp.dt, sp.state_labels == plant.state_labels
    (0.1, True)
    >>> x1 = sp.updfcn(0.0, np.array([1.0]), np.array([0.0]), {})
    >>> bool(abs(x1[0] - np.exp(-0.1)) < 1e-8)
    True
    """
    if not isinstance(plant, ct.NonlinearIOSystem):
        raise TypeError(f"plant: expected a continuous-time control.NonlinearIOSystem; "
                        f"received {type(plant).__name__}")
    if isinstance(plant, SampledPlant) or plant.dt != 0:
        raise ValueError(f"plant: expected a continuous-time block (dt = 0); {plant.name!r} "
                         f"has dt = {plant.dt!r}")
    dt = sample_period(dt, "dt", continuous=False)
    solver = check_period_solver(SAMPLED_SOLVER if solver is None else solver, plant.nstates,
                                 dt)
    if name is None:
        name = plant.name
    elif not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string; received {name!r}")
    return SampledPlant(plant, dt, solver, name)
