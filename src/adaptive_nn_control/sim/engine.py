"""The compiled engine: a closed loop recognized, compiled and integrated in one call.

:func:`plan` looks at a system and says whether the engine can run it:

- a loop of :func:`~adaptive_nn_control.fused_closed_loop`;
- an interconnection of exactly two blocks, a compiled plant
  (:class:`~adaptive_nn_control.ControlAffinePlant` whose ``compiled()``
  succeeds) and a :class:`~adaptive_nn_control.NeuralSMCController`, wired
  in any way python-control allows (``closed_loop``,
  ``create_neural_smc_iosystem`` or the user's own ``ct.interconnect``,
  with any selection of outputs), as long as the controller's inputs do
  not depend on its own outputs;
- the controller's law entirely in the kernel: no nominal model ``f0``,
  ``G0`` and no basis evaluated in Python;
- solver settings the port has: ``method`` RK23 or RK45, ``rtol``,
  ``atol``, ``max_step``, ``first_step``;
- or a sampled-data loop: the same two blocks in discrete time, a
  :func:`~adaptive_nn_control.sampled_plant` of a compiled plant (its
  period solver RK23 or RK45) and a controller built with the same ``dt``.
  At each sample the engine evaluates the law once, updates the
  controller's state (:func:`~adaptive_nn_control.law.kernel.sampled_update`)
  and integrates the plant over the period with its input held, as
  :func:`scipy.integrate.solve_ivp` does in the sampled plant
  (:mod:`.sampled`).

Anything else raises :class:`~adaptive_nn_control.plants.compiled.NotCompilable`
naming the block and the reason; :func:`~adaptive_nn_control.simulate`
then falls back to python-control (``engine="auto"``) or raises
(``engine="compiled"``). :func:`run` integrates with :mod:`.rk` and
returns the :class:`control.TimeResponseData` that
:func:`control.input_output_response` would.
"""

import warnings
from contextlib import contextmanager

import control as ct
import numpy as np

from .._numba import as_structs
from ..law.controller import NeuralSMCController
from ..plants.compiled import NotCompilable
from .sampled_plant import SampledPlant, period_budget_spent
from ._parallel_compile import beside
from . import progress
from . import loop as loop_kernel
from . import rk
from . import sampled as sampled_kernel
from .fused import FusedClosedLoop

__all__ = ["ENGINES", "SHAPE_FAULT", "EnginePlan", "plan", "check_solver", "make_loop", "run"]

#: The values of ``simulate(..., engine=...)``.
ENGINES = ("auto", "compiled", "python-control")

#: The status of a run stopped by a user's function returning a wrong shape (its
#: fault: the :class:`~adaptive_nn_control._checks.ShapeError`).
SHAPE_FAULT = -7

_METHODS = {"RK23": rk.RK23, "RK45": rk.RK45}
_OPTIONS = ("rtol", "atol", "max_step", "first_step")


class EnginePlan:
    """What the compiled engine needs of one closed loop (made by :func:`plan`)."""

    def __init__(self, sys, plant, ctrl, compiled, offsets, connect, feed, output, reason,
                 sampled=None):
        self.sys, self.plant, self.ctrl, self.compiled = sys, plant, ctrl, compiled
        self.offsets = offsets          # plant_x, ctrl_x, plant_y, ctrl_y, plant_v, ctrl_v
        self.connect, self.feed, self.output = connect, feed, output
        self.reason = reason
        self.sampled = sampled          # a sampled-data loop: (method, options) of the period


def _check_law(ctrl):
    law = ctrl.law
    if law.f0 is not None or law.G0 is not None:
        raise NotCompilable(f"controller {ctrl.name!r}: its nominal model f0/G0 is Python code")
    if law.external:
        kinds = sorted({type(b).__name__ for b, _ in law.external})
        raise NotCompilable(f"controller {ctrl.name!r}: basis {', '.join(kinds)} is evaluated "
                            "in Python (only the shipped bases are compiled)")


def _compiled_plant(plant):
    if not hasattr(plant, "compiled"):
        raise NotCompilable(f"block {plant.name!r} ({type(plant).__name__}) is not a "
                            "ControlAffinePlant, so it has no compiled right-hand side")
    if plant.noutputs != plant.nstates or plant.outfcn is not None:
        raise NotCompilable(f"plant {plant.name!r}: its outputs are not its states")
    return plant.compiled()


