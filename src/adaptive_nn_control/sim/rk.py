"""scipy's RK23 and RK45, compiled, integrating the compiled closed loop.

A faithful port of :mod:`scipy.integrate._ivp.rk` and of the loop of
:func:`scipy.integrate.solve_ivp` with ``t_eval``: the same Butcher tableaux
(Bogacki-Shampine 3(2), Dormand-Prince 5(4)), the same first-step
selection, error norm (RMS of the error over ``atol + rtol max(|y|,
|y_new|)``), step-size controller (safety 0.9, factors in [0.2, 10], no
growth right after a rejection), minimum step, and dense output at the
requested times (cubic Hermite for RK23, scipy's quartic for RK45). A test
holds it to scipy step for step on the closed loop.

Why not CyRK: its numba entry point (``nbsolve2_ivp``) calls a C callback
whose only data is one flat float64 array, so the loop's tables (integer
layouts, bases, maps) would have to be packed into floats or frozen into a
callback compiled anew for every controller, and its results do not give
the right-hand-side count that ``simulate`` reports. The port is small, is
compiled once for every loop, and matches scipy's choices exactly.

The right-hand side is :func:`adaptive_nn_control.sim.loop.rhs`, called at
every evaluation through its address (the records arrive as structs, one
pointer each: :func:`~adaptive_nn_control._numba.as_structs`; the functions
as pointers: :func:`~adaptive_nn_control.sim.loop.pointers`). The
integrator is therefore compiled without the law inside it, and the
method's tableau comes in its scratch (:func:`work`), so that one compile
serves RK23 and RK45.
"""

from math import inf, isfinite, nextafter, sqrt
from typing import NamedTuple

import numpy as np
from numba import njit, objmode

from .._numba import internal
from .loop import outputs_into
from .progress import report

__all__ = ["RK23", "RK45", "RKWork", "work", "solve", "STATUS_MESSAGES"]

RK23, RK45 = 0, 1

# Bogacki-Shampine 3(2), as scipy.integrate.RK23
C23 = np.array([0.0, 1 / 2, 3 / 4])
A23 = np.array([[0.0, 0.0, 0.0], [1 / 2, 0.0, 0.0], [0.0, 3 / 4, 0.0]])
B23 = np.array([2 / 9, 1 / 3, 4 / 9])
E23 = np.array([5 / 72, -1 / 12, -1 / 9, 1 / 8])
P23 = np.array([[1.0, -4 / 3, 5 / 9], [0.0, 1.0, -2 / 3], [0.0, 4 / 3, -8 / 9],
                [0.0, -1.0, 1.0]])

# Dormand-Prince 5(4), as scipy.integrate.RK45
C45 = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
A45 = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
B45 = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
E45 = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
P45 = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

#: ``status`` of :func:`solve`, as solve_ivp words it (and the budget).
STATUS_MESSAGES = {0: "The solver successfully reached the end of the integration interval.",
                   -1: "Required step size is less than spacing between numbers.",
                   -2: "The budget of right-hand-side evaluations (max_evaluations) is spent.",
                   -3: "The right-hand side became non-finite (NaN or inf).",
                   -4: "The wall-time budget (max_wall_s) is spent.",
                   -6: "Interrupted (Ctrl-C)."}

#: Accepted steps between two reports to a progress watch (``token`` >= 0).
REPORT_EVERY = 256


@internal
def _combine(K, w, m, out):
    """``out = sum_j w[j] K[j]`` over the first m stages: K^T w, as scipy's np.dot sums it."""
    out[:] = 0.0
    for j in range(m):
        wj = w[j]
        for i in range(out.shape[0]):
            out[i] += K[j, i] * wj


@internal
def _copy(src, dst):
    """dst = src, element by element (a slice assignment would compile a shape check)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@internal
def _rms(v, scale):
    """sqrt(mean((v / scale)^2)): scipy's RMS norm."""
    total = 0.0
    for i in range(v.shape[0]):
        total += (v[i] / scale[i]) ** 2
    return sqrt(total / v.shape[0])


@internal
def _initial_guess(y0, f0, scale):
    """h0 of scipy's ``select_initial_step`` (Hairer, Norsett and Wanner, II.4)."""
    d0, d1 = _rms(y0, scale), _rms(f0, scale)
    return 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1


@internal
def _initial_step(h0, f0, f1, scale, interval, max_step, order):
    """scipy's first step from h0 and ``f1 = f(t0 + h0, y0 + h0 f0)``."""
    d1 = _rms(f0, scale)
    total = 0.0
    for i in range(f0.shape[0]):
        total += ((f1[i] - f0[i]) / scale[i]) ** 2
    d2 = sqrt(total / f0.shape[0]) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100 * h0, h1, interval, max_step)


