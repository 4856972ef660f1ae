"""What :func:`~adaptive_nn_control.simulate` checks before and after a run.

Before: the system, time points, inputs, initial state (psi >= 0 for every
neural controller, an invariant of (28)), params and solver settings, with
clear errors where python-control or scipy would fail deep inside or
silently accept. After: a response with a failed solver or non-finite
values (:func:`check_response`), and a plant state that left the networks'
domain (:func:`check_domain`, read from the states, whatever outputs the
loop lists).
"""

import warnings
from collections.abc import Mapping

import control as ct
import numpy as np
from scipy.integrate import OdeSolver
from scipy.sparse import issparse

from .._checks import real_array, real_scalar, string_keys
from ..law.controller import NeuralSMCController

__all__ = ["SimulationError", "DomainWarning", "SOLVE_IVP_METHODS", "SOLVER_OPTIONS",
           "check_response", "check_domain", "check_solver", "check_signals", "check_samples",
           "check_t_eval"]


class SimulationError(RuntimeError):
    """A simulation failed or produced non-finite values."""


def check_response(resp):
    """Raise :class:`SimulationError` if a response failed or holds non-finite values.

    The message names the first time and signal that went bad, and the
    likely cause.
    """
    if not getattr(resp, "success", True):
        raise SimulationError(f"solver failed: {resp.message}")
    # a stateless response's x is None, and python-control 0.10.2's ``resp.states`` then
    # raises AttributeError: read the array itself
    for what, data, labels in (("state", getattr(resp, "x", None), resp.state_labels),
                               ("output", resp.outputs, resp.output_labels)):
        if data is None or not labels or np.size(data) == 0:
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


def _plant_rows(sys, ctrl):
    """Rows of the state of ``sys`` that hold the state x the controller ``ctrl`` reads."""
    delim = ct.config.defaults["iosys.state_name_delim"]
    labels = list(sys.state_labels)
    plant = getattr(sys, "plant", None)
    blocks = [plant] if plant is not None else [
        b for b in getattr(sys, "syslist", []) if b is not ctrl
        and list(b.output_labels) == ctrl.plant_outputs and b.nstates == len(b.output_labels)]
    for b in blocks:
        names = [f"{b.name}{delim}{s}" for s in b.state_labels]
        if all(nm in labels for nm in names):
            return [labels.index(nm) for nm in names]
    return None


def _excess(x, lower, upper):
    return np.max(np.maximum(0.0, np.maximum(lower[:, None] - x, x - upper[:, None])), axis=0)


def check_domain(resp, tol=0.0, sys=None):
    """Warn (:class:`DomainWarning`) if the plant state left a neural controller's domain.

    With ``sys`` (the simulated system), the plant state is read from the
    response's states, so the check holds whatever outputs the loop lists
    (``diagnostics=False`` included). Without it, from the controllers'
    ``domain_excess`` outputs, if listed. Reports the first time, the state
    and the largest excess; returns the largest excess (0.0 if none).
    """
    worst = 0.0
    found = []                   # (label, excess over time)
    ctrls = [b for b in _blocks(sys) if isinstance(b, NeuralSMCController)] if sys else []
    for ctrl in ctrls:
        rows = _plant_rows(sys, ctrl)
        if rows is None:
            continue
        x = np.asarray(resp.states).reshape(len(resp.state_labels), -1)[rows]
        found.append((f"{ctrl.name}: plant state",
                      _excess(x, ctrl.law.domain_lower, ctrl.law.domain_upper)))
    if not found:
        labels = list(resp.output_labels or [])
        Y = np.asarray(resp.outputs).reshape(len(labels), -1) if labels else None
        found = [(labels[i], Y[i]) for i, lab in enumerate(labels)
                 if lab.split(".")[-1] == "domain_excess"]
    for label, y in found:
        m = float(np.max(y)) if y.size else 0.0
        worst = max(worst, m)
        if m > tol:
            k = int(np.argmax(y > tol))
            warnings.warn(DomainWarning(
                f"{label!r}: the plant state left the networks' domain at t = "
                f"{resp.time[k]:.6g} s (by up to {m:.4g}); there the local networks have "
                "learned nothing and the guarantees do not hold (widen the bases' "
                "domain, or lower the reference)"), stacklevel=3)
    return worst


#: The methods of :func:`scipy.integrate.solve_ivp`, by name.
SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def _blocks(sys):
    """The system and, recursively, every subsystem of an interconnection."""
    yield sys
    subs = getattr(sys, "syslist", None)
    if subs is None and hasattr(sys, "plant") and hasattr(sys, "ctrl"):
        subs = [sys.plant, sys.ctrl]                 # a fused loop's two blocks
    for sub in subs or []:
        yield from _blocks(sub)


#: The options of :func:`scipy.integrate.solve_ivp` a solver dict may hold.
SOLVER_OPTIONS = ("method", "rtol", "atol", "max_step", "first_step", "min_step", "jac",
                  "jac_sparsity", "lband", "uband", "vectorized", "dense_output", "events")


