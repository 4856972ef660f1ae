"""The paper's example as a sweep scenario (for :func:`~adaptive_nn_control.run_sweep`)."""

import numbers

import numpy as np

from ..plants import PAPER_A, paper_plant
from ..sim import DEFAULT_SOLVER, fused_closed_loop, simulate
from .._checks import describe, integer
from ..sim.budget import evaluation_budget
from ..evaluation.metrics.tracking import tracking_metrics
from .paper import paper_controller, paper_reference

__all__ = ["paper_scenario", "evaluation_budget"]


def _factor(value, name):
    arr = np.asarray(value, dtype=float)
    if arr.shape not in ((), (2, 2)) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected a finite number or a 2 x 2 array; received "
                         f"{describe(value)}")
    return np.broadcast_to(arr, (2, 2))


def paper_scenario(T=10.0, dt=0.01, seed=0, x0=(0.5, -0.5), x0_spread=0.0, A_scale=1.0,
                   G_scale=1.0, plant_spread=0.0, bound_margin=0.2, sliding="exact",
                   engine="auto", max_evaluations="auto", **params):
    """The paper's example as a sweep scenario: build, simulate, return metrics.

    The controller is :func:`~adaptive_nn_control.paper_controller`, designed
    (bounds on G) for the nominal plant (47); the loop is the fused one
    (:func:`~adaptive_nn_control.fused_closed_loop`, same behaviour as the
    interconnection, faster); the solver is
    :data:`~adaptive_nn_control.DEFAULT_SOLVER`. The *truth* plant may
    differ from the nominal one, deterministically (``A_scale``,
    ``G_scale``) or at random (``plant_spread``, from ``seed``); when it
    leaves the controller's bounds on G the guarantees of the paper no
    longer hold, which is what a robustness sweep looks for.

    Parameters
    ----------
    T, dt : float
        Final time and output spacing (the paper: 60 s, 0.01 s). A 10 s run
        takes about 10 ms on the compiled engine, once it is compiled.
    seed : int
        Seed of ``np.random.default_rng``; used only when ``x0_spread`` or
        ``plant_spread`` is nonzero. Sweep it for Monte Carlo runs.
    x0 : (float, float)
        Nominal initial plant state.
    x0_spread : float
        Standard deviation of a random offset added to ``x0``.
    A_scale, G_scale : float or (2, 2) array
        Truth plant: A of (47) and G(x) multiplied elementwise by these
        (``G_scale=0.7`` is a 30% loss of control effectiveness).
    plant_spread : float
        Relative standard deviation of a random factor ``1 + plant_spread N(0, 1)``
        on every entry of A and of G (after the scales).
    bound_margin : float or (float, float)
        Margin of the controller's bounds on G (see :func:`paper_bounds`).
    sliding : {'exact', 'smooth', 'off'}
        The controller's sliding term (see :class:`NeuralSMCController`).
    engine : {'auto', 'compiled', 'python-control'}
        As for :func:`~adaptive_nn_control.simulate`; every truth plant here
        is compiled, so 'auto' runs on the compiled engine.
    max_evaluations : 'auto', int or None
        A budget of right-hand-side evaluations: a run that needs more
        raises :class:`~adaptive_nn_control.SimulationError` (an error row
        in a sweep) instead of running on. 'auto' (default): 20 000 per
        simulated second, at least 100 000
        (:func:`~adaptive_nn_control.sim.budget.evaluation_budget`), 50
        times what the paper's example needs, so that a diverging run
        such as ``G_scale=-1`` fails in about a second; None: no budget.
    **params
        Controller tunables, as in ``ct.input_output_response(..., params=...)``:
        ``nsmc_c``, ``nsmc_k``, ``nsmc_eps``, ``nsmc_sigma``, ``nsmc_gamma_psi``,
        ``nsmc_psi0``, ``nsmc_delta``, ``nsmc_rate_<network>``.

    Returns
    -------
    dict
        ``rms_error_last_third``, ``rms_error``, ``peak_error``, ``iae``,
        ``control_energy``, ``chattering_index``, ``settling_time`` (as in
        :func:`~adaptive_nn_control.tracking_metrics`, on
        ``e = (x - x_d, z - z_d)``), ``max_abs_u``, ``rhs_evaluations`` and
        ``engine`` (the engine that ran).
        A diverging run, or one over its evaluation budget, raises
        :class:`~adaptive_nn_control.SimulationError` (an ``error`` row in
        a sweep).

    Examples
    --------
    >>> m = paper_scenario(T=0.5, nsmc_eps=1.0)
    >>> sorted(m)[:3], m["rhs_evaluations"] > 0, m["engine"]
    (['chattering_index', 'control_energy', 'engine'], True, 'compiled')
    """
    for name, v in (("T", T), ("dt", dt)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            raise TypeError(f"{name}: expected a number of seconds; received {describe(v)}")
    seed = integer(seed, "seed", "an integer >= 0 (the seed of np.random.default_rng)", low=0)
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T: expected a final time > 0; received {T!r}")
    if not (np.isfinite(dt) and 0 < dt <= T):
        raise ValueError(f"dt: expected 0 < dt <= T; received {dt!r}")
    budget = evaluation_budget(T, max_evaluations)
    nominal = paper_plant()
    ctrl = paper_controller(nominal, bound_margin=bound_margin, sliding=sliding,
                            diagnostics=False)
    unknown = sorted(set(params) - set(ctrl.params))
    if unknown:
        raise TypeError(f"paper_scenario: unknown parameters {unknown}; expected the "
                        f"scenario's own (T, dt, seed, x0, x0_spread, A_scale, G_scale, "
                        f"plant_spread, bound_margin, sliding, engine, max_evaluations) or controller params "
                        f"{sorted(ctrl.params)}")
    A_f, G_f = _factor(A_scale, "A_scale"), _factor(G_scale, "G_scale")
    for name, v in (("x0_spread", x0_spread), ("plant_spread", plant_spread)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name}: expected a finite number >= 0; received {v!r}")
    rng = np.random.default_rng(seed)
    x_init = np.array(x0, dtype=float)
    if x_init.shape != (2,):
        raise ValueError(f"x0: expected (x, z); received {describe(x0)}")
    if x0_spread:
        x_init = x_init + x0_spread * rng.standard_normal(2)
    if plant_spread:
        A_f = A_f * (1.0 + plant_spread * rng.standard_normal((2, 2)))
        G_f = G_f * (1.0 + plant_spread * rng.standard_normal((2, 2)))
    if np.all(A_f == 1.0) and np.all(G_f == 1.0):
        truth = nominal
    else:
        truth = paper_plant(nominal.name, A=PAPER_A * A_f, G_scale=G_f)   # compiled too
    loop = fused_closed_loop(truth, ctrl)
    timepts = np.linspace(0.0, T, int(round(T / dt)) + 1)
    xd, xd_dot = paper_reference(timepts)
    X0 = np.concatenate([x_init, ctrl.initial_state(params)])
    resp, info = simulate(loop, timepts, np.vstack([xd, xd_dot]), X0, params=params,
                          solver=DEFAULT_SOLVER, engine=engine, max_evaluations=budget)
    y = np.asarray(resp.outputs)
    rows = [loop.output_index[lab] for lab in list(truth.output_labels) + ctrl.control_labels]
    e, u = y[rows[:2]] - xd, y[rows[2:]]
    m = tracking_metrics(timepts, e, u)
    return {
        "rms_error_last_third": m.rms_error_last_third,
        "rms_error": m.rms_error,
        "peak_error": m.peak_error,
        "iae": m.iae,
        "control_energy": m.control_energy,
        "chattering_index": m.chattering_index,
        "settling_time": m.settling_time,
        "max_abs_u": float(np.abs(u).max()),
        "rhs_evaluations": int(info["rhs_evaluations"]),
        "engine": info["engine"],
    }