def plan(sys):
    """An :class:`EnginePlan` for ``sys``, or :class:`NotCompilable` saying why not."""
    if isinstance(sys, FusedClosedLoop):
        plant, ctrl = sys.plant, sys.ctrl
        _check_law(ctrl)
        compiled = _compiled_plant(plant)
        # n plant states (2 m for a mechanical plant), m plant inputs
        n, m, ny_c = plant.nstates, plant.ninputs, ctrl.noutputs
        n_ext = ctrl.ninputs - n
        nY, nV = n + ny_c, m + ctrl.ninputs     # Y = [x_p, y_c], V = [u_p, (x, refs[, adapt])]
        connect = np.zeros((nV, nY))
        connect[:m, n:n + m] = np.eye(m)        # plant inputs <- u*
        connect[m:m + n, :n] = np.eye(n)        # controller's x <- plant states
        feed = np.zeros((nV, n_ext))
        feed[m + n:, :] = np.eye(n_ext)         # the references (, adapt) <- external inputs
        output = np.hstack([np.eye(nY), np.zeros((nY, nV))])
        offsets = dict(plant_x=0, ctrl_x=n, plant_y=0, ctrl_y=n, plant_v=0, ctrl_v=m)
        return EnginePlan(sys, plant, ctrl, compiled, offsets, connect, feed, output,
                          f"fused loop of {plant.name!r} and {ctrl.name!r}, plant "
                          f"{compiled.source}")
    if not isinstance(sys, ct.InterconnectedSystem):
        raise NotCompilable(f"system {getattr(sys, 'name', sys)!r} ({type(sys).__name__}) "
                            "is neither a closed loop of a plant and a NeuralSMCController "
                            "nor a fused loop")
    blocks = list(sys.syslist)
    ctrls = [i for i, b in enumerate(blocks) if isinstance(b, NeuralSMCController)]
    if len(blocks) != 2 or len(ctrls) != 1:
        names = [f"{b.name!r} ({type(b).__name__})" for b in blocks]
        raise NotCompilable(f"system {sys.name!r}: the engine runs a plant and one "
                            f"NeuralSMCController; this loop has the blocks {', '.join(names)}")
    ic = ctrls[0]
    ip = 1 - ic
    plant, ctrl = blocks[ip], blocks[ic]
    _check_law(ctrl)
    compiled = _compiled_plant(plant)
    if plant.ninputs != ctrl.law.n:
        raise NotCompilable(f"plant {plant.name!r}: {plant.ninputs} inputs, but the "
                            f"controller drives {ctrl.law.n}")
    sampled = None
    if sys.dt:
        if not isinstance(plant, SampledPlant) or plant.dt != ctrl.dt:
            raise NotCompilable(f"system {sys.name!r}: a discrete loop runs compiled when "
                                "its plant is a sampled_plant and its controller has the "
                                "same dt")
        try:
            sampled = check_solver(plant.solver)
        except NotCompilable as exc:
            raise NotCompilable(f"sampled plant {plant.name!r}: its period solver: "
                                f"{exc}") from None
    offsets = dict(plant_x=sys.state_offset[ip], ctrl_x=sys.state_offset[ic],
                   plant_y=sys.output_offset[ip], ctrl_y=sys.output_offset[ic],
                   plant_v=sys.input_offset[ip], ctrl_v=sys.input_offset[ic])
    connect = np.array(sys.connect_map, dtype=float)
    rows = slice(offsets["ctrl_v"], offsets["ctrl_v"] + ctrl.ninputs)
    cols = slice(offsets["ctrl_y"], offsets["ctrl_y"] + ctrl.noutputs)
    if np.any(connect[rows, cols]):
        raise NotCompilable(f"controller {ctrl.name!r}: its inputs depend on its own outputs "
                            "(an algebraic loop through the controller)")
    return EnginePlan(sys, plant, ctrl, compiled, offsets, connect,
                      np.array(sys.input_map, dtype=float),
                      np.array(sys.output_map, dtype=float),
                      f"{'sampled-data ' if sampled else ''}interconnection of "
                      f"{plant.name!r} and {ctrl.name!r}, plant {compiled.source}",
                      sampled=sampled)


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


def _tolerances(opts, n, interval):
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


def _merged_params(sys, ctrl, params):
    """The params the controller sees, as python-control merges them."""
    if isinstance(sys, FusedClosedLoop):
        return {**sys.params, **(params or {})}
    return {**ctrl.params, **sys.params, **(params or {})}


