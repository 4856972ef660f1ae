"""``python -m adaptive_nn_control compare``: the effort-matched comparison, files into a folder.

For every study (plant) of :data:`~adaptive_nn_control.studies.setups.STUDIES`
it runs :func:`~adaptive_nn_control.evaluation.effort_matched.effort_sweep` and writes,
per study and scenario, the Pareto table (``pareto_<study>_<scenario>.csv``
and ``.md``: the points on each controller's fronts, for each effort
measure) and a figure with one front per controller
(``fronts_<study>_<scenario>.png``); then ``comparison.md`` (the verdict at
equal effort, the guarantee of the paper-exact and the smooth law, and the
single-tuning table, labelled as such), ``effort_runs.csv`` / ``.json``
(every run) and ``summary.json`` (the verdict, the record of the run).
``--json PATH`` also writes the compact result file that the comparison tables
are generated from (``docs/results/compare.json``).
"""

import json

import numpy as np

from .._checks import flag
from ..law.analysis import smooth_residual, uub_bound
from ..law.loops import closed_loop
from ..sim.simulate import simulate
from ..evaluation.comparison_table import ComparisonTable, _export, _json_default, plot_overlay
from ..evaluation.effort_matched import EFFORT_METRICS, ERROR_METRIC, effort_sweep
from ..evaluation.pareto import compare_fronts

__all__ = ["compare_main", "result_record", "guarantee", "SUBJECT"]

#: The controller the verdicts are about.
SUBJECT = "neural"


def _slug(name):
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def guarantee(study, T=None):
    """The ultimate bounds (30) of the paper-exact and the smooth neural law at level 1.

    On the study's truth-known plant over ``study.extras['domain']``: lambda,
    c and mu = sqrt(2 lambda / c) of each; for the smooth variant with the
    residual of its switching along a run of the truth-known scenario
    (:func:`~adaptive_nn_control.law.analysis.smooth_residual`), so its bound
    is a posteriori. Returns a dict (empty without a domain).
    """
    dom = study.extras.get("domain")
    if dom is None:
        return {}
    sc = study.scenarios[0]
    plant = sc.plant
    lo, hi = (np.asarray(d, float) for d in dom)

    def f(x):
        return plant.f(0.0, x, plant.params)

    def G(x):
        return plant.G(0.0, x, plant.params)

    out = {}
    for label, key in (("neural", "exact"), ("neural-smooth", "smooth")):
        try:
            ctrl = study.controller(label).make(sc, 1.0)
        except ValueError:
            continue
        residual = None
        if key == "smooth":
            t, inputs, x0 = study.setting(sc)
            if T is not None:
                keep = t <= T
                t, inputs = t[keep], inputs[:, keep]
            loop = closed_loop(plant, ctrl)
            X0 = np.concatenate([x0, ctrl.initial_state()])
            resp, _ = simulate(loop, t, inputs, X0, solver=study.controller(label).solver,
                               max_evaluations=20_000 * int(np.ceil(t[-1]) + 5))
            n = plant.nstates
            xc = np.asarray(resp.states)[n:]
            u_ce = np.asarray(resp.outputs[[loop.output_index[f"u_ce[{k}]"]
                                            for k in range(n)]])
            residual = smooth_residual(ctrl, ctrl.psi(xc), u_ce)
        b = uub_bound(ctrl, f, G, lo, hi, residual=residual)
        out[key] = {"lambda": b.lam, "c": b.c, "mu": b.mu, "residual": b.residual,
                    "delta": float(ctrl.params[ctrl.law.prefix + "delta"])}
    return out


def _guarantee_or_error(study):
    """:func:`guarantee`, or ``{"error": message}``: a bound that fails loses no finished run."""
    try:
        return guarantee(study)
    except Exception as exc:            # noqa: BLE001 - recorded, the sweep's results are kept
        return {"error": f"{type(exc).__name__}: {exc}"}


