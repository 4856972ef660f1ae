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

from .._checks import integer, name_string, real_array, sample_period
from ..plants._portable import Portable
from .checks import check_solver

__all__ = ["SampledPlant", "sampled_plant", "SAMPLED_SOLVER", "PERIOD_EVALUATIONS",
           "period_budget_spent"]

#: How :func:`sampled_plant` integrates a period by default: RK45 at rtol
#: 1e-8, atol 1e-10, tight enough that the sampling, not the integration,
#: is what a sampled-data study measures.
SAMPLED_SOLVER = {"method": "RK45", "rtol": 1e-8, "atol": 1e-10}

#: The default budget of one period's integration, in evaluations of the
#: plant's right-hand side (``max_period_evaluations``). A period is one
#: solve_ivp call, which no budget of :func:`~adaptive_nn_control.simulate`
#: reaches (it counts periods): a stiff plant under an explicit method, a
#: period far longer than the plant's time constants or a tiny ``max_step``
#: would integrate one period for hours. 100 000 evaluations are a few
#: seconds in Python, and some 10 000 steps of RK45.
PERIOD_EVALUATIONS = 100_000

#: solve_ivp options that have no use in one period (the state at its end is
#: all a period gives): dense output, events (a terminal one would cut the
#: period short) and a vectorized right-hand side (the plant's takes one state).
_NOT_FOR_A_PERIOD = ("dense_output", "events", "vectorized")


def period_budget_spent(budget):
    """Why a period's integration stopped at its budget (both engines say it so)."""
    return (f"it needed more than {budget} evaluations of the plant's right-hand side "
            "(max_period_evaluations): the plant is stiff for this method at this period, "
            "or max_step is too small (try an implicit method, solver={'method': 'LSODA'}, "
            "a shorter period, or a larger max_period_evaluations)")


class _PeriodFlow:
    """``x(k+1)``: the plant integrated over one period with its input held (pickles)."""

    def __init__(self, plant, dt, solver, name, budget=PERIOD_EVALUATIONS):
        self.plant, self.dt, self.solver, self.name = plant, dt, solver, name
        self.budget = budget

    def __call__(self, t, x, u, params):
        plant, u = self.plant, np.array(u, dtype=float)
        merged = {**plant.params, **(params or {})}
        count = [0]

        def rhs(tau, z):
            count[0] += 1
            if count[0] > self.budget:               # solve_ivp has no budget of its own
                raise _Spent()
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
        except _Spent:
            raise failed(period_budget_spent(self.budget)) from None
        if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])):
            raise failed(sol.message)
        return sol.y[:, -1]


class _NonFinite(Exception):
    def __init__(self, t, x):
        super().__init__(t)
        self.t, self.x = t, np.array(x)


class _Spent(Exception):
    """A period's integration reached its budget of evaluations."""


class _SampledOutput:
    """The plant's outputs at the sample (for a plant with an output function)."""

    def __init__(self, plant):
        self.plant = plant

    def __call__(self, t, x, u, params):
        return self.plant.outfcn(t, x, u, {**self.plant.params, **(params or {})})


class SampledPlant(Portable, ct.NonlinearIOSystem):
    """The discrete-time block of :func:`sampled_plant`; ``plant`` is the continuous one."""

    def __init__(self, plant, dt, solver, name, max_period_evaluations=PERIOD_EVALUATIONS):
        self.plant = plant
        self.solver = dict(solver)
        self.max_period_evaluations = max_period_evaluations
        outfcn = None if plant.outfcn is None else _SampledOutput(plant)
        super().__init__(_PeriodFlow(plant, dt, self.solver, name, max_period_evaluations),
                         outfcn,
                         inputs=list(plant.input_labels), outputs=list(plant.output_labels),
                         states=list(plant.state_labels), params=dict(plant.params),
                         name=name, dt=dt)

    def _pickle_name(self):
        return f"sampled plant {self.name!r}"

    @property
    def order(self):
        """The continuous plant's order: 2 for a mechanical plant, else 1."""
        return getattr(self.plant, "order", 1)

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


def sampled_plant(plant, dt, solver=None, name=None, *,
                  max_period_evaluations=PERIOD_EVALUATIONS):
    """A continuous plant sampled every ``dt`` seconds, its input held in between (ZOH).

    Parameters
    ----------
    plant : control.NonlinearIOSystem
        A continuous-time block (``dt=0``), e.g. from :func:`control_affine_plant`.
    dt : float
        The sample period Ts > 0, in seconds.
    solver : dict, optional
        :func:`scipy.integrate.solve_ivp` options for each period, checked
        as ``simulate``'s are, and against the period and the plant: a
        ``first_step`` within one period, ``rtol`` and ``atol`` a number or
        one per state, no ``dense_output``, ``events`` or ``vectorized``
        (default :data:`SAMPLED_SOLVER`). The compiled engine runs the loop
        when the method is RK23 or RK45.
    name : str, optional
        The block's name (default: the plant's, so the loop's signals keep
        their names).
    max_period_evaluations : int
        The budget of one period's integration, in evaluations of the
        plant's right-hand side (default :data:`PERIOD_EVALUATIONS`), on
        both engines: a period that needs more fails, saying which period
        and why, instead of running for hours.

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
    solver = check_period_solver(SAMPLED_SOLVER if solver is None else solver, dt,
                                 plant.nstates)
    name = plant.name if name is None else name_string(name)
    budget = integer(max_period_evaluations, "max_period_evaluations",
                     "an integer >= 1 (evaluations of the plant per period)", low=1)
    return SampledPlant(plant, dt, solver, name, budget)


def check_period_solver(solver, dt, n):
    """A checked copy of the solver of one period: ``simulate``'s rules, then the period's.

    ``first_step`` and ``min_step`` must lie within the period ``dt``, ``rtol`` and ``atol``
    be a number or one per state (``n``), and options that have no use in
    one period are refused, where solve_ivp would fail (or a terminal event
    cut the period short) only when the loop runs.
    """
    solver = check_solver(solver)
    unused = sorted(k for k in _NOT_FOR_A_PERIOD
                    if k in solver and solver[k] is not None and solver[k] is not False)
    if unused:
        raise ValueError(f"solver: expected options for one sample period (the state at its "
                         f"end is all it gives); received {unused}, which have no use there")
    for key in ("first_step", "min_step"):
        step = solver.get(key)
        if step is not None and step > dt:
            raise ValueError(f"solver[{key!r}]: expected 0 < {key} <= dt = {dt!r} s (within "
                             f"one period); received {step!r}")
    for key in ("rtol", "atol"):
        if key in solver:
            shape = real_array(solver[key], f"solver[{key!r}]").shape
            if shape not in ((), (n,)):
                raise ValueError(f"solver[{key!r}]: expected a number or shape ({n},) (one "
                                 f"per state of the plant); received shape {shape}")
    return solver
