"""Effort-matched comparison: every controller over a range of its aggressiveness.

A :class:`Study` is one plant's comparison: its scenarios (truth plant and
designer's model, and optionally a reference and initial state of their
own), its controllers (:class:`~adaptive_nn_control.ControllerSpec`, each
with the ``levels`` of its aggressiveness knob), the reference and the
horizon. :func:`effort_sweep` runs every controller at every level on every
scenario, on the sweep's process pool
(:func:`~adaptive_nn_control.run_sweep`), and returns an
:class:`EffortTable`: one record per run, with the tracking error (RMS over
the last third, IAE over the whole run) and the control effort (energy,
peak |u|, chattering index). :meth:`EffortTable.fronts` gives each
controller's Pareto front (:mod:`.pareto`) per scenario, and
:meth:`EffortTable.verdict` compares a subject against every rival at equal
effort.

The levels are multipliers of a controller's nominal tuning (level 1): for
the neural controllers the gains ``k`` and ``c`` together (both poles of the
sliding dynamics scale with the level); for LQR ``Q`` and ``Qi`` by the
level squared against ``R`` (the closed-loop bandwidth grows roughly with
the level). So level 2 asks each controller for about twice the bandwidth.

Controllers that never read the designer's model (``uses_model=False``:
the neural controllers) are run once per distinct plant, reference and
initial state, and their record is shared by the scenarios that differ
only in the model (truth-known and model-mismatch), marked ``shared_run``.
"""

import pickle
from dataclasses import dataclass, field

import numpy as np

from .._checks import flag, name_string, real_array, real_scalar
from ..sim.sweep import run_sweep
from ..sim.budget import MAX_GRID_POINTS, check_grid, evaluation_budget
from .compare import run_one
from .comparison_table import ComparisonTable
from .specs import ControllerSpec, Scenario, _check_list
from .pareto import Front, compare_fronts

__all__ = ["Study", "EffortTable", "effort_sweep", "effort_run", "ERROR_METRIC",
           "ERROR_METRICS", "EFFORT_METRICS", "MAX_GRID_POINTS"]

#: The error metric of the fronts: RMS of |e| over the last third.
ERROR_METRIC = "rms_error_last_third"

#: The error metrics a front may be drawn on (the tracking-error fields of the records).
ERROR_METRICS = ("rms_error_last_third", "rms_error", "iae", "ise", "itae", "peak_error")

#: The effort metrics, each with its name in words.
EFFORT_METRICS = {"control_energy": "control energy", "peak_control": "peak |u|",
                  "chattering_index": "chattering"}


