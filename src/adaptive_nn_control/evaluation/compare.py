"""Comparison runner: several controllers, several scenarios, one table.

A *scenario* is a truth plant plus the *designer's model* that the
model-based baselines are designed on. A *controller spec* builds its block
from the scenario (the neural controllers ignore the model and use only
their bounds on G). Every block has the same signals (plant outputs,
``xd[i]``, ``xd_dot[i]`` in; plant input labels out), so one closed-loop
builder and one reference serve them all. Each run goes through
:func:`~adaptive_nn_control.simulate` (the compiled engine where it can run
the loop, else ``ct.input_output_response``) with the solver settings its
controller needs, and a spec with ``levels`` is built at any of them
(:meth:`ControllerSpec.make`): the effort-matched comparison of
:mod:`.effort` runs every level, :func:`run_comparison` the nominal one.
"""

import csv
import io
import json
import time
import traceback
from dataclasses import dataclass, field

import control as ct
import numpy as np

from .._checks import real_array, real_scalar
from ..law.controller import NeuralSMCController, closed_loop
from ..studies.paper_sweep import evaluation_budget
from .metrics.tracking import tracking_metrics
from ..plants import control_affine_plant
from ..plants._portable import Portable
from ..sim._table import json_value
from ..sim.simulate import DEFAULT_SOLVER, SOLVE_IVP_METHODS, simulate

__all__ = ["Scenario", "ControllerSpec", "ComparisonTable", "run_comparison", "run_one",
           "with_effectiveness_loss", "scaled_model", "verdict", "plot_overlay"]

#: Columns of a table that are not metrics.
LABEL_COLUMNS = ("scenario", "controller", "success", "engine", "message")

#: The labels used in tables and files.
LABELS = ("neural", "lqr", "gainsched-lqr", "fixed-smc", "neural-no-sliding")


def _check_label(value, argname):
    if not isinstance(value, str) or not value:
        raise TypeError(f"{argname}: expected a non-empty string; received {value!r}")
    return value


def _check_plant(plant, argname="plant"):
    """A control-affine plant (it has ``f`` and ``G``), as from control_affine_plant."""
    if not (isinstance(plant, ct.NonlinearIOSystem) and callable(getattr(plant, "f", None))
            and callable(getattr(plant, "G", None))):
        raise TypeError(f"{argname}: expected a ControlAffinePlant (from control_affine_plant "
                        f"or paper_plant); received {type(plant).__name__}")
    return plant


def _finite_real(value, argname, what="a finite number"):
    return real_scalar(value, argname, what)


def _time(value, argname):
    """A real time (inf allowed: never); not NaN."""
    return real_scalar(value, argname, "a time (a number)", finite=False)


def _real_array(value, argname, what):
    return real_array(value, argname, what, finite=True)



@dataclass
class Scenario:
    """A truth plant and the designer's model of it.

    ``reference`` (``reference(t) -> (xd, xd_dot)``) and ``x0`` are
    optional: a :class:`~adaptive_nn_control.studies.effort.Study` uses them
    instead of its own, for a scenario that needs another operating range.
    """

    name: str
    plant: object
    model: object
    description: str = ""
    reference: object = None
    x0: object = None

    def __post_init__(self):
        _check_label(self.name, "name")
        for obj, nm in ((self.plant, "plant"), (self.model, "model")):
            if not isinstance(obj, ct.NonlinearIOSystem) and not (nm == "model" and obj is None):
                raise TypeError(f"{nm}: expected a plant block (a control.NonlinearIOSystem, "
                                f"e.g. from control_affine_plant); received "
                                f"{type(obj).__name__}")
        if self.model is not None and self.model.nstates != self.plant.nstates:
            raise ValueError(f"model: expected {self.plant.nstates} states like the plant; "
                             f"received {self.model.nstates}")
        if not isinstance(self.description, str):
            raise TypeError(f"description: expected a string; received "
                            f"{type(self.description).__name__}")
        if self.reference is not None and not callable(self.reference):
            raise TypeError(f"reference: expected None or a callable reference(t) -> (xd, "
                            f"xd_dot); received {type(self.reference).__name__}")
        if self.x0 is not None:
            n = self.plant.nstates
            self.x0 = real_array(self.x0, "x0", "the initial plant state (numbers)",
                                 finite=True)
            if self.x0.shape != (n,):
                raise ValueError(f"x0: expected shape ({n},) like the plant's state; "
                                 f"received shape {self.x0.shape}")