def make_loop(p, T, U):
    """The :class:`~adaptive_nn_control.sim.loop.Loop` of a plan, for inputs U at times T."""
    o, ctrl, n = p.offsets, p.ctrl, p.ctrl.law.n
    ctrl_links, ctrl_gains = loop_kernel.links(p.connect, p.feed,
                                               slice(o["ctrl_v"], o["ctrl_v"] + ctrl.ninputs))
    plant_links, plant_gains = loop_kernel.links(p.connect, p.feed,
                                                 slice(o["plant_v"], o["plant_v"] + n))
    T = np.ascontiguousarray(T, dtype=float)
    return loop_kernel.Loop(
        plant_x=o["plant_x"], n_plant=p.plant.nstates, ctrl_x=o["ctrl_x"],
        n_ctrl=ctrl.nstates, plant_y=o["plant_y"], ctrl_y=o["ctrl_y"],
        n_ctrl_y=ctrl.noutputs, plant_v=o["plant_v"], ctrl_v=o["ctrl_v"],
        n_ctrl_v=ctrl.ninputs,
        n_y=p.connect.shape[1], n_v=p.connect.shape[0],
        output=np.ascontiguousarray(p.output), ctrl_links=ctrl_links, ctrl_gains=ctrl_gains,
        plant_links=plant_links, plant_gains=plant_gains, T=T,
        U=np.ascontiguousarray(U, dtype=float).reshape(-1, T.size),
        # a copy: a user plant's callback records a wrong shape in it (this run's own)
        plant_p=p.compiled.params.copy(), f_zero=np.zeros(n), G_zero=np.zeros((n, n)),
        xi_none=np.zeros(0), held=False)


def _outputs(sys, L, N):
    """Fresh arrays for the states, outputs (zeros) and inputs at N output times."""
    return (np.empty((sys.nstates, N)), np.zeros((L.output.shape[0], N)),
            np.empty((L.U.shape[0], N)))


def _response(sys, params, t, X, Y, U, success, message):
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


def _partial(sys, params, t_eval, X, Y, U, k, why):
    """The response up to the k-th output time, and where that is."""
    reached = f"t = {t_eval[k - 1]:.6g} s" if k else "its first output time"
    return _response(sys, params, t_eval[:k], X[:, :k], Y[:, :k], U[:, :k], False,
                     f"interrupted ({why}) after {reached}"), reached


@contextmanager
def _partial_on_interrupt(sys, params, t_eval, X, Y, U, filled):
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
        part, reached = _partial(sys, params, t_eval, X, Y, U, int(filled[0]),
                                 type(original).__name__)
        raise with_response(original, part, reached, sys.name) from None


def run(p, timepts, U, X0, params, solver, t_eval, max_evaluations=None, token=-1):
    """Integrate the plan's loop; ``(resp, rhs_evaluations, status, message, t_last, fault)``.

    ``t_last``: the end of the last accepted step (where a failed run
    stopped); ``fault``: after a non-finite value (status -3), ``(t, X)``
    of the first stage whose derivative was not finite; after a user
    function's wrong shape (status :data:`SHAPE_FAULT`), its
    :class:`~adaptive_nn_control._checks.ShapeError`; else None.

    ``timepts``, ``U`` (inputs x time points), ``X0`` and ``t_eval`` are
    checked already (:func:`~adaptive_nn_control.sim.checks.check_signals`,
    :func:`~adaptive_nn_control.sim.checks.check_t_eval`). The response is
    what :func:`control.input_output_response` returns for the same call
    (its time points, states, outputs and inputs).
    """
    if p.sampled is not None:
        return _run_sampled(p, timepts, U, X0, params, t_eval, max_evaluations, token)
    sys, ctrl, law = p.sys, p.ctrl, p.ctrl.law
    method, opts = check_solver(solver)
    n_states = sys.nstates
    rtol, atol, max_step, first_step = _tolerances(
        opts, n_states, float(timepts[-1]) - float(timepts[0]))
    T = np.ascontiguousarray(timepts, dtype=float)
    t_eval = T if t_eval is None else np.ascontiguousarray(t_eval, dtype=float)
    P = law.parse_params(_merged_params(sys, ctrl, params))["kernel"]
    L = make_loop(p, T, U)
    F, S = law.feature_map, law.spec
    y0 = np.ascontiguousarray(X0, dtype=float)
    R = rk.work(method, y0.size)
    X, Y, Uo = _outputs(sys, L, t_eval.size)
    Ls, Fs, Ss, Ps, Ws, Rs = as_structs(L, F, S, P, loop_kernel.loop_work(L, F, S), R)
    plant_fn = p.compiled.callback
    rhs_fn, law_fn = loop_kernel.pointers(Ls, Fs, Ss, Ps, plant_fn, Ws)
    args = (Ls, Fs, Ss, Ps, plant_fn, Ws, Rs, rhs_fn, law_fn, float(T[0]), float(T[-1]), y0,
            t_eval, X, Y, Uo, rtol, atol, max_step, first_step, int(max_evaluations or 0),
            token)
    with _partial_on_interrupt(sys, params, t_eval, X, Y, Uo, R.filled):
        _compile(rk.solve, args, (rhs_fn, law_fn), token)
        status, X, Y, Uo, n_eval, nfev, steps = rk.solve(*args)
    message = None if status == 0 else rk.STATUS_MESSAGES[status]
    resp = _response(sys, params, t_eval[:n_eval], X[:, :n_eval], Y[:, :n_eval],
                     Uo[:, :n_eval], status == 0, message)
    t_last = float(steps[-1]) if steps.size else float(T[0])
    fault = (float(R.fault[0]), R.y_stage.copy()) if status == -3 else None
    status, message, fault = _shape_fault(p, L, status, message, fault)
    return resp, int(nfev), status, message, t_last, fault