def check_solver(solver):
    """A checked copy of a solver dict: a mapping of solve_ivp options with sane values."""
    if not isinstance(solver, Mapping):
        raise TypeError(f"solver: expected a dict of solve_ivp options (e.g. "
                        f"{{'method': 'RK45', 'rtol': 1e-6}}); received {solver!r}")
    solver = dict(solver)
    unknown = sorted(str(k) for k in solver if k not in SOLVER_OPTIONS)
    if unknown:
        raise ValueError(f"solver: unknown option(s) {unknown}; expected some of "
                         f"{list(SOLVER_OPTIONS)}")
    method = solver.get("method", "RK45")
    if isinstance(method, str):
        if method not in SOLVE_IVP_METHODS:
            raise ValueError(f"solver['method']: expected one of {SOLVE_IVP_METHODS} (or a "
                             f"scipy OdeSolver class); received {method!r}")
    elif not (isinstance(method, type) and issubclass(method, OdeSolver)):
        raise TypeError(f"solver['method']: expected one of {SOLVE_IVP_METHODS} or a "
                        f"scipy OdeSolver class; received {method!r}")
    if "rtol" in solver:
        rtol = real_array(solver["rtol"], "solver['rtol']", "a number > 0", finite=True)
        if not np.all(rtol > 0):
            raise ValueError(f"solver['rtol']: expected values > 0; received {solver['rtol']!r}")
    if "atol" in solver:
        atol = real_array(solver["atol"], "solver['atol']", "a number >= 0", finite=True)
        if not np.all(atol >= 0):
            raise ValueError(f"solver['atol']: expected values >= 0; received {solver['atol']!r}")
    jac = solver.get("jac")
    if jac is not None and not callable(jac) and not issparse(jac):
        real_array(jac, "solver['jac']", "None, a callable jac(t, y) or a matrix of numbers",
                   finite=True)
    for key in ("max_step", "first_step", "min_step"):
        if key in solver and not (key == "max_step" and solver[key] == np.inf):
            real_scalar(solver[key], f"solver[{key!r}]", "a finite number > 0", low=0.0,
                        strict=True)
    return solver


def _check_controller_states(sys, X):
    """psi >= 0 in X0 for every neural controller (the invariant of (28))."""
    for ctrl in (b for b in _blocks(sys) if isinstance(b, NeuralSMCController)):
        try:
            xc = ctrl.controller_state(X, sys)
        except (ValueError, TypeError):
            continue                           # not found by label: nothing to check
        psi = xc[ctrl.law.sl_psi]
        if np.any(psi < 0):
            k = int(np.argmin(psi))
            raise ValueError(
                f"X0: psi of controller {ctrl.name!r} must be >= 0 (an invariant of the "
                f"bound's update (28)); received {psi[k]:g} for "
                f"{ctrl.state_labels[ctrl.law.sl_psi][k]!r}")


def _check_switches_driven(sys):
    """Every controller's ``adapt`` input is driven by something (a loop input or a block).

    python-control feeds 0 to an input connected to nothing; for the
    adaptation switch that freezes the learning for the whole run, with no
    sign of it but python-control's warning at ``ct.interconnect``.
    """
    for node in _blocks(sys):
        for i, block in enumerate(getattr(node, "syslist", None) or []):
            if not (isinstance(block, NeuralSMCController) and block.adapt_labels):
                continue
            row = node.input_offset[i] + block.ninputs - 1        # 'adapt' is the last input
            if not (np.any(node.connect_map[row]) or np.any(node.input_map[row])):
                raise ValueError(
                    f"sys: expected the input {block.adapt_labels[0]!r} of controller "
                    f"{block.name!r} driven by a loop input or a block; received "
                    f"{node.name!r}, where it is connected to nothing (python-control would "
                    "feed it 0 and the controller would never learn: list it among the "
                    "loop's inputs, inplist=ctrl.external_labels, or build the controller "
                    "without adapt_input)")


def check_samples(sys, times, argname="timepts"):
    """Times of a sampled-data loop: one per sample, spaced by the loop's period ``sys.dt``.

    python-control steps a discrete system once per time point, so times
    spaced otherwise would run the loop at another rate than the one it was
    built for (python-control refuses them too, without naming the period).
    """
    dt = sys.dt
    T = real_array(times, argname, "an array of times")
    if dt is True or T.ndim != 1 or T.size < 2:
        return
    steps = np.diff(T)
    # round-off of the times themselves (np.linspace, np.arange, a late start); no
    # absolute floor, which would let any spacing pass for a period below it
    if not np.allclose(steps, dt, rtol=1e-9, atol=1e-12 * float(np.abs(T).max())):
        raise ValueError(
            f"{argname}: {sys.name!r} is sampled at dt = {dt:g} s, so the time points must be "
            f"one per sample, spaced by dt; received spacings from {steps.min():g} to "
            f"{steps.max():g} s (e.g. np.arange(0, T + dt / 2, dt))")