def result_record(study, table, guar):
    """The compact record of one study: fronts, verdicts, single-tuning errors, guarantee."""
    scen = {}
    for sc in study.scenarios:
        single = {r["controller"]: (r[ERROR_METRIC] if r["success"] else None)
                  for r in table if r["scenario"] == sc.name and r["level"] == 1.0}
        fronts, verdicts = {}, {}
        for eff in EFFORT_METRICS:
            fronts[eff] = {lab: [[float(e), float(r), float(lv)] for e, r, lv in
                                 zip(fr.effort, fr.error, fr.levels)]
                           for lab, fr in table.fronts(sc.name, eff).items()}
            verdicts[eff] = [{"rival": rival, "outcome": c.outcome if c else "no run",
                              "ratio_min": float(c.ratio.min()) if c and c.ratio.size else None,
                              "ratio_max": float(c.ratio.max()) if c and c.ratio.size else None,
                              "sentence": sentence}
                             for s, rival, c, sentence in table.verdict(SUBJECT, effort=eff)
                             if s == sc.name]
        schedule = {}
        labels = {s.label for s in study.controllers}
        if {"gainsched-lqr", "lqr"} <= labels:
            for eff, words in EFFORT_METRICS.items():
                fr = table.fronts(sc.name, eff)
                a, b = fr["gainsched-lqr"], fr["lqr"]
                if len(a) and len(b):
                    c = compare_fronts(a, b)
                    schedule[eff] = {"outcome": c.outcome,
                                     "ratio_min": float(c.ratio.min()) if c.ratio.size else None,
                                     "ratio_max": float(c.ratio.max()) if c.ratio.size else None,
                                     "sentence": c.describe(words, "RMS error, last third")}
        failed = [f"{r['controller']} at level {r['level']:g}: {r['message']}"
                  for r in table if r["scenario"] == sc.name and not r["success"]]
        scen[sc.name] = {"description": sc.description, "single_tuning": single,
                         "fronts": fronts, "verdict": verdicts, "failed": failed,
                         "schedule_vs_lqr": schedule}
    return {"description": study.description, "T": study.T,
            "controllers": {s.label: {"knob": s.knob, "levels": list(s.sweep_levels)}
                            for s in study.controllers},
            "scenarios": scen, "guarantee": guar,
            "runs": len(table), "distinct_runs": sum(1 for r in table if not r["shared_run"]),
            "pool_wall_s": getattr(table, "elapsed_s", None)}


def _pareto_markdown(table, study, sc):
    out = [f"# Pareto fronts: {study} / {sc}\n",
           f"Points on each controller's front of {ERROR_METRIC} against each effort "
           "measure (dominated runs left out; every run is in effort_runs.csv).\n"]
    for eff, words in EFFORT_METRICS.items():
        out.append(f"\n## {words} ({eff})\n\n| controller | level | {eff} | {ERROR_METRIC} | "
                   "iae |\n|---|---|---|---|---|")
        for r in table.front_rows(sc, eff):
            out.append(f"| {r['controller']} | {r['level']:g} | {r[eff]:.4g} | "
                       f"{r[ERROR_METRIC]:.4g} | {r['iae']:.4g} |")
    return "\n".join(out) + "\n"


def _pareto_csv(table, sc):
    rows = ComparisonTable()
    for eff in EFFORT_METRICS:
        for r in table.front_rows(sc, eff):
            rows.append({"front": eff, **r})
    rows.columns = ("front", "controller", "level", "control_energy", "peak_control",
                    "chattering_index", ERROR_METRIC, "iae", "rhs_evaluations", "engine")
    return rows.to_csv()


