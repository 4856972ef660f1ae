"""What the compiled engine's runs share: solver settings, the response, an interrupted run's
finished part, the compile of the integrator beside the functions it calls."""

import warnings
from contextlib import contextmanager

import control as ct
import numpy as np

from ..plants.compiled import NotCompilable
from ._parallel_compile import beside
from . import progress
from . import rk

__all__ = ["SHAPE_FAULT", "check_solver", "tolerances", "outputs", "response", "with_response",
           "partial", "partial_on_interrupt", "compile_beside", "integrate"]

#: The status of a run stopped by a user's function returning a wrong shape (its
#: fault: the :class:`~adaptive_nn_control._checks.ShapeError`).
SHAPE_FAULT = -7

_METHODS = {"RK23": rk.RK23, "RK45": rk.RK45}
_OPTIONS = ("rtol", "atol", "max_step", "first_step")


def check_solver(solver):
    """``(method code, options)`` of solver settings the port has, else NotCompilable."""
    method = solver.get("method", "RK45")
    if not isinstance(method, str) or method not in _METHODS:
        raise NotCompilable(f"solver['method'] = {method!r}: the compiled engine has "
                            f"{sorted(_METHODS)}")
    extra = sorted(k for k in solver if k != "method" and k not in _OPTIONS)
    if extra:
        raise NotCompilable(f"solver option(s) {extra}: the compiled engine has "
                            f"{list(_OPTIONS)}")
    if "rtol" in solver and np.ndim(solver["rtol"]) != 0:
        raise NotCompilable("solver['rtol'] is an array: the compiled engine has one rtol")
    return _METHODS[method], {k: v for k, v in solver.items() if k != "method"}


def tolerances(opts, n, interval):
    """rtol, atol (n,), max_step, first_step, as scipy takes them.

    The values are checked already (:func:`~adaptive_nn_control.sim.checks.check_solver`);
    what depends on the loop (atol's length, first_step within the run) is checked here.
    """
    rtol = float(opts.get("rtol", 1e-3))
    atol = np.asarray(opts.get("atol", 1e-6), dtype=float)
    max_step = float(opts.get("max_step", np.inf))
    first = opts.get("first_step")
    first_step = None if first is None else float(first)
    if not rtol >= 100 * np.finfo(float).eps:                # scipy's validate_tol
        warnings.warn("At least one element of `rtol` is too small. Setting `rtol = "
                      f"np.maximum(rtol, {100 * np.finfo(float).eps})`.", stacklevel=4)
        rtol = 100 * np.finfo(float).eps
    if atol.ndim > 0 and atol.shape != (n,):
        raise ValueError(f"solver['atol']: expected a number or shape ({n},) (one per state); "
                         f"received shape {atol.shape}")
    if first_step is not None and not 0 < first_step <= interval:
        raise ValueError(f"solver['first_step']: expected 0 < first_step <= {interval:g} (the "
                         f"length of the run); received {first_step!r}")
    return rtol, np.broadcast_to(atol, (n,)).copy(), max_step, first_step or 0.0


def outputs(sys, L, N):
    """Fresh arrays for the states, outputs (zeros) and inputs at N output times."""
    return (np.empty((sys.nstates, N)), np.zeros((L.output.shape[0], N)),
            np.empty((L.U.shape[0], N)))


def response(sys, params, t, X, Y, U, success, message):
    """The :class:`control.TimeResponseData` that :func:`control.input_output_response` makes
    of states X, outputs Y and inputs U at times t."""
    return ct.TimeResponseData(
        t, Y, X, U, params=params, issiso=sys.issiso(), output_labels=sys.output_labels,
        input_labels=sys.input_labels, state_labels=sys.state_labels, sysname=sys.name,
        title="Input/output response for " + sys.name, transpose=False, return_x=False,
        squeeze=None, success=success, message=message)


def with_response(exc, part, reached, name):
    """``exc`` with the finished part of a run attached as ``exc.response`` (and a note)."""
    try:
        exc.response = part
    except Exception:                   # an exception type that takes no attributes
        return exc
    if hasattr(exc, "add_note"):        # Python >= 3.11
        exc.add_note(f"simulate: the compiled run of {name!r} was interrupted; its response "
                     f"up to {reached} ({part.time.size} output times) is attached as "
                     "exc.response")
    return exc


def partial(sys, params, t_eval, X, Y, U, k, why):
    """The response up to the k-th output time, and where that is."""
    reached = f"t = {t_eval[k - 1]:.6g} s" if k else "its first output time"
    return response(sys, params, t_eval[:k], X[:, :k], Y[:, :k], U[:, :k], False,
                     f"interrupted ({why}) after {reached}"), reached


@contextmanager
def partial_on_interrupt(sys, params, t_eval, X, Y, U, filled):
    """An exception raised during a run (a signal handler's) carries the finished part.

    The compiled integrator hands control to Python at every progress
    report, where pending signal handlers run; an exception one raises
    (a user's SIGALRM handler, say) ends the run there. numba's object-mode
    glue reports it as a ``SystemError`` caused by it: the original is raised
    instead, with ``exc.response``, the response up to the last output time
    filled (``success`` False), so that finished results are not lost.
    (Ctrl-C is turned into a clean stop by
    :func:`~adaptive_nn_control.sim.progress.watching`.)
    """
    try:
        yield
    except BaseException as exc:
        original = exc
        while isinstance(original, SystemError) and original.__cause__ is not None:
            original = original.__cause__
        part, reached = partial(sys, params, t_eval, X, Y, U, int(filled[0]),
                                 type(original).__name__)
        raise with_response(original, part, reached, sys.name) from None


def compile_beside(integrator, args, pointers, token):
    """The integrator for ``args`` and the functions it calls through ``pointers``, compiled:
    on a cold start, the integrator in a helper process beside the others
    (:mod:`~adaptive_nn_control.sim._parallel_compile`), unless they are compiled already
    (then the integrator is compiled here, by its call). Ctrl-C noted by the run's watch
    (``token``) stops the helper."""
    if all(fn.compiled for fn in pointers):
        return
    with beside(integrator, args, stopped=lambda: progress.interrupted(token)):
        for fn in pointers:
            fn.compile()




def integrate(sys, params, args, pointers, R, T, t_eval, X, Y, U, y0, token):
    """:func:`~.rk.solve` on ``args`` (the functions behind ``pointers`` compiled first, the
    integrator beside them): ``(resp, rhs_evaluations, status, message, t_last, fault)``.

    ``t_last``: the end of the last accepted step; ``fault``: after a non-finite value
    (status -3), ``(t, X)`` of the first stage whose derivative was not finite, and after
    no step at all (status -1: a non-finite derivative at the start, most likely)
    ``(t0, X0)``; else None.
    """
    with partial_on_interrupt(sys, params, t_eval, X, Y, U, R.filled):
        compile_beside(rk.solve, args, pointers, token)
        status, X, Y, U, n_eval, nfev, steps = rk.solve(*args)
    message = None if status == 0 else rk.STATUS_MESSAGES[status]
    resp = response(sys, params, t_eval[:n_eval], X[:, :n_eval], Y[:, :n_eval],
                    U[:, :n_eval], status == 0, message)
    t_last = float(steps[-1]) if steps.size else float(T[0])
    fault = (float(R.fault[0]), R.y_stage.copy()) if status == -3 else None
    if status == -1 and not steps.size:
        fault = (float(T[0]), y0.copy())
    return resp, int(nfev), status, message, t_last, fault