def check_t_eval(sys, T, t_eval):
    """The output times, checked against the time points ``T``: a float array (or None).

    Increasing finite times within ``[T[0], T[-1]]``, where the inputs are
    given (python-control would otherwise extrapolate them linearly, or
    scipy refuse them deep inside). For a sampled-data loop, python-control
    runs the loop at the times of ``t_eval`` from ``X0`` at ``t_eval[0]``:
    they must be the samples from ``T[0]`` on, at least two, spaced by the
    period; else ``X0`` would silently be placed at another time, or the
    loop sampled between its time points.
    """
    if t_eval is None:
        return None
    te = real_array(t_eval, "t_eval", "an array of times")
    if (te.ndim != 1 or te.size < 1 or not np.all(np.isfinite(te))
            or np.any(np.diff(te) <= 0)):
        span = f" from {te[0]:g} to {te[-1]:g}" if te.ndim == 1 and te.size else ""
        raise ValueError("t_eval: expected strictly increasing finite times in a 1-D array; "
                         f"received shape {te.shape}{span}")
    # a sampled loop's samples may carry round-off, as check_samples allows
    tol = (1e-9 * float(sys.dt) + 1e-12 * float(np.abs(T).max())
           if sys.dt and sys.dt is not True else 0.0)
    if te[0] < T[0] - tol or te[-1] > T[-1] + tol:
        raise ValueError(f"t_eval: expected times within the time points [{T[0]:g}, "
                         f"{T[-1]:g}] s, where the inputs are given; received {te[0]:g} to "
                         f"{te[-1]:g} s")
    if sys.dt:
        if te.size < 2 or abs(te[0] - T[0]) > tol:
            raise ValueError(
                f"t_eval: {sys.name!r} is a sampled-data loop that starts from X0 at its "
                f"first time: expected the samples from timepts[0] = {T[0]:g} s on, at least "
                f"two; received {te.size} time(s) from {te[0]:g} s")
        check_samples(sys, te, "t_eval")
    return te


def check_signals(sys, timepts, inputs, X0, params, solver):
    """Clear errors for arguments python-control would reject deep inside, or ignore."""
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys: expected a control.NonlinearIOSystem; received "
                        f"{type(sys).__name__}")
    T = real_array(timepts, "timepts", "an array of times")
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)) or np.any(np.diff(T) <= 0):
        raise ValueError("timepts: expected strictly increasing finite times, at least 2, "
                         f"in a 1-D array; received shape {T.shape}"
                         + (f" from {T[0]:g} to {T[-1]:g}" if T.ndim == 1 and T.size else ""))
    if sys.dt:
        check_samples(sys, T)
    U = real_array(inputs, "inputs", "an array of input values")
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
        rows = U.reshape(-1, T.size)
        i, k = np.argwhere(~np.isfinite(rows))[0]
        raise ValueError(f"inputs: expected finite values; received {rows[i, k]} in input "
                         f"{list(sys.input_labels)[i]!r} at t = {T[k]:g} s")
    X = np.atleast_1d(real_array(X0, "X0", "an array of initial states"))
    if X.shape != (sys.nstates,):
        raise ValueError(f"X0: expected shape ({sys.nstates},) for {sys.name!r} (plant states, "
                         "then controller states; see closed_loop_initial_state); received "
                         f"shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X0: expected finite values")
    # the params the run merges: the blocks' own (a key put in ctrl.params after
    # construction too), before the run, the same on every engine; the innermost
    # block that holds the key is named
    for block in reversed(list(_blocks(sys))):
        own = getattr(block, "params", None)
        if isinstance(own, dict):
            string_keys(own, "params", f"string keys (parameter names) in the params of "
                                       f"block {getattr(block, 'name', '?')!r}")
    if params is not None:
        if not isinstance(params, dict):
            raise TypeError(f"params: expected a dict; received {type(params).__name__}")
        string_keys(params)
        for block in _blocks(sys):          # a controller's own, more specific message
            law = getattr(block, "law", None)
            if law is not None and hasattr(law, "parse_params"):
                law.parse_params({k: v for k, v in params.items() if k.startswith(law.prefix)})
        known = {k for block in _blocks(sys) for k in (getattr(block, "params", None) or {})}
        unknown = sorted(k for k in params if k not in known)
        if unknown:
            raise ValueError(f"params: unknown parameter(s) {unknown} for system "
                             f"{sys.name!r}; known: {sorted(known)}")
    _check_controller_states(sys, X)
    _check_switches_driven(sys)
    if sys.ninputs and U.ndim == 1 and U.size == T.size:
        U = U.reshape(1, -1)
    return T, (U if sys.ninputs else np.zeros((0, T.size))), X


