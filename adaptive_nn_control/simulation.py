"""Run ``ct.input_output_response`` with the settings the law needs, and check it."""

import time

import control as ct
import numpy as np

__all__ = ["DEFAULT_SOLVER", "SimulationError", "check_response", "simulate"]

#: Solver settings for the paper-exact law, documented and used by the
#: paper's example. The sliding term is nearly discontinuous at s = 0, so
#: tight tolerances cost many steps for little change: on the paper's
#: example, rtol 1e-5 / atol 1e-8 needs about 30x the evaluations of these
#: settings, and moves the summary figures by less than their own margin.
DEFAULT_SOLVER = {"method": "RK45", "rtol": 1e-3, "atol": 1e-6}


class SimulationError(RuntimeError):
    """A simulation failed or produced non-finite values."""


def check_response(resp):
    """Raise :class:`SimulationError` if a response failed or holds non-finite values.

    The message names the first time and signal that went bad, and the
    likely cause.
    """
    if not getattr(resp, "success", True):
        raise SimulationError(f"solver failed: {resp.message}")
    for what, data, labels in (("state", resp.states, resp.state_labels),
                               ("output", resp.outputs, resp.output_labels)):
        if data is None:
            continue
        data = np.asarray(data).reshape(len(labels), -1)
        bad = ~np.isfinite(data)
        if bad.any():
            i, k = np.argwhere(bad)[np.argmin(np.argwhere(bad)[:, 1])]
            raise SimulationError(
                f"non-finite {what} {labels[i]!r} at t = {resp.time[k]:.6g} s; the "
                "closed loop diverged (check the bounds on G, eps and the rates)")
    return resp


def simulate(sys, timepts, inputs, X0, params=None, *, solver=None, t_eval=None):
    """Simulate with ``ct.input_output_response`` and count right-hand-side calls.

    Parameters
    ----------
    sys : NonlinearIOSystem
        Usually a closed loop.
    timepts, inputs, X0, params
        As for :func:`control.input_output_response`.
    solver : dict, optional
        ``method``, ``rtol``, ``atol`` and any other :func:`scipy.integrate.solve_ivp`
        keyword; default :data:`DEFAULT_SOLVER`.
    t_eval : array_like, optional
        Output times; default ``timepts``.

    Returns
    -------
    resp : TimeResponseData
        Checked with :func:`check_response`.
    info : dict
        ``rhs_evaluations``, ``wall_time_s`` and ``solver``.
    """
    solver = dict(DEFAULT_SOLVER if solver is None else solver)
    method = solver.pop("method", "RK45")
    count = [0]
    inner = sys._rhs

    def counted(t, x, u):
        count[0] += 1
        return inner(t, x, u)

    # count calls without touching the system's behaviour: an instance
    # attribute shadows the method for this run only
    sys._rhs = counted
    t0 = time.perf_counter()
    try:
        resp = ct.input_output_response(
            sys, timepts, inputs, X0, params=params, solve_ivp_method=method,
            solve_ivp_kwargs=solver, t_eval=timepts if t_eval is None else t_eval)
    except RuntimeError as exc:
        # python-control 0.10.2 detects algebraic loops by comparing signals
        # with ==, so a NaN in any block's output also reads as a loop
        if "algebraic loop" in str(exc):
            raise SimulationError(
                "python-control reported an algebraic loop: either the blocks form "
                "one, or a signal became non-finite (NaN compares unequal to "
                "itself) and the simulation diverged; check the bounds on G, eps "
                "and the rates") from exc
        raise
    finally:
        del sys._rhs
    wall = time.perf_counter() - t0
    check_response(resp)
    return resp, {"rhs_evaluations": count[0], "wall_time_s": wall,
                  "solver": {"method": method, **solver}}