@internal
def _locate_fault(K, A, C, y, y_new, t, h, n_stages, R):
    """The first stage whose derivative is not finite: its time into R.fault, its state R.y_stage."""
    for s in range(n_stages + 1):
        finite = True                    # np.all(np.isfinite(K[s])), written out: it
        for i in range(K.shape[1]):      # compiles in a fraction of the time
            if not isfinite(K[s, i]):
                finite = False
                break
        if finite:
            continue
        if s == 0:
            _copy(y, R.y_stage)
            R.fault[0] = t
        elif s == n_stages:
            _copy(y_new, R.y_stage)
            R.fault[0] = t + h
        else:
            _combine(K, A[s], s, R.dy)
            for i in range(y.shape[0]):
                R.y_stage[i] = y[i] + h * R.dy[i]
            R.fault[0] = t + C[s] * h
        return


@internal
def report_to_python(token, t, nfev):
    """The progress report of :func:`~adaptive_nn_control.sim.progress.report`, from compiled
    code (in numba's object mode: a function of its own, so that its caller compiles
    without the object-mode machinery)."""
    with objmode(stop="int64"):
        stop = report(token, t, nfev)
    return stop


class RKWork(NamedTuple):
    """Scratch of one integration, and the method's tableau (made by :func:`work`, owned by
    the caller)."""

    K: np.ndarray                  # the stages; K[-1] = f(t_new, y_new)
    y: np.ndarray
    y_new: np.ndarray
    y_stage: np.ndarray
    dy: np.ndarray
    bx: np.ndarray                 # dense-output weights
    x_out: np.ndarray              # the state at an output time
    dx_out: np.ndarray             # its derivative (unused)
    fault: np.ndarray              # (1,): after status -3, the time of the first non-finite
                                   # stage, whose state is then in y_stage
    filled: np.ndarray             # (1,) int: the output columns filled so far
    A: np.ndarray                  # the tableau: y_s = y + h sum_j A[s, j] K[j]
    B: np.ndarray                  # y_new = y + h sum_j B[j] K[j]
    C: np.ndarray                  # stage times t + C[s] h
    E: np.ndarray                  # error estimate h sum_j E[j] K[j]
    Pd: np.ndarray                 # dense output: y + h K^T Pd (x, x^2, ...)
    order: int                     # the error estimator's order (the step-size exponent)


def work(method, n):
    """Fresh :class:`RKWork` for ``n`` states and ``method`` (RK23 or RK45), with the method's
    tableau (copies: writable arrays type alike, so one compile serves both methods)."""
    A, B, C, E, Pd, order = ((A23, B23, C23, E23, P23, 2) if method == RK23
                             else (A45, B45, C45, E45, P45, 4))
    n_stages = B.shape[0]
    return RKWork(np.empty((n_stages + 1, n)), np.empty(n), np.empty(n), np.empty(n),
                  np.empty(n), np.empty(n_stages + 1), np.empty(n), np.empty(n),
                  np.full(1, np.nan), np.zeros(1, dtype=np.int64), A.copy(), B.copy(),
                  C.copy(), E.copy(), Pd.copy(), order)