@dataclass
class Study:
    """One plant's effort-matched comparison.

    Parameters
    ----------
    name : str
        Label in tables and file names (e.g. ``"paper"``).
    scenarios : list of Scenario
    controllers : list of ControllerSpec
        Each with ``levels`` (a single-tuning spec runs at its one tuning).
    reference : callable
        ``reference(t) -> (xd, xd_dot)``, arrays of shape (n, len(t)); a
        scenario's own ``reference`` replaces it.
    x0 : array_like, shape (n,)
        Initial plant state (a scenario's own ``x0`` replaces it).
    T : float
        Final time in s; the grid is ``0, dt, ..., T``.
    dt : float
        Grid step of the reference and of the recorded outputs.
    description : str
    extras : dict
        Anything the study's commands need besides (e.g. ``"domain"``).

    Every scenario's reference is evaluated on the grid at construction, so
    a reference of the wrong shape, or not finite, fails here and not in
    every run.
    """

    name: str
    scenarios: list
    controllers: list
    reference: object
    x0: object
    T: float
    dt: float = 0.01
    description: str = ""
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        name_string(self.name, "name")
        self.scenarios = _check_list(self.scenarios, Scenario, "scenarios")
        self.controllers = _check_list(self.controllers, ControllerSpec, "controllers")
        for items, nm, key in ((self.scenarios, "scenarios", "name"),
                               (self.controllers, "controllers", "label")):
            names = [getattr(it, key) for it in items]
            if not names:
                raise ValueError(f"{nm}: expected at least one; received none")
            dup = sorted({x for x in names if names.count(x) > 1})
            if dup:
                raise ValueError(f"{nm}: expected distinct {key}s; received {dup} twice")
        if not callable(self.reference):
            raise TypeError(f"reference: expected a callable reference(t) -> (xd, xd_dot); "
                            f"received {type(self.reference).__name__}")
        self.T = real_scalar(self.T, "T", "a final time > 0 (s)", low=0.0, strict=True)
        self.dt = real_scalar(self.dt, "dt", "a grid step > 0 (s)", low=0.0, strict=True)
        if not self.dt < self.T:
            raise ValueError(f"dt: expected a step smaller than T = {self.T:g}; received "
                             f"{self.dt:g}")
        check_grid(self.T, self.dt, "dt")
        if not isinstance(self.description, str):
            raise TypeError(f"description: expected a string; received "
                            f"{type(self.description).__name__}")
        if not isinstance(self.extras, dict):
            raise TypeError(f"extras: expected a dict; received {type(self.extras).__name__}")
        self.x0 = real_array(self.x0, "x0", "the initial plant state (numbers)", finite=True)
        for sc in self.scenarios:
            n = sc.plant.nstates
            x0 = self.x0 if sc.x0 is None else sc.x0
            if np.shape(x0) != (n,):
                raise ValueError(f"x0: expected shape ({n},) for scenario {sc.name!r}; "
                                 f"received shape {np.shape(x0)}")
            self.setting(sc)

    @property
    def timepts(self):
        return np.linspace(0.0, self.T, int(round(self.T / self.dt)) + 1)

    def setting(self, scenario):
        """``(timepts, inputs, x0)`` of a scenario: its reference ``[xd; xd_dot]`` and start.

        For a mechanical plant the reference gives ``(qd, qd_dot, qd_ddot)``
        and ``inputs`` is ``[qd; qd_dot; qd_ddot]``.
        """
        t = self.timepts
        ref = self.reference if scenario.reference is None else scenario.reference
        n = scenario.plant.ninputs
        k = getattr(scenario.plant, "order", 1) + 1     # arrays the reference returns
        names = "a pair (xd, xd_dot)" if k == 2 else "a triple (qd, qd_dot, qd_ddot)"
        what = (f"{names} of finite arrays of shape ({n}, {t.size}) each for "
                f"scenario {scenario.name!r}")
        try:
            out = ref(t)
        except Exception as exc:
            raise ValueError(f"reference: expected {what}; calling it on the grid raised "
                             f"{type(exc).__name__}: {exc}") from exc
        if not isinstance(out, (tuple, list)) or len(out) != k:
            raise ValueError(f"reference: expected {what}; received "
                             f"{type(out).__name__}" + (f" of length {len(out)}" if
                                                        isinstance(out, (tuple, list)) else ""))
        parts = [real_array(v, "reference", what) for v in out]
        if any(v.size != n * t.size for v in parts):
            raise ValueError(f"reference: expected {what}; received shapes "
                             + " and ".join(str(v.shape) for v in parts))
        inputs = np.vstack([v.reshape(n, -1) for v in parts])
        if not np.all(np.isfinite(inputs)):
            bad = np.flatnonzero(~np.all(np.isfinite(inputs), axis=0))[0]
            raise ValueError(f"reference: expected {what}; received a non-finite value at "
                             f"t = {t[bad]:g} s")
        x0 = (self.x0 if scenario.x0 is None else scenario.x0).copy()
        return t, inputs, x0

    def scenario(self, name):
        for sc in self.scenarios:
            if sc.name == name:
                return sc
        raise ValueError(f"scenario: expected one of {[s.name for s in self.scenarios]}; "
                         f"received {name!r}")

    def controller(self, label):
        for spec in self.controllers:
            if spec.label == label:
                return spec
        raise ValueError(f"controller: expected one of {[c.label for c in self.controllers]}; "
                         f"received {label!r}")


def effort_run(study, scenario, controller, level, max_evaluations="auto", keep_error=False):
    """One run of an effort sweep: a module-level function, so a process pool can send it.

    Returns the record of :func:`~adaptive_nn_control.evaluation.compare.run_one`
    (metrics, or ``success=False`` with the message), without the time
    series unless ``keep_error``.
    """
    keep_error = flag(keep_error, "keep_error")
    sc = study.scenario(scenario)
    spec = study.controller(controller)
    t, inputs, x0 = study.setting(sc)
    budget = evaluation_budget(t[-1] - t[0], max_evaluations)
    rec = run_one(sc, spec, t, inputs, x0, budget, level=level)
    for key in ("scenario", "controller", "level"):     # the run's parameters, not metrics
        rec.pop(key, None)
    if not keep_error:
        rec.pop("_time", None)
        rec.pop("_error", None)
    return rec


def _run_key(study, sc, spec, level):
    """Runs with equal keys are the same run: a spec that ignores the model, on one plant."""
    if spec.uses_model:
        return (sc.name, spec.label, level)
    ref = study.reference if sc.reference is None else sc.reference
    x0 = tuple(study.x0 if sc.x0 is None else np.asarray(sc.x0, float))
    return (id(sc.plant), id(ref), x0, spec.label, level)


