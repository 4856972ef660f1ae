"""Simulate a closed loop, on python-control or the compiled engine, and check the result.

:func:`simulate` checks its arguments before either engine sees them, runs
:func:`control.input_output_response` (the reference) or the compiled
engine (:mod:`adaptive_nn_control.sim.engine`), counts right-hand-side
evaluations, and turns every failure into a :class:`SimulationError` that
says when and why.
"""

import copy
import numbers
import time
import warnings

import control as ct
import numpy as np

from ..plants.compiled import NotCompilable

__all__ = ["DEFAULT_SOLVER", "SimulationError", "DomainWarning", "check_response",
           "check_domain", "simulate"]

#: Solver settings for the paper-exact law, documented and used by the
#: paper's example: RK23 (Bogacki-Shampine) at rtol 1e-3, atol 1e-6.
#:
#: The sliding term switches with sgn(s), so the right-hand side jumps near
#: s = 0 and high-order methods gain nothing from their order.
#: ``python -m adaptive_nn_control bench`` compares settings on 150 s of the
#: paper's example against RK45 at rtol 1e-5 (1.6 million evaluations). This
#: setting needs about 440 evaluations per simulated second, and its RMS
#: tracking error over the last third lies within 15% of the reference's.
#: psi >= 0 holds throughout, as (28) guarantees: every weight of RK23 is
#: nonnegative. RK45 at the same tolerance is no cheaper (about 400 per
#: second), but it drives psi below 0 after about 100 s (Dormand-Prince has
#: a negative weight, and the error norm over about 270 states hides one
#: small state's error), and it doubles that RMS error. Tighter settings
#: (RK45 or RK23 at rtol 1e-4) buy at most 15% accuracy for 3 to 6 times the
#: evaluations.
DEFAULT_SOLVER = {"method": "RK23", "rtol": 1e-3, "atol": 1e-6}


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
        if data is None or not labels:
            continue
        data = np.asarray(data).reshape(len(labels), -1)
        bad = ~np.isfinite(data)
        if bad.any():
            i, k = np.argwhere(bad)[np.argmin(np.argwhere(bad)[:, 1])]
            raise SimulationError(
                f"non-finite {what} {labels[i]!r} at t = {resp.time[k]:.6g} s; the "
                "closed loop diverged (check the bounds on G, eps and the rates)")
    return resp


class DomainWarning(UserWarning):
    """The plant state left the networks' domain during a simulation."""


def check_domain(resp, tol=0.0):
    """Warn (:class:`DomainWarning`) if a response's ``domain_excess`` output ever exceeds ``tol``.

    python-control offers no hook to stop a simulation on a condition, so
    leaving the domain is recorded in the controller's ``domain_excess``
    diagnostic output, and this check reports the first time it happened,
    the state and the largest excess. Returns the largest excess (0.0 if the
    response has no such output).
    """
    labels = list(resp.output_labels or [])
    hits = [i for i, lab in enumerate(labels) if lab.split(".")[-1] == "domain_excess"]
    worst = 0.0
    Y = np.asarray(resp.outputs).reshape(len(labels), -1) if hits else None
    for i in hits:
        y = Y[i]
        m = float(np.max(y)) if y.size else 0.0
        worst = max(worst, m)
        if m > tol:
            k = int(np.argmax(y > tol))
            warnings.warn(DomainWarning(
                f"{labels[i]!r}: the plant state left the networks' domain at t = "
                f"{resp.time[k]:.6g} s (by up to {m:.4g}); there the local networks have "
                "learned nothing and the guarantees do not hold (widen the bases' "
                "domain, or lower the reference)"), stacklevel=3)
    return worst


#: The methods of :func:`scipy.integrate.solve_ivp`, by name.
SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def _blocks(sys):
    """The system and, recursively, every subsystem of an interconnection."""
    yield sys
    for sub in getattr(sys, "syslist", []):
        yield from _blocks(sub)


def _as_float_array(value, argname, what):
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{argname}: expected {what}; received "
                        f"{type(value).__name__}") from None