@dataclass
class ControllerSpec:
    """How to build one controller for a scenario, and how to simulate it.

    Parameters
    ----------
    label : str
    build : callable
        ``build(scenario) -> block`` for a single-tuning spec (no ``levels``);
        ``build(scenario, level) -> block`` when ``levels`` is given, level
        1 being the nominal tuning.
    solver : dict
        solve_ivp settings (``method``, ``rtol``, ...).
    levels : sequence of float, optional
        The aggressiveness levels the effort-matched comparison runs (each
        > 0, distinct, 1 among them): multipliers of the nominal tuning,
        whose meaning ``knob`` states.
    knob : str
        What a level scales, in words (e.g. ``"k and c"``).
    uses_model : bool
        False if ``build`` never reads ``scenario.model`` (the neural
        controllers): scenarios that differ only in the model share its runs.
    """

    label: str
    build: object
    solver: dict = field(default_factory=lambda: dict(DEFAULT_SOLVER))
    levels: tuple = None
    knob: str = ""
    uses_model: bool = True

    def __post_init__(self):
        _check_label(self.label, "label")
        if not callable(self.build):
            raise TypeError(f"build: expected a callable build(scenario) -> block; received "
                            f"{type(self.build).__name__}")
        if not isinstance(self.solver, dict):
            raise TypeError(f"solver: expected a dict of solve_ivp settings (method, rtol, "
                            f"...); received {type(self.solver).__name__}")
        self.solver = dict(self.solver)     # the spec's own: the caller's dict is not kept
        method = self.solver.get("method", "RK45")
        if isinstance(method, str) and method not in SOLVE_IVP_METHODS:
            raise ValueError(f"solver['method']: expected one of {list(SOLVE_IVP_METHODS)}; "
                             f"received {method!r}")
        for key in ("rtol", "atol"):
            if key in self.solver:
                tol = _real_array(self.solver[key], f"solver[{key!r}]", "a number > 0")
                if np.any(tol <= 0):
                    raise ValueError(f"solver[{key!r}]: expected a value > 0; received "
                                     f"{self.solver[key]!r}")
        if self.levels is not None:
            what = "distinct levels > 0, 1 among them (1-D)"
            lev = _real_array(self.levels, "levels", what)
            if lev.ndim != 1 or lev.size == 0 or np.any(lev <= 0) or \
                    np.unique(lev).size != lev.size or 1.0 not in lev:
                raise ValueError(f"levels: expected {what}; received {self.levels!r}")
            self.levels = tuple(float(v) for v in np.sort(lev))
        if not isinstance(self.knob, str):
            raise TypeError(f"knob: expected a string; received {type(self.knob).__name__}")
        if not isinstance(self.uses_model, bool):
            raise TypeError(f"uses_model: expected True or False; received "
                            f"{self.uses_model!r}")

    @property
    def sweep_levels(self):
        """The levels an effort sweep runs: ``levels``, or ``(1.0,)`` for a single tuning."""
        return (1.0,) if self.levels is None else self.levels

    def make(self, scenario, level=1.0):
        """The controller block for ``scenario`` at ``level`` (1: the nominal tuning)."""
        level = real_scalar(level, "level", "a finite level > 0", low=0.0, strict=True)
        if self.levels is None and level != 1.0:
            raise ValueError(f"level: spec {self.label!r} has a single tuning (no "
                             f"levels); received level {level!r}")
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario: expected a Scenario; received "
                            f"{type(scenario).__name__}")
        if self.levels is None:
            return self.build(scenario)
        return self.build(scenario, level)


# -- the study plants' functions: small classes holding their data, so plants pickle --

class _ScaledFrom(Portable):
    """``fun(t, x, params)``, times ``factor`` from ``t_start`` on."""

    def __init__(self, fun, t_start, factor):
        self.fun, self.t_start, self.factor = fun, t_start, factor

    def __call__(self, t, x, params):
        return (self.factor if t >= self.t_start else 1.0) * self.fun(t, x, params)


class _Scaled(Portable):
    """``scale * fun(t, x, params)``, elementwise."""

    def __init__(self, fun, scale):
        self.fun, self.scale = fun, scale

    def __call__(self, t, x, params):
        return self.scale * self.fun(t, x, params)


class _LinearF:
    """``f(t, x, params) = A x``."""

    def __init__(self, A):
        self.A = A

    def __call__(self, t, x, params):
        return self.A @ x