def _fronts_figure(table, study, sc):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), sharey=True)
    for ax, (eff, words) in zip(axes, EFFORT_METRICS.items()):
        for i, (label, fr) in enumerate(table.fronts(sc, eff).items()):
            rows = [r for r in table if r["scenario"] == sc and r["controller"] == label
                    and r["success"]]
            col = f"C{i}"
            ax.loglog([r[eff] for r in rows], [r[ERROR_METRIC] for r in rows], "o", ms=3,
                      color=col, alpha=0.35)
            if len(fr):
                ax.loglog(fr.effort, fr.error, "-o", ms=4, color=col, label=label)
        ax.set_xlabel(words)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("RMS |e|, last third")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Pareto fronts, {study} / {sc} (faint: dominated runs)")
    fig.tight_layout()
    return fig


def _report(records, tables, T_note):
    lines = ["# Effort-matched comparison\n",
             "Every controller runs over its aggressiveness levels (multipliers of its "
             "nominal tuning: the neural controllers' k and c together, LQR's Q and Qi by "
             "the level squared against R). Each run is a point (effort, tracking error); "
             "a controller's front is its undominated points. The verdict compares the "
             f"neural controller with each rival at equal effort (errors interpolated "
             f"log-log on the fronts, over the effort both cover). {T_note}\n"]
    for name, rec in records.items():
        lines.append(f"\n## {name}: {rec['description']} (T = {rec['T']:g} s)\n")
        g = rec["guarantee"]
        if "error" in g:
            lines.append(f"Ultimate bound (30): not computed ({g['error']}).\n")
        elif g:
            lines.append("Ultimate bound (30) at the nominal tuning, on the truth over the "
                         "networks' domain: " + "; ".join(
                             f"{k}: lambda {v['lambda']:.3g}, c {v['c']:.3g}, mu "
                             f"{v['mu']:.3g}" + (f" (residual {v['residual']:.3g}, a "
                                                 f"posteriori)" if k == "smooth" else "")
                             for k, v in g.items()) + ".\n")
        for sc, srec in rec["scenarios"].items():
            lines.append(f"\n### {sc}: {srec['description']}\n")
            for eff, words in EFFORT_METRICS.items():
                lines.append(f"At equal {words}:\n")
                lines += [f"- vs {v['rival']}: {v['sentence']}" for v in srec["verdict"][eff]]
                lines.append("")
            if srec["schedule_vs_lqr"]:
                lines.append("Gain scheduling against LQR:\n")
                lines += [f"- at equal {EFFORT_METRICS[eff]}: {v['sentence']}"
                          for eff, v in srec["schedule_vs_lqr"].items()]
                lines.append("")
            if srec["failed"]:
                lines.append("Failed runs: " + "; ".join(srec["failed"]) + "\n")
        lines.append(f"\n### {name}: single tuning (level 1 of every controller), RMS |e| "
                     "over the last third\n")
        lines.append(_export(ComparisonTable(
            r for r in tables[name] if r["level"] == 1.0)).to_markdown())
    return "\n".join(lines) + "\n"


