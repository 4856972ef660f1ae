"""The main job: reproduce the paper's example and write its figures and summary."""

import numpy as np

from .._checks import flag
from ..sim.simulate import simulate
from ..studies.paper import paper_example
from .output import GRID_DT, RunOutput, check_final_time
from ..evaluation.plotting import plot_approximation, plot_tracking
from ..evaluation.share import share_by_window, signal

__all__ = ["reproduce", "summarize"]


def _rms(v):
    return float(np.sqrt(np.mean(np.square(v))))


def _number(v):
    return "undefined" if v is None else f"{v:.3g}"


def summarize(ex, resp, info, w3_interval=(-3.0, 3.0)):
    """The summary figures of one run of the paper's example (a dict).

    Besides the tracking errors, the learned w3 and the run's cost:
    ``sliding_share``, the sliding mode's share of the control per 10 s
    window and over the last third, ``RMS |u_s| / RMS |u_ce|`` (Euclidean
    norms over the input vector, RMS over the window; ``u* = u_ce + u_s``),
    whether it falls as the paper says (section 4) or grows, and a sentence
    that says so: see :func:`~adaptive_nn_control.evaluation.share.share_by_window`.
    None when the controller has no diagnostic outputs.
    """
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
        "max_abs_s_last_third": (float(np.abs(signal(ex, resp, "s")[:, t >= 2.0 * T / 3.0]).max())
                                 if ex.ctrl.diagnostics else None),
        "sliding_share": (share_by_window(t, signal(ex, resp, "u_ce"), signal(ex, resp, "u_s"))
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


#: The files :func:`reproduce` writes, besides ``summary.json``.
FILES = ("fig1_tracking.png", "fig2_w3_approximation.png")


def reproduce(out="out", T=60.0, quiet=False):
    """Run the paper's example, write the figures and ``summary.json`` into ``out``.

    Parameters
    ----------
    out : str or os.PathLike
        Output folder, checked (and created if missing) before the run.
    T : float
        Final time in s, from one step of the 0.01 s grid to
        :data:`~adaptive_nn_control.commands.output.MAX_FINAL_TIME`.
    quiet : bool
        Print nothing.

    Returns
    -------
    summary : dict
        What :func:`summarize` returns (the sliding mode's share per window
        included), and ``run``: the record of this run
        (run id, arguments, versions, engine, times, and the files written
        with their SHA-256), as in ``summary.json``.

    Raises
    ------
    UsageError
        ``T`` is out of range, or ``out`` cannot be written; raised before
        the run.

    Notes
    -----
    The files are written whole and moved into place at the end,
    ``summary.json`` last (see :mod:`~adaptive_nn_control.commands.output`):
    a run that fails or is interrupted leaves the folder as it was.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    T, quiet = check_final_time(T), flag(quiet, "quiet")
    with RunOutput(out, "reproduce", {"T": T, "quiet": bool(quiet)}, names=FILES) as run:
        ex = paper_example(T=T, dt=GRID_DT)
        # a two-step run first: in a new process the compiled engine compiles (or
        # loads its cache) on first use, and that is not the run's wall time
        simulate(ex.clsys, ex.timepts[:2], ex.inputs[:, :2], ex.X0, solver=ex.solver,
                 domain="ignore")
        resp, info = ex.simulate()
        results = summarize(ex, resp, info)

        fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
        plot_tracking(resp.time, resp.outputs[:2], ex.inputs[:2], labels=("x", "z"), ax=axes)
        run.write_figure(fig, FILES[0], dpi=120)

        zg = np.linspace(-8.0, 8.0, 801)
        fig, ax = plt.subplots(figsize=(7, 4))
        plot_approximation(zg, ex.truth["w3"](zg), ex.ctrl.network_output("w3", zg),
                           ex.ctrl.network_output("w3", zg, resp.states[2:, -1]), ax=ax)
        ax.axvspan(-3, 3, color="0.9", zorder=0, label="region the reference sweeps")
        ax.legend(fontsize=8)
        run.write_figure(fig, FILES[1], dpi=120)
        summary = run.commit(results, engine=info["engine"])
    if not quiet:
        for key in ("rms_error_first_10s", "rms_error_last_third", "w3_max_error_initial",
                    "w3_max_error_final", "rhs_evaluations", "wall_time_s"):
            print(f"{key:>24s}: {summary[key]:.6g}")
        print(f"{'solver':>24s}: {summary['solver']}")
        print(f"{'engine':>24s}: {summary['engine']} ({summary['engine_reason']})")
        share = summary["sliding_share"]
        windows = ", ".join(f"{_number(w['share'])} ({w['start']:g}-{w['end']:g} s)"
                            for w in share["windows"])
        print(f"{'sliding share':>24s}: {windows}; last third "
              f"{_number(share['last_third']['share'])} ({share['trend']})")
        print(share["statement"])
        print(f"wrote {run.path}/{', '.join(FILES)}, summary.json (run {run.run_id})")
    return summary