class EffortTable(ComparisonTable):
    """The records of :func:`effort_sweep`: one per (scenario, controller, level)."""

    columns = ("study", "scenario", "controller", "level", "success", "rms_error_last_third",
               "iae", "rms_error", "control_energy", "peak_control", "chattering_index",
               "peak_error", "settling_time", "rhs_evaluations", "engine", "shared_run",
               "wall_time_s", "message")

    def scenarios(self):
        return list(dict.fromkeys(r["scenario"] for r in self))

    def controllers(self):
        return list(dict.fromkeys(r["controller"] for r in self))

    def fronts(self, scenario, effort="control_energy", error=ERROR_METRIC):
        """Each controller's :class:`~adaptive_nn_control.evaluation.pareto.Front` in a scenario."""
        _check_metric(effort, "effort", EFFORT_METRICS)
        _check_metric(error, "error", ERROR_METRICS)
        _check_metric(scenario, "scenario", self.scenarios())
        out = {}
        for label in self.controllers():
            rows = [r for r in self if r["scenario"] == scenario and r["controller"] == label
                    and r["success"]]
            out[label] = Front(label, [r[effort] for r in rows], [r[error] for r in rows],
                               levels=[r["level"] for r in rows])
        return out

    def front_rows(self, scenario, effort="control_energy", error=ERROR_METRIC):
        """The points on the fronts of a scenario, as records (for the Pareto tables)."""
        fronts = self.fronts(scenario, effort, error)
        rows = []
        for label, front in fronts.items():
            for lev in front.levels:
                rec = next(r for r in self if r["scenario"] == scenario and r["success"]
                           and r["controller"] == label and r["level"] == lev)
                rows.append(rec)
        return rows

    def verdict(self, subject="neural", rivals=None, effort="control_energy",
                error=ERROR_METRIC):
        """Plain-words comparison of ``subject`` against each rival at equal effort.

        Returns a list of ``(scenario, rival, FrontComparison or None, sentence)``.
        """
        words = EFFORT_METRICS[_check_metric(effort, "effort", EFFORT_METRICS)]
        labels = self.controllers()
        _check_metric(subject, "subject", labels)
        if rivals is not None:
            if isinstance(rivals, str):
                raise TypeError(f"rivals: expected None or a list of controller labels; "
                                f"received the string {rivals!r} (wrap it in a list)")
            rivals = list(rivals)
            for r in rivals:
                _check_metric(r, "rivals", labels)
        out = []
        for sc in self.scenarios():
            fronts = self.fronts(sc, effort, error)
            others = [c for c in fronts if c != subject and (rivals is None or c in rivals)]
            for rival in others:
                a, b = fronts[subject], fronts[rival]
                if not len(a) or not len(b):
                    who = subject if not len(a) else rival
                    out.append((sc, rival, None, f"{who} has no successful run: no claim"))
                    continue
                cmp_ = compare_fronts(a, b)
                out.append((sc, rival, cmp_, cmp_.describe(words, "RMS error, last third")))
        return out


def _check_metric(name, argname, allowed):
    """``name`` if it is one of ``allowed`` (metric names, labels); else ValueError."""
    if not isinstance(name, str) or name not in allowed:
        raise ValueError(f"{argname}: expected one of {list(allowed)}; received {name!r}")
    return name


def _check_study_pickles(study):
    try:
        pickle.dumps(study)
    except Exception as exc:
        raise TypeError(
            f"study: a process pool needs a study that pickles (controller builds and "
            f"references as module-level functions or small classes, not lambdas or "
            f"closures); {study.name!r} does not ({exc}). Use executor='serial'") from None


def effort_sweep(study, *, executor=None, max_workers=None, progress=None, max_wall_s=600.0,
                 max_evaluations="auto"):
    """Run every controller of a study at every level on every scenario.

    Parameters
    ----------
    study : Study
    executor, max_workers, progress
        As for :func:`~adaptive_nn_control.run_sweep` (default: the sweep's
        own worker processes, one per core; ``"serial"`` in this process).
    max_wall_s : float or None
        Wall-time budget of one run (a run over it is a failed record).
    max_evaluations : 'auto', int or None
        Right-hand-side evaluation budget of one run, as for
        :func:`~adaptive_nn_control.run_comparison`.

    Returns
    -------
    EffortTable
        Records in the order scenarios, controllers, levels; a failed run is
        a record with ``success=False`` and its message, and every finished
        run is kept. The level-1 runs keep ``_time`` and ``_error`` for the
        overlay figures.
    """
    if not isinstance(study, Study):
        raise TypeError(f"study: expected a Study; received {type(study).__name__}")
    evaluation_budget(study.T, max_evaluations)      # checked once, not in every run
    serial = isinstance(executor, str) and executor == "serial"
    if not serial:
        _check_study_pickles(study)
    plan, tasks, index = [], [], {}
    for sc in study.scenarios:
        for spec in study.controllers:
            for level in spec.sweep_levels:
                key = _run_key(study, sc, spec, level)
                if key not in index:
                    index[key] = len(tasks)
                    tasks.append({"study": study, "scenario": sc.name,
                                  "controller": spec.label, "level": level,
                                  "max_evaluations": max_evaluations,
                                  "keep_error": level == 1.0})
                plan.append((sc, spec, level, index[key]))
    table = run_sweep(effort_run, tasks, executor=executor, max_workers=max_workers,
                      progress=progress, max_wall_s=max_wall_s)
    results = []
    for row in table.rows:
        if "error" in row:      # the run did not come back (budget, dead worker)
            results.append({"success": False, "message": row["error"]})
        else:
            results.append({k: v for k, v in row.items() if k not in tasks[0]})
    out = EffortTable()
    for sc, spec, level, i in plan:
        owner = tasks[i]["scenario"]
        rec = {"study": study.name, "scenario": sc.name, "controller": spec.label,
               "level": level, **results[i]}
        rec["shared_run"] = owner if owner != sc.name else ""
        out.append(rec)
    out.elapsed_s = table.elapsed_s
    return out