@njit(cache=True, error_model="numpy")
def solve(L, F, S, P, plant_fn, W, R, rhs, law, t0, t_bound, y0, t_eval, X, Y, U, rtol, atol,
          max_step, first_step, max_evaluations, token):
    """Integrate the loop from ``t0`` to ``t_bound``; states, outputs and inputs at every ``t_eval``.

    ``W``: the loop's scratch (:func:`~adaptive_nn_control.sim.loop.loop_work`),
    ``R``: the integrator's and its method's tableau (:func:`work`), both
    owned by the caller; ``rhs`` and ``law``: the loop's right-hand side
    and the law, as pointers (:func:`~adaptive_nn_control.sim.loop.pointers`). ``X``,
    ``Y`` (zeros), ``U``: the caller's arrays for the states, the loop's
    outputs and its external inputs, one column per time of ``t_eval``,
    filled in place; ``R.filled[0]`` counts the columns filled, so that a
    run interrupted by an exception (Ctrl-C at a report) leaves its finished
    part readable.
    ``atol``: one per state. ``first_step`` <= 0: chosen as scipy does.
    ``max_evaluations`` <= 0: no budget. ``token`` >= 0: every
    :data:`REPORT_EVERY` accepted steps, the time is reported to
    :func:`~adaptive_nn_control.sim.progress.report` (:func:`report_to_python`), which
    may end the run (status -4: its wall-time budget is spent; -6: Ctrl-C). A
    stage with a non-finite value ends the run (status -3), where scipy would
    shrink the step and try again (python-control, through its NaN check,
    stops at once). Returns ``(status, X, Y, U, n_eval, nfev, step_times)``:
    status as :data:`STATUS_MESSAGES`; ``X``, ``Y`` (as
    :func:`~adaptive_nn_control.sim.loop.outputs_into`) and ``U``, of
    which the first ``n_eval`` columns are filled; the number of right-hand-side
    evaluations (the outputs' passes not counted, as python-control does not
    count them); and the end of every accepted step.
    """
    A, B, C, E, Pd, order = R.A, R.B, R.C, R.E, R.Pd, R.order
    n_stages = B.shape[0]
    n = y0.shape[0]
    exponent = -1.0 / (order + 1)
    R.filled[0] = 0
    steps = np.empty(1024)
    n_steps = 0
    K, y, y_new, y_stage, dy, bx, x_out = R.K, R.y, R.y_new, R.y_stage, R.dy, R.bx, R.x_out
    _copy(y0, y)
    t = t0
    rhs(L, F, S, P, plant_fn, W, t, y, K[0], law)     # f = fun(t0, y0)
    nfev = 1
    if first_step > 0.0:
        h_abs = first_step
    elif t_bound == t0:
        h_abs = 0.0
    else:                                        # scipy's select_initial_step: one evaluation
        interval = abs(t_bound - t0)
        for i in range(n):
            dy[i] = atol[i] + abs(y[i]) * rtol   # the scale
        h0 = min(_initial_guess(y, K[0], dy), interval)
        for i in range(n):
            y_stage[i] = y[i] + h0 * K[0][i]
        rhs(L, F, S, P, plant_fn, W, t0 + h0, y_stage, K[1], law)
        h_abs = _initial_step(h0, K[0], K[1], dy, interval, max_step, order)
        nfev += 1
    i_eval = 0
    status = 1
    while status == 1:
        if t == t_bound:
            status = 0
            break
        # -- one step, scipy's RungeKutta._step_impl --
        min_step = 10.0 * abs(nextafter(t, inf) - t)
        h_abs = min(max(h_abs, min_step), max_step)
        accepted, rejected = False, False
        t_new, h = t, 0.0
        while not accepted:
            if not h_abs >= min_step:            # (scipy's h_abs < min_step, and NaN:
                status = -1                      # a non-finite first derivative would
                break                            # otherwise loop for ever)
            if max_evaluations > 0 and nfev + n_stages > max_evaluations:
                status = -2
                break
            t_new = min(t + h_abs, t_bound)
            h = t_new - t
            h_abs = abs(h)
            for s in range(1, n_stages + 1):
                if s < n_stages:                 # K[s] = f(t + c_s h, y + h sum_j a_sj K[j])
                    _combine(K, A[s], s, dy)
                    for i in range(n):
                        y_stage[i] = y[i] + dy[i] * h
                    t_stage = t + C[s] * h
                else:                            # y_new = y + h sum_j b_j K[j]; K[-1] = f(t + h, y_new)
                    _combine(K, B, n_stages, dy)
                    for i in range(n):
                        y_new[i] = y[i] + h * dy[i]
                        y_stage[i] = y_new[i]
                    t_stage = t + h
                rhs(L, F, S, P, plant_fn, W, t_stage, y_stage, K[s], law)
            nfev += n_stages
            # error estimate h E^T K, RMS over atol + rtol max(|y|, |y_new|)
            _combine(K, E, n_stages + 1, dy)
            for i in range(n):
                dy[i] = dy[i] * h / (atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol)
            total = 0.0
            for i in range(n):
                total += dy[i] * dy[i]
            error_norm = sqrt(total / n)
            if not isfinite(error_norm):      # a non-finite stage: python-control
                status = -3                      # stops there too (its NaN check)
                _locate_fault(K, A, C, y, y_new, t, h, n_stages, R)
                break
            if error_norm < 1.0:
                factor = MAX_FACTOR if error_norm == 0.0 else \
                    min(MAX_FACTOR, SAFETY * error_norm ** exponent)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** exponent)
                rejected = True
        if not accepted:
            break
        # -- dense output at the requested times in (t, t_new], solve_ivp's loop:
        # y(t + x h) = y + h K^T P (x, x^2, ...); then the outputs there, as
        # python-control evaluates them after solve_ivp --
        while i_eval < t_eval.shape[0] and t_eval[i_eval] <= t_new:
            x = (t_eval[i_eval] - t) / h
            for j in range(n_stages + 1):
                acc, p = 0.0, x
                for k in range(Pd.shape[1]):
                    acc += Pd[j, k] * p
                    p *= x
                bx[j] = acc
            _combine(K, bx, n_stages + 1, dy)
            for i in range(n):
                x_out[i] = h * dy[i] + y[i]
                X[i, i_eval] = x_out[i]
            rhs(L, F, S, P, plant_fn, W, t_eval[i_eval], x_out, R.dx_out, law)
            outputs_into(L, W, Y[:, i_eval])
            for i in range(W.u.shape[0]):
                U[i, i_eval] = W.u[i]
            i_eval += 1
            R.filled[0] = i_eval
        if n_steps == steps.shape[0]:
            grown = np.empty(2 * n_steps)
            _copy(steps, grown)
            steps = grown
        steps[n_steps] = t_new
        n_steps += 1
        if token >= 0 and n_steps % REPORT_EVERY == 0:
            stop = report_to_python(token, t_new, nfev)
            if stop:
                status = stop                    # -4 (wall time) or -6 (Ctrl-C)
        t = t_new
        _copy(y_new, y)
        _copy(K[n_stages], K[0])                 # f = f_new
        if t - t_bound >= 0:
            status = 0
    return status, X, Y, U, i_eval, nfev, steps[:n_steps]
