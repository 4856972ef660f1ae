"""The main job: reproduce the paper's example and write its figures and summary."""

import json
import os

import numpy as np

from ..sim.simulate import simulate
from .paper import paper_example
from .plotting import plot_approximation, plot_tracking, save_figure

__all__ = ["reproduce", "summarize"]


def _rms(v):
    return float(np.sqrt(np.mean(np.square(v))))


def _signals(ex, resp, base, n):
    idx = [ex.clsys.output_index[f"{base}[{i}]"] for i in range(n)]
    return resp.outputs[idx]


def summarize(ex, resp, info, w3_interval=(-3.0, 3.0)):
    """The summary figures of one run of the paper's example (a dict)."""
    t = resp.time
    n = ex.plant.nstates
    x = resp.outputs[:n]
    xd = ex.inputs[:n]
    if t.shape != ex.timepts.shape:       # outputs at other times: resample the reference
        xd = ex.reference(t)[0]
    en = np.linalg.norm(x - xd, axis=0)   # |e| with e = (x - x_d, z - z_d)
    T = t[-1]
    xc_final = resp.states[ex.plant.nstates:, -1]
    zg = np.linspace(*w3_interval, 601)
    w3 = ex.truth["w3"](zg)
    err0 = np.abs(ex.ctrl.network_output("w3", zg) - w3).max()
    err1 = np.abs(ex.ctrl.network_output("w3", zg, xc_final) - w3).max()
    return {
        "rms_error_first_10s": _rms(en[t <= 10.0]),
        "rms_error_last_third": _rms(en[t >= 2.0 * T / 3.0]),
        "w3_max_error_initial": float(err0),
        "w3_max_error_final": float(err1),
        "w3_interval": list(w3_interval),
        "max_abs_s_last_third": (float(np.abs(_signals(ex, resp, "s", n)[:, t >= 2.0 * T / 3.0]).max())
                                 if ex.ctrl.diagnostics else None),
        "rhs_evaluations": int(info["rhs_evaluations"]),
        "rhs_evaluations_per_simulated_second": info["rhs_evaluations"] / T,
        "wall_time_s": float(info["wall_time_s"]),
        "solver": info["solver"],
        "engine": info["engine"],
        "engine_reason": info["engine_reason"],
        "final_time_s": float(T),
        "success": bool(resp.success),
        "params": {k: (np.asarray(v).tolist()) for k, v in ex.ctrl.params.items()},
        "pairing": list(ex.ctrl.pairing),
    }


def reproduce(out="out", T=60.0, quiet=False):
    """Run the paper's example, write the figures and ``summary.json`` into ``out``.

    Returns
    -------
    summary : dict
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(out, exist_ok=True)
    ex = paper_example(T=T)
    # a two-step run first: in a new process the compiled engine compiles (or
    # loads its cache) on first use, and that is not the run's wall time
    simulate(ex.clsys, ex.timepts[:2], ex.inputs[:, :2], ex.X0, solver=ex.solver,
             domain="ignore")
    resp, info = ex.simulate()
    summary = summarize(ex, resp, info)

    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    plot_tracking(resp.time, resp.outputs[:2], ex.inputs[:2], labels=("x", "z"), ax=axes)
    save_figure(fig, out, "fig1_tracking.png", dpi=120, echo=None)

    zg = np.linspace(-8.0, 8.0, 801)
    fig, ax = plt.subplots(figsize=(7, 4))
    plot_approximation(zg, ex.truth["w3"](zg), ex.ctrl.network_output("w3", zg),
                       ex.ctrl.network_output("w3", zg, resp.states[2:, -1]), ax=ax)
    ax.axvspan(-3, 3, color="0.9", zorder=0, label="region the reference sweeps")
    ax.legend(fontsize=8)
    save_figure(fig, out, "fig2_w3_approximation.png", dpi=120, echo=None)

    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    if not quiet:
        for key in ("rms_error_first_10s", "rms_error_last_third", "w3_max_error_initial",
                    "w3_max_error_final", "rhs_evaluations", "wall_time_s"):
            print(f"{key:>24s}: {summary[key]:.6g}")
        print(f"{'solver':>24s}: {summary['solver']}")
        print(f"{'engine':>24s}: {summary['engine']} ({summary['engine_reason']})")
        print(f"wrote {out}/fig1_tracking.png, fig2_w3_approximation.png, summary.json")
    return summary