def with_effectiveness_loss(plant, t_loss, factor, name=None):
    """The plant with its control effectiveness G scaled by ``factor`` from ``t_loss`` on.

    Actuator damage, the classic flight-control case: ``G(t, x) = eta(t) G(x)``
    with ``eta = 1`` before ``t_loss`` and ``factor`` after.
    """
    _check_plant(plant)
    t_loss = _time(t_loss, "t_loss")
    factor = _finite_real(factor, "factor", "a finite value > 0")
    if not factor > 0:
        raise ValueError(f"factor: expected a finite value > 0; received {factor!r}")

    if getattr(plant, "order", 1) == 2:
        from ..plants.mechanical import mechanical_plant
        return mechanical_plant(plant.f, _ScaledFrom(plant.G, t_loss, factor), plant.ninputs,
                                states=plant.state_labels, inputs=plant.input_labels,
                                name=name or plant.name, params=dict(plant.params),
                                truth=plant.truth)
    return control_affine_plant(plant.f, _ScaledFrom(plant.G, t_loss, factor), plant.nstates,
                                states=plant.state_labels, inputs=plant.input_labels,
                                name=name or plant.name, params=dict(plant.params),
                                truth=plant.truth)


def scaled_model(plant, f_scale=None, G_scale=None, A=None, name=None):
    """A designer's model: the plant with f and G scaled elementwise.

    For the paper's plant, pass ``A`` (the model's own A matrix) to replace
    f entirely; ``G_scale`` multiplies G(x) elementwise.
    """
    _check_plant(plant)
    n = plant.nstates
    Gs = np.ones((n, n)) if G_scale is None else _real_array(
        G_scale, "G_scale", f"a number or an ({n}, {n}) array")
    fs = np.ones(n) if f_scale is None else _real_array(
        f_scale, "f_scale", f"a number or an array of {n} numbers")
    if Gs.shape not in ((), (n, n)):
        raise ValueError(f"G_scale: expected a number or shape ({n}, {n}); received shape "
                         f"{Gs.shape}")
    if fs.shape not in ((), (n,)):
        raise ValueError(f"f_scale: expected a number or shape ({n},); received shape "
                         f"{fs.shape}")
    if A is not None:
        A = _real_array(A, "A", f"an ({n}, {n}) matrix")
        if A.shape != (n, n):
            raise ValueError(f"A: expected shape ({n}, {n}); received shape {A.shape}")
        f = _LinearF(A)
    else:
        f = _Scaled(plant.f, fs)
    return control_affine_plant(f, _Scaled(plant.G, Gs), n, states=plant.state_labels,
                                inputs=plant.input_labels, name=name or f"{plant.name}_model",
                                params=dict(plant.params))


class ComparisonTable(list):
    """A list of records (dicts), with markdown, CSV and JSON export."""

    columns = ("scenario", "controller", "success", "rms_error_last_third", "rms_error",
               "iae", "ise", "itae", "peak_error", "control_energy", "peak_control",
               "chattering_index",
               "settling_time", "rhs_evaluations", "engine", "wall_time_s", "message")

    def to_markdown(self):
        cols = [c for c in self.columns if c != "message"]
        out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for r in self:
            out.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
        failed = [r for r in self if not r["success"]]
        if failed:
            out.append("")
            for r in failed:
                out.append(f"- {r['controller']} / {r['scenario']} failed: {r['message']}")
        return "\n".join(out) + "\n"

    def to_csv(self):
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(self.columns), extrasaction="ignore")
        w.writeheader()
        for r in self:
            w.writerow({c: r.get(c) for c in self.columns})
        return buf.getvalue()

    def to_json(self):
        """The records as strict JSON, non-finite numbers as null like a sweep's table (a run
        that never settles has ``settling_time`` inf; JSON has no inf)."""
        rows = [{k: json_value(v) for k, v in r.items()} for r in self]
        return json.dumps(rows, indent=2, default=_json_default, allow_nan=False)