def compare_main(out="out/compare", T=None, quick=False, studies=None, quiet=False,
                 json_path=None, executor=None):
    """Run the effort-matched comparison of every study and write its files into ``out``.

    Parameters
    ----------
    out : str or os.PathLike
        Output folder, checked (and created if missing) before the runs.
    T : float, optional
        Final time in s for every study (default: each study's own, 60 s for
        the paper's), from 0.01 s to
        :data:`~adaptive_nn_control.commands.output.MAX_FINAL_TIME`.
    quick : bool
        Three aggressiveness levels instead of seven (for tests and a first look).
    studies : list of str, optional
        Names from :data:`~adaptive_nn_control.studies.setups.STUDIES` (default all);
        a name given twice is run once.
    quiet : bool
        Print nothing.
    json_path : str or os.PathLike, optional
        Also write the compact result file there (atomically).
    executor
        As for :func:`~adaptive_nn_control.run_sweep` (default: worker processes).

    Returns
    -------
    dict
        The compact result record (as written to ``json_path``).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .output import RunOutput, atomic_write_text, check_final_time, check_output_file, \
        UsageError
    from ..studies.setups import STUDIES

    quick, quiet = flag(quick, "quick"), flag(quiet, "quiet")
    if T is not None:
        T = check_final_time(T)
    if isinstance(studies, str):
        raise UsageError(f"studies: expected a list of names from {list(STUDIES)}; received "
                         f"the string {studies!r} (wrap it in a list)")
    names = list(STUDIES) if studies is None else list(dict.fromkeys(studies))   # once each
    unknown = [s for s in names if s not in STUDIES]
    if unknown or not names:
        raise UsageError(f"studies: expected names from {list(STUDIES)}; received {names!r}")
    if json_path is not None:
        json_path = check_output_file(json_path, "json_path")
    built = {}
    for nm in names:
        kw = {"quick": bool(quick)} if T is None else {"quick": bool(quick), "T": T}
        built[nm] = STUDIES[nm](**kw)
    files = ["comparison.md", "effort_runs.csv", "effort_runs.json"]
    for nm, st in built.items():
        for sc in st.scenarios:
            base = f"{_slug(nm)}_{_slug(sc.name)}"
            files += [f"pareto_{base}.csv", f"pareto_{base}.md", f"fronts_{base}.png",
                      f"overlay_{base}.png"]
    args = {"T": T, "quick": bool(quick), "studies": names, "quiet": bool(quiet)}
    echo = (lambda *a: None) if quiet else print
    with RunOutput(out, "compare", args, names=files) as run:
        tables, records, all_rows = {}, {}, []
        for nm, st in built.items():
            echo(f"{nm}: {len(st.scenarios)} scenarios x {len(st.controllers)} controllers "
                 f"x levels {st.controllers[0].sweep_levels}, T = {st.T:g} s")
            table = effort_sweep(st, executor=executor, progress=False if quiet else None)
            tables[nm] = table
            echo(f"{nm}: {len(table)} runs in {table.elapsed_s:.1f} s "
                 f"({sum(1 for r in table if not r['success'])} failed)")
            records[nm] = result_record(st, table, _guarantee_or_error(st))
            all_rows += list(table)
            for sc in st.scenarios:
                base = f"{_slug(nm)}_{_slug(sc.name)}"
                run.write_text(f"pareto_{base}.md", _pareto_markdown(table, nm, sc.name))
                run.write_text(f"pareto_{base}.csv", _pareto_csv(table, sc.name))
                run.write_figure(_fronts_figure(table, nm, sc.name), f"fronts_{base}.png",
                                 dpi=100)
                fig, ax = plt.subplots(figsize=(8, 4))
                plot_overlay(ComparisonTable(r for r in table if r["level"] == 1.0),
                             sc.name, ax=ax)
                run.write_figure(fig, f"overlay_{base}.png", dpi=100)
        note = "" if not quick else "Quick mode: three levels per controller."
        run.write_text("comparison.md", _report(records, tables, note))
        every = _export(type(tables[names[0]])(all_rows))
        run.write_text("effort_runs.csv", every.to_csv())
        run.write_text("effort_runs.json", every.to_json())
        result = {"quick": bool(quick), "studies": records}
        verdict = {nm: {sc: {eff: [v["sentence"] for v in vs] for eff, vs in
                             srec["verdict"].items()}
                        for sc, srec in rec["scenarios"].items()}
                   for nm, rec in records.items()}
        engines = sorted({r["engine"] for r in all_rows if r.get("engine")})
        run.commit({"verdict": verdict, "studies": names}, engine=engines)
    result["run"] = run.run_id
    if json_path is not None:
        atomic_write_text(json_path, json.dumps(result, indent=1, default=_json_default) + "\n")
    echo(f"wrote {run.path}: comparison.md, pareto_*.csv/.md, fronts_*.png, overlay_*.png, "
         f"effort_runs.csv/.json, summary.json (run {run.run_id})")
    return result