def _check_signals(sys, timepts, inputs, X0, params, solver):
    """Clear errors for arguments python-control would reject deep inside, or ignore."""
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys: expected a control.NonlinearIOSystem; received "
                        f"{type(sys).__name__}")
    T = _as_float_array(timepts, "timepts", "an array of times")
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)) or np.any(np.diff(T) <= 0):
        raise ValueError("timepts: expected strictly increasing finite times, at least 2, "
                         f"in a 1-D array; received shape {T.shape}"
                         + (f" from {T[0]:g} to {T[-1]:g}" if T.ndim == 1 and T.size else ""))
    U = _as_float_array(inputs, "inputs", "an array of input values")
    if sys.ninputs == 0:
        pass
    elif U.ndim == 0:
        U = np.full((sys.ninputs, T.size), float(U))
    elif U.ndim == 2 and U.shape == (sys.ninputs, T.size):
        pass
    else:
        U2 = U.reshape(1, -1) if U.ndim == 1 and sys.ninputs == 1 else U
        if U2.shape != (sys.ninputs, T.size):
            raise ValueError(
                f"inputs: expected shape ({sys.ninputs}, {T.size}) (one row per input "
                f"{list(sys.input_labels)}, one column per time point); received shape "
                f"{U.shape}")
    if U.size and not np.all(np.isfinite(U)):
        raise ValueError("inputs: expected finite values (the reference has NaN or inf)")
    X = np.atleast_1d(_as_float_array(X0, "X0", "an array of initial states"))
    if X.shape != (sys.nstates,):
        raise ValueError(f"X0: expected shape ({sys.nstates},) for {sys.name!r} (plant states, "
                         "then controller states; see closed_loop_initial_state); received "
                         f"shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X0: expected finite values")
    if params is not None:
        if not isinstance(params, dict):
            raise TypeError(f"params: expected a dict; received {type(params).__name__}")
        for block in _blocks(sys):          # a controller's own, more specific message
            law = getattr(block, "law", None)
            if law is not None and hasattr(law, "parse_params"):
                law.parse_params({k: v for k, v in params.items() if k.startswith(law.prefix)})
        known = {k for block in _blocks(sys) for k in (getattr(block, "params", None) or {})}
        unknown = sorted(k for k in params if k not in known)
        if unknown:
            raise ValueError(f"params: unknown parameter(s) {unknown} for system "
                             f"{sys.name!r}; known: {sorted(known)}")
    method = solver.get("method", "RK45")
    if isinstance(method, str) and method not in SOLVE_IVP_METHODS:
        raise ValueError(f"solver['method']: expected one of {SOLVE_IVP_METHODS} (or a "
                         f"scipy OdeSolver class); received {method!r}")
    if sys.ninputs and U.ndim == 1 and U.size == T.size:
        U = U.reshape(1, -1)
    return T, (U if sys.ninputs else np.zeros((0, T.size))), X


def _tree_copy(sys):
    """A shallow copy of ``sys`` and of every block inside it.

    python-control writes each run's params into every block
    (``_update_params``); on copies, the caller's system keeps its own.
    """
    clone = copy.copy(sys)
    if hasattr(sys, "syslist"):
        clone.syslist = [_tree_copy(b) for b in sys.syslist]
    return clone


class _BudgetSpent(Exception):
    """Raised inside python-control's run when max_evaluations is reached."""


def _python_control(sys, T, inputs, X0, params, method, solver, t_eval, max_evaluations):
    """``ct.input_output_response`` on a copy of ``sys`` that counts its right-hand sides."""
    count = [0]
    clone = _tree_copy(sys)             # the caller's blocks are never touched
    rhs = type(clone)._rhs

    def counted(t, x, u):
        count[0] += 1
        if max_evaluations is not None and count[0] > max_evaluations:
            raise _BudgetSpent()
        return rhs(clone, t, x, u)

    clone._rhs = counted
    try:
        resp = ct.input_output_response(
            clone, T, inputs, X0, params=params, solve_ivp_method=method,
            solve_ivp_kwargs=solver, t_eval=T if t_eval is None else t_eval)
    except SimulationError:
        raise
    except _BudgetSpent:
        raise SimulationError(
            f"the budget of {max_evaluations} right-hand-side evaluations (max_evaluations) "
            "was spent before the end of the run") from None
    except RuntimeError as exc:
        # python-control 0.10.2 detects algebraic loops by comparing signals
        # with ==, so a NaN in any block's output also reads as a loop
        if "algebraic loop" in str(exc):
            raise SimulationError(
                "python-control reported an algebraic loop: either the blocks form "
                "one, or a signal became non-finite (NaN compares unequal to "
                "itself) and the simulation diverged; check the bounds on G, eps "
                "and the rates") from exc
        # python-control raises a plain RuntimeError when solve_ivp gives up
        raise SimulationError(f"the solver failed: {exc} (the closed loop may have "
                              "diverged; check the bounds on G, eps and the rates)") from exc
    return resp, count[0]