def verdict(table, metric="rms_error_last_third", subject="neural", rivals=None):
    """Plain-words ranking per scenario: where ``subject`` wins and where it loses.

    ``rivals`` (labels) restricts the field to ``subject`` and those
    controllers; None ranks all of them. Returns markdown bullets.
    """
    if not isinstance(metric, str):
        raise TypeError(f"metric: expected a column name; received {metric!r}")
    missing = [r.get("controller") for r in table if r.get("success") and metric not in r]
    if missing:
        raise ValueError(f"metric: {metric!r} is not a metric of the table; expected one of "
                         f"{[c for c in ComparisonTable.columns if c not in LABEL_COLUMNS]}")
    lines = []
    for sc in dict.fromkeys(r["scenario"] for r in table):
        ok = sorted((r for r in table if r["scenario"] == sc and r["success"]
                     and (rivals is None or r["controller"] in (subject, *rivals))),
                    key=lambda r: r[metric])
        mine = next((r for r in ok if r["controller"] == subject), None)
        if not ok or mine is None:
            lines.append(f"- {sc}: {subject} has no successful run")
            continue
        rank = ok.index(mine) + 1
        best = ok[0]
        if best is mine:
            runner = ok[1] if len(ok) > 1 else None
            tail = (f", {runner[metric] / mine[metric]:.2g}x better than the next, "
                    f"{runner['controller']} ({runner[metric]:.3g})") if runner else ""
            lines.append(f"- {sc}: **{subject} wins** ({metric} {mine[metric]:.3g}{tail})")
        else:
            lines.append(f"- {sc}: {subject} **loses**, rank {rank} of {len(ok)} "
                         f"({mine[metric]:.3g}); best is {best['controller']} "
                         f"({best[metric]:.3g}, {mine[metric] / best[metric]:.2g}x smaller)")
    return lines


def _fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def signal_layout(plant):
    """``(m, nx, rows)``: the tracked channels (the plant's inputs), its states, the reference's rows.

    A first-order plant tracks its n states with the reference ``[xd;
    xd_dot]`` (2 n rows); a mechanical plant its m positions, 2 m states,
    with ``[qd; qd_dot; qd_ddot]`` (3 m rows).
    """
    m = plant.ninputs
    return m, plant.nstates, (getattr(plant, "order", 1) + 1) * m


def _block_initial_state(block):
    if isinstance(block, NeuralSMCController):
        return block.initial_state()
    return np.zeros(block.nstates)      # LQR integrators start at zero


