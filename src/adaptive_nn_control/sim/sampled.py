"""The compiled engine's sampled-data loop: the law at each sample, the plant held between.

What :func:`control.input_output_response` does with the discrete loop of
a :func:`~adaptive_nn_control.sampled_plant` and a controller built with
``dt=Ts``, in one compiled call. At each sample ``t_k``:

1. the loop's signals at ``(t_k, x_k)``: the plant's outputs, the
   references, the law (the controller's outputs u* and the derivative of
   its state), the loop's outputs;
2. the controller's state one period on, by
   :func:`~adaptive_nn_control.law.kernel.sampled_update` (forward Euler
   and the projections);
3. the plant integrated from ``t_k`` to ``t_k + Ts`` with u* held, by the
   port of scipy's RK23/RK45 (:func:`~adaptive_nn_control.sim.rk.solve`)
   at the sampled plant's settings, as its ``solve_ivp`` call does, within
   its budget of evaluations (``max_period_evaluations``).
"""

import numpy as np
from numba import njit

from ..law.kernel import sampled_update
from . import rk
from .loop import outputs_into
from .rk import _copy, report_to_python

__all__ = ["solve", "PERIOD_SPENT"]

#: The status of a run stopped by one period's budget of plant evaluations
#: (besides :data:`~adaptive_nn_control.sim.rk.STATUS_MESSAGES`).
PERIOD_SPENT = -5


@njit(cache=True, error_model="numpy")
def solve(L, held, F, S, P, plant_fn, W, R, rhs, law, t_eval, X, Y, U, filled, y0, Ts, rtol,
          atol, max_step, first_step, max_evaluations, period_budget, token):
    """The sampled-data loop at the samples ``t_eval``; ``held``: ``L`` for the plant alone.

    ``rhs``, ``law``: the loop's right-hand side and the law, as pointers
    (:func:`~adaptive_nn_control.sim.loop.pointers`; ``held`` has the types of ``L``).

    ``X``, ``Y`` (zeros), ``U``: the caller's arrays for the states, outputs
    and inputs at the samples, filled in place; ``filled[0]`` counts the
    samples filled (a run interrupted by an exception leaves them readable).

    Returns ``(status, X, Y, U, n_eval, periods, t_fault, X_fault)``: status
    as :data:`~adaptive_nn_control.sim.rk.STATUS_MESSAGES`; the states,
    outputs and inputs at the first ``n_eval`` samples; the updates made
    (one per sample, the last included, as python-control counts them);
    after a non-finite value (status -3), its time and the loop's state
    there. ``max_evaluations`` > 0 is a budget of updates; ``period_budget``
    one of the plant's evaluations in each period (status
    :data:`PERIOD_SPENT` when a period needs more).
    """
    N = t_eval.shape[0]
    n_x = y0.shape[0]
    filled[0] = 0
    x = y0.copy()
    dX = np.empty(n_x)
    xc_next = np.empty(L.n_ctrl)
    xp = np.empty(L.n_plant)
    none = np.empty(0)
    nothing = np.empty((0, 0))                       # no output columns within a period
    X_fault = np.full(n_x, np.nan)
    t_fault = np.nan
    status, n_eval, periods = 0, 0, 0
    ctrl = slice(L.ctrl_x, L.ctrl_x + L.n_ctrl)
    plant = slice(L.plant_x, L.plant_x + L.n_plant)
    for k in range(N):
        t = t_eval[k]
        # 1. the signals at the sample, and the law once
        rhs(L, F, S, P, plant_fn, W, t, x, dX, law)
        for i in range(n_x):
            X[i, k] = x[i]
        outputs_into(L, W, Y[:, k])
        for i in range(W.u.shape[0]):
            U[i, k] = W.u[i]
        n_eval = k + 1
        filled[0] = n_eval
        if not (np.all(np.isfinite(dX[ctrl]))
                and np.all(np.isfinite(W.Z[L.ctrl_y:L.ctrl_y + L.n_ctrl_y]))):
            status, t_fault = -3, t
            _copy(x, X_fault)
            break
        periods = k + 1                  # python-control updates at every sample, the last too
        if max_evaluations > 0 and periods > max_evaluations:
            status = -2
            break
        if k == N - 1:
            break
        # 2. the controller one period on (a finite derivative can still overflow the
        # state; python-control's check of the next state sees it at this sample)
        sampled_update(S, Ts, x[ctrl], dX[ctrl], xc_next)
        if not np.all(np.isfinite(xc_next)):
            status, t_fault = -3, t
            _copy(x, X_fault)
            break
        # 3. the plant over the period, u* held in W.V
        _copy(x[plant], xp)
        st = rk.solve(held, F, S, P, plant_fn, W, R, rhs, law, t, t + Ts, xp, none, nothing,
                      nothing, nothing, rtol, atol, max_step, first_step, period_budget,
                      np.int64(-1))[0]           # (typed as the engine's token: one compile)
        if st != 0:
            status = PERIOD_SPENT if st == -2 else st
            if st == -3:
                t_fault = R.fault[0]
                _copy(x, X_fault)
                _copy(R.y_stage, X_fault[plant])
            break
        _copy(R.y, x[plant])
        _copy(xc_next, x[ctrl])
        if token >= 0 and periods % rk.REPORT_EVERY == 0:
            stop = report_to_python(token, t + Ts, periods)
            if stop:
                status = stop                    # -4 (wall time) or -6 (Ctrl-C)
                break
    return status, X, Y, U, n_eval, periods, t_fault, X_fault