def simulate(sys, timepts, inputs, X0, params=None, *, engine="auto", solver=None,
             t_eval=None, domain="warn", max_evaluations=None):
    """Simulate a closed loop and count its right-hand-side evaluations.

    Two engines give the same result (a :class:`control.TimeResponseData`
    with the same labels, time points, states, outputs and inputs):

    - ``"python-control"``: :func:`control.input_output_response`, the reference;
    - ``"compiled"``: the whole loop (plant, controller, python-control's
      linear input interpolation, the outputs at the requested times)
      integrated in compiled code by a port of scipy's RK23 and RK45
      (:mod:`adaptive_nn_control.sim.rk`), tens of times faster. It runs a
      loop of a compiled plant and a :class:`NeuralSMCController`: from
      :func:`create_neural_smc_iosystem`, :func:`closed_loop`, your own
      ``ct.interconnect`` of the two, or :func:`fused_closed_loop`.

    Parameters
    ----------
    sys : NonlinearIOSystem
        Usually a closed loop.
    timepts, inputs, X0, params
        As for :func:`control.input_output_response`.
    engine : {'auto', 'compiled', 'python-control'}
        'auto' (default): the compiled engine when it can run ``sys`` with
        these solver settings, else python-control; ``info['engine_reason']``
        says why. 'compiled': a ``ValueError`` naming the block and the
        reason when it cannot. 'python-control': always the reference.
    solver : dict, optional
        ``method``, ``rtol``, ``atol`` and any other :func:`scipy.integrate.solve_ivp`
        keyword; default :data:`DEFAULT_SOLVER`. The compiled engine has
        ``method`` RK23 or RK45, ``rtol``, ``atol``, ``max_step`` and
        ``first_step``.
    t_eval : array_like, optional
        Output times; default ``timepts``.
    domain : {'warn', 'raise', 'ignore'}
        What to do when a neural controller's ``domain_excess`` output shows
        the state left the networks' domain: a :class:`DomainWarning`
        (default), a :class:`SimulationError`, or nothing.
    max_evaluations : int, optional
        A budget of right-hand-side evaluations: a run that needs more stops
        with a :class:`SimulationError` (a wrong law, or a loop the solver
        crawls through, fails in seconds instead of running for hours).

    Returns
    -------
    resp : TimeResponseData
        Checked with :func:`check_response`.
    info : dict
        ``rhs_evaluations``, ``wall_time_s``, ``solver``, ``engine``
        ('compiled' or 'python-control') and ``engine_reason``.

    Examples
    --------
    >>> import adaptive_nn_control as anc
    >>> ex = anc.paper_example(T=1.0)
    >>> resp, info = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0)
    >>> info["engine"], resp.states.shape == (ex.clsys.nstates, ex.timepts.size)
    ('compiled', True)
    """
    from . import engine as eng
    if domain not in ("warn", "raise", "ignore"):
        raise ValueError(f"domain: expected 'warn', 'raise' or 'ignore'; received {domain!r}")
    if not isinstance(engine, str) or engine not in eng.ENGINES:
        raise ValueError(f"engine: expected one of {eng.ENGINES}; received {engine!r}")
    if max_evaluations is not None and (isinstance(max_evaluations, bool) or not isinstance(
            max_evaluations, numbers.Integral) or max_evaluations < 1):
        raise ValueError(f"max_evaluations: expected None or an integer >= 1; received "
                         f"{max_evaluations!r}")
    solver = dict(DEFAULT_SOLVER if solver is None else solver)
    T, U, X = _check_signals(sys, timepts, inputs, X0, params, solver)
    plan, reason = None, "engine='python-control' was asked for"
    if engine != "python-control":
        try:
            plan = eng.plan(sys)
            eng.check_solver(solver)
            reason = plan.reason
        except NotCompilable as exc:
            if engine == "compiled":
                raise ValueError(f"engine: 'compiled' cannot run {sys.name!r}: {exc}") from None
            plan, reason = None, str(exc)
    method = solver.pop("method", "RK45")
    t0 = time.perf_counter()
    if plan is not None:
        resp, count, status, message, t_last = eng.run(
            plan, T, U, X, params, {"method": method, **solver}, t_eval, max_evaluations)
        if status == -3:
            raise SimulationError(
                f"a non-finite value (NaN or inf) in the closed loop's right-hand side in the "
                f"step after t = {t_last:.6g} s; the closed loop diverged or a block returned "
                "NaN (check the bounds on G, eps and the rates, and the plant's domain)")
        if status == -2:
            raise SimulationError(
                f"the budget of {max_evaluations} right-hand-side evaluations (max_evaluations) "
                f"was spent before the end of the run (reached t = {resp.time[-1]:.6g} s)"
                if resp.time.size else
                f"the budget of {max_evaluations} right-hand-side evaluations "
                "(max_evaluations) was spent before the first output time")
        if status != 0:
            raise SimulationError(f"the solver failed: solve_ivp failed: {message} (the closed "
                                  "loop may have diverged; check the bounds on G, eps and the "
                                  "rates)")
    else:
        resp, count = _python_control(sys, T, inputs, X, params, method, solver, t_eval,
                                      max_evaluations)
    wall = time.perf_counter() - t0
    check_response(resp)
    if domain == "raise":
        with warnings.catch_warnings():
            warnings.simplefilter("error", DomainWarning)
            try:
                check_domain(resp)
            except DomainWarning as exc:
                raise SimulationError(str(exc)) from None
    elif domain == "warn":
        check_domain(resp)
    return resp, {"rhs_evaluations": count, "wall_time_s": wall,
                  "solver": {"method": method, **solver},
                  "engine": "compiled" if plan is not None else "python-control",
                  "engine_reason": reason}