def run_one(sc, spec, timepts, inputs, x0, max_evaluations, level=1.0):
    """One (scenario, controller, level) record; a failure is a record, never an exception.

    Any exception from the build (``spec.make``, the closed loop, the
    initial state) or from the run (the simulation, the metrics) becomes
    ``success=False`` with a ``message`` that names the exception, the stage,
    the controller, the level and the scenario, and the traceback under
    ``_traceback``.
    """
    m, nx, _ = signal_layout(sc.plant)
    rec = {"scenario": sc.name, "controller": spec.label, "level": level, "success": False,
           "message": "", "solver": dict(spec.solver)}
    t0 = time.perf_counter()
    at = "" if spec.levels is None else f" at level {level:g}"
    stage = f"while building controller {spec.label!r}{at} for scenario {sc.name!r}"
    try:
        block = spec.make(sc, level)
        cl = closed_loop(sc.plant, block)
        X0 = np.concatenate([np.asarray(x0, float), _block_initial_state(block)])
        stage = f"while running controller {spec.label!r}{at} on scenario {sc.name!r}"
        with np.errstate(over="ignore", invalid="ignore"):   # a divergence is the record
            resp, info = simulate(cl, timepts, inputs, X0, solver=spec.solver,
                                  max_evaluations=max_evaluations)
        e = np.asarray(resp.outputs[:m]) - inputs[:m]      # the states', or the positions'
        u = np.asarray(resp.outputs[nx:nx + m])            # the controller's first outputs
        m = tracking_metrics(timepts, e, u)
        rec.update(m.as_dict())
        rec.update(success=True, rhs_evaluations=info["rhs_evaluations"],
                   engine=info["engine"], _time=timepts, _error=e)
    except Exception as exc:            # noqa: BLE001 - one run's failure is its own record
        rec["message"] = f"{type(exc).__name__}: {exc} ({stage})"
        rec["_traceback"] = traceback.format_exc()
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def run_comparison(scenarios, controllers, timepts, inputs, x0, progress=None,
                   max_evaluations="auto"):
    """Run every controller on every scenario; return a :class:`ComparisonTable`.

    A run that fails, in its controller's build or in its simulation, is a
    record with ``success=False`` and the reason; the other runs go on, and
    every finished record is kept.

    Parameters
    ----------
    scenarios : list of Scenario
    controllers : list of ControllerSpec
    timepts, inputs : array_like
        Time grid and reference ``[xd; xd_dot]`` (2n, T), shared by all.
    x0 : array_like
        Initial plant state.
    progress : callable, optional
        Called with a one-line message after each run.
    max_evaluations : 'auto', int or None
        Budget of right-hand-side evaluations of each run; a run that needs
        more fails (a record, not an exception) instead of running on.
        'auto' (default): 20 000 per simulated second, at least 100 000
        (:func:`~adaptive_nn_control.studies.paper_sweep.evaluation_budget`;
        the paper's comparison needs at most about 330 per second); None:
        no budget. The runs are in this process, one after the other, so
        the evaluation budget is the only limit on a run.

    Returns
    -------
    table : ComparisonTable
        One record per (scenario, controller), in that order (scenarios
        outer). A successful record has the metrics of
        :func:`~adaptive_nn_control.studies.metrics.tracking_metrics` on the
        tracking error and the applied control, ``success=True``,
        ``rhs_evaluations``, ``engine`` and ``wall_time_s``, and keeps
        ``_time``, ``_error`` (n, T) for the overlay figures (dropped by the
        exports). A failed record has ``scenario``, ``controller``,
        ``success=False``, ``wall_time_s`` and ``message``
        (``"<Exception>: <why> (while building controller 'x' for scenario
        's')"``, or ``while running ... on ...``), no metrics (blank in the
        exports, skipped by :func:`verdict` and :func:`plot_overlay`) and
        the traceback under ``_traceback``.
    """
    scenarios = _check_list(scenarios, Scenario, "scenarios")
    controllers = _check_list(controllers, ControllerSpec, "controllers")
    timepts = _real_array(timepts, "timepts", "a 1-D array of times")
    if timepts.ndim != 1 or timepts.size < 2 or not np.all(np.diff(timepts) > 0):
        raise ValueError(f"timepts: expected a strictly increasing 1-D array of at least 2 "
                         f"times; received shape {timepts.shape}")
    inputs = _real_array(inputs, "inputs", "an array [xd; xd_dot] of shape (2n, T)")
    x0 = _real_array(x0, "x0", "the initial plant state (numbers)")
    for sc in scenarios:
        _, n, rows = signal_layout(sc.plant)
        if inputs.shape != (rows, timepts.size):
            what = "[xd; xd_dot]" if rows == 2 * n else "[qd; qd_dot; qd_ddot]"
            raise ValueError(f"inputs: expected shape ({rows}, {timepts.size}) ({what} of "
                             f"scenario {sc.name!r}, one column per time point); received "
                             f"shape {inputs.shape}")
        if x0.shape != (n,):
            raise ValueError(f"x0: expected shape ({n},) for scenario {sc.name!r}; received "
                             f"shape {x0.shape}")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: expected None or a callable of one message; received "
                        f"{type(progress).__name__}")
    budget = evaluation_budget(timepts[-1] - timepts[0], max_evaluations)
    table = ComparisonTable()
    for sc in scenarios:
        for spec in controllers:
            rec = run_one(sc, spec, timepts, inputs, x0, budget)
            table.append(rec)
            if progress:
                status = (f"rms_last_third={rec['rms_error_last_third']:.4g}"
                          if rec["success"] else f"FAILED: {rec['message']}")
                progress(f"{sc.name:>20s} {spec.label:>18s}: {status} "
                         f"({rec['wall_time_s']:.1f} s, {rec.get('engine', 'no')} engine)")
    return table


def _check_list(items, cls, argname):
    if isinstance(items, cls):
        raise TypeError(f"{argname}: expected a list of {cls.__name__}; received one "
                        f"{cls.__name__} (wrap it in a list)")
    try:
        items = list(items)
    except TypeError:
        raise TypeError(f"{argname}: expected a list of {cls.__name__}; received "
                        f"{type(items).__name__}") from None
    for i, it in enumerate(items):
        if not isinstance(it, cls):
            raise TypeError(f"{argname}[{i}]: expected a {cls.__name__}; received "
                            f"{type(it).__name__}")
    return items


def _export(table):
    return ComparisonTable({k: v for k, v in r.items() if not k.startswith("_")} for r in table)


def plot_overlay(table, scenario, ax=None):
    """Tracking error |e(t)| of every controller in one scenario, overlaid."""
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(figsize=(8, 4))
    for r in table:
        if r["scenario"] == scenario and r["success"]:
            ax.semilogy(r["_time"], np.linalg.norm(r["_error"], axis=0) + 1e-12,
                        label=r["controller"], lw=1.2)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|e|")
    ax.set_title(f"Tracking error, scenario {scenario}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return ax