def _compile(integrator, args, pointers, token):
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


def _shape_fault(p, L, status, message, fault):
    """``(status, message, fault)``, or :data:`SHAPE_FAULT` and the ShapeError if the plant's
    callback recorded one in its ``p`` (its NaN derivative stopped the run)."""
    shape = p.compiled.shape_fault(L.plant_p, p.plant.name)
    if shape is None:
        return status, message, fault
    return SHAPE_FAULT, str(shape), shape


def _run_sampled(p, timepts, U, X0, params, t_eval, max_evaluations, token):
    """:func:`run` for a sampled-data loop: one sample at each time of ``t_eval``.

    As :func:`control.input_output_response` steps a discrete system: at
    each sample the state, the inputs and the outputs are stored, then the
    state is advanced one period (the controller by its update, the plant
    by integrating the period with its input held). ``rhs_evaluations``
    counts the updates, one per sample, as python-control's count of a
    discrete loop does.
    """
    sys, ctrl, law = p.sys, p.ctrl, p.ctrl.law
    method, opts = p.sampled
    Ts = float(sys.dt)
    n_plant = p.plant.nstates
    rtol, atol, max_step, first_step = _tolerances(opts, n_plant, Ts)
    T = np.ascontiguousarray(timepts, dtype=float)
    t_eval = T if t_eval is None else np.ascontiguousarray(t_eval, dtype=float)
    P = law.parse_params(_merged_params(sys, ctrl, params))["kernel"]
    L = make_loop(p, T, U)
    held = L._replace(plant_x=0, held=True)
    F, S = law.feature_map, law.spec
    R = rk.work(method, n_plant)
    X, Y, Uo = _outputs(sys, L, t_eval.size)
    filled = np.zeros(1, dtype=np.int64)
    Ls, Hs, Fs, Ss, Ps, Ws, Rs = as_structs(L, held, F, S, P, loop_kernel.loop_work(L, F, S),
                                            R)
    plant_fn = p.compiled.callback
    rhs_fn, law_fn = loop_kernel.pointers(Ls, Fs, Ss, Ps, plant_fn, Ws)
    args = (Ls, Hs, Fs, Ss, Ps, plant_fn, Ws, Rs, rhs_fn, law_fn, t_eval, X, Y, Uo, filled,
            np.ascontiguousarray(X0, dtype=float), Ts, rtol, atol, max_step, first_step,
            int(max_evaluations or 0), int(p.plant.max_period_evaluations), token)
    with _partial_on_interrupt(sys, params, t_eval, X, Y, Uo, filled):
        _compile(sampled_kernel.solve, args, (rhs_fn, law_fn), token)
        status, X, Y, Uo, n_eval, periods, t_fault, X_fault = sampled_kernel.solve(*args)
    message = (None if status == 0 else
               period_budget_spent(p.plant.max_period_evaluations)
               if status == sampled_kernel.PERIOD_SPENT else rk.STATUS_MESSAGES[status])
    resp = _response(sys, params, t_eval[:n_eval], X[:, :n_eval], Y[:, :n_eval],
                     Uo[:, :n_eval], status == 0, message)
    t_last = float(t_eval[max(n_eval - 1, 0)])
    fault = None
    if status == -3:
        # at a sample (the law) python-control's diagnosis names the signal; inside a
        # period (the plant, its input held) the period is said
        o = p.offsets["plant_x"]
        within = ((t_last, Ts, X[o:o + n_plant, n_eval - 1].copy(), Uo[:, n_eval - 1].copy())
                  if float(t_fault) != t_last else None)
        fault = (float(t_fault), X_fault, within)
    status, message, fault = _shape_fault(p, L, status, message, fault)
    return resp, int(periods), status, message, t_last, fault
