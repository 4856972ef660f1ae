"""Learn, freeze, and a fault while frozen
=======================================

Claim: with its adaptation switch at 0 the controller's weights and bounds stay exactly
where they were while eta keeps integrating, and a 30% loss of control effectiveness that
arrives while learning is frozen raises the tracking error more than tenfold against the
same controller learning throughout; switched back on, learning brings the error down
more than tenfold from its frozen level.

Lab: learn, freeze, and a fault arriving while frozen, with the adaptation switch
(``NeuralSMCController(..., adapt_input=True)``) on the paper's example. Run
``python examples/lab_adaptation_switch.py [--fast] [--out DIR]``; the file is in
jupytext's percent format, so ``jupytext --to notebook`` opens it as a notebook.
"""

# %%

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.commands.labs import (check_lab_args, format_table,  # noqa: E402
                                              plain_numbers, run_lab)

#: The docstring's claim, without its prefix (tests/test_labs.py holds the two equal).
CLAIM = ("with its adaptation switch at 0 the controller's weights and bounds stay exactly "
         "where they were while eta keeps integrating, and a 30% loss of control "
         "effectiveness that arrives while learning is frozen raises the tracking error more "
         "than tenfold against the same controller learning throughout; switched back on, "
         "learning brings the error down more than tenfold from its frozen level.")

#: The schedule of each mode (s): learning until ``freeze``, the fault at
#: ``fault``, learning again from ``relearn``, the run ends at ``T``.
SETTINGS = {"full": {"freeze": 20.0, "fault": 30.0, "relearn": 45.0, "T": 70.0},
            "fast": {"freeze": 6.0, "fault": 9.0, "relearn": 14.0, "T": 24.0}}

#: The fault: G scaled by 0.7, within bounds widened to admit it (a lower
#: margin of 0.35, see paper_bounds).
FACTOR, MARGIN = 0.7, (0.35, 0.2)

#: Output samples per second, and the budget of right-hand-side evaluations
#: per simulated second (the frozen, faulted stretch needs the most).
RATE, EVALUATIONS_PER_SECOND = 50, 40_000

# %% [markdown]
# The switch
# ----------
#
# With `adapt_input=True` the controller has one more input, `adapt`: the
# updates of the weights theta (27) and the bounds psi (28) are multiplied by
# it (clipped into [0, 1]), while eta, the integral of the error, keeps
# integrating. The lab drives it from the reference: 1, then 0 from
# `freeze`, then 1 again from `relearn`. The fault is a change of plant at
# `fault`: the run stops there and goes on, from the same state, with the
# paper's plant whose G is scaled by 0.7 (`paper_plant(G_scale=0.7)`), so
# both parts run on the compiled engine.
#
# The same schedule runs twice: once with the switch as described, once with
# learning on throughout. The lab prints the RMS tracking error before the
# fault, after it (while frozen) and at the end, and checks that theta and
# psi did not move while frozen.

# %%
def schedule(t, s, switched):
    """The adaptation switch along the run: 1, 0 while frozen (if ``switched``), 1."""
    if not switched:
        return np.ones_like(t)
    return np.where((t >= s["freeze"]) & (t < s["relearn"]), 0.0, 1.0)


def run(s, switched):
    """The run in two parts (before and after the fault); ``(ctrl, t, X, e, adapt)``."""
    healthy, faulty = anc.paper_plant(), anc.paper_plant(G_scale=FACTOR)
    ctrl = anc.paper_controller(healthy, adapt_input=True, bound_margin=MARGIN)
    times, states, errors = [], [], []
    X0 = anc.closed_loop_initial_state(anc.closed_loop(healthy, ctrl), [0.5, -0.5])
    for plant, a, b in ((healthy, 0.0, s["fault"]), (faulty, s["fault"], s["T"])):
        loop = anc.closed_loop(plant, ctrl)
        t = np.linspace(a, b, int(round(RATE * (b - a))) + 1)
        xd, xd_dot = anc.paper_reference(t)
        U = np.vstack([xd, xd_dot, schedule(t, s, switched)])
        resp, _ = anc.simulate(loop, t, U, X0, domain="ignore",
                               max_evaluations=int(EVALUATIONS_PER_SECOND * (b - a)))
        X = np.asarray(resp.states)
        X0 = X[:, -1]
        keep = slice(None) if not times else slice(1, None)      # the fault's instant once
        times.append(t[keep])
        states.append(X[:, keep])
        errors.append(np.linalg.norm(X[:2] - xd, axis=0)[keep])
    t = np.concatenate(times)
    return ctrl, t, np.hstack(states), np.concatenate(errors), schedule(t, s, switched)


def rms(t, e, a, b):
    m = (t >= a) & (t <= b)
    return float(np.sqrt(np.mean(e[m] ** 2)))


def measure(s, ctrl, t, X, e):
    """The numbers of one run."""
    law = ctrl.law
    xc = X[2:]
    # frozen: from one sample after the switch to one before it is on again
    # (python-control interpolates the switch linearly between samples)
    frozen = (t > s["freeze"] + 1.5 / RATE) & (t < s["relearn"] - 1.5 / RATE)
    learned = np.vstack([xc[law.sl_theta], xc[law.sl_psi]])[:, frozen]
    eta = xc[law.sl_eta][:, frozen]
    return {"rms_before_fault": rms(t, e, s["freeze"] - 3.0, s["freeze"]),
            "rms_after_fault": rms(t, e, s["fault"] + 1.0, s["relearn"]),
            "rms_end": rms(t, e, s["T"] - 5.0, s["T"]),
            "learned_change_while_frozen": float(np.abs(learned - learned[:, :1]).max()),
            "eta_change_while_frozen": float(np.abs(eta - eta[:, :1]).max())}


# %% [markdown]
# What the numbers show
# ---------------------
#
# - Frozen, theta and psi do not move at all (the change is exactly 0), and
#   eta goes on integrating the error.
# - The fault then finds a controller that cannot adapt: its networks still
#   describe the healthy plant, and its sliding gains come from bounds psi
#   that were learned on it. The error grows several-fold against the run
#   that learns throughout, which absorbs the loss within seconds (the f
#   networks learn at rate 5).
# - Switched back on, learning absorbs the fault and the error falls back.
#
# Freezing is for what the model already knows (a trusted, certified
# controller); a fault is what learning is for.

# %%
def sweep(s):
    """Both runs; the numbers and the curves for the figure."""
    rows, curves = [], {}
    for switched in (True, False):
        ctrl, t, X, e, adapt = run(s, switched)
        rows.append(measure(s, ctrl, t, X, e))
        curves["switched" if switched else "learning throughout"] = (t, e, adapt)
    numbers = {**s, "run": ["switched", "learning throughout"]}
    numbers.update({key: [r[key] for r in rows] for key in rows[0]})
    return plain_numbers(numbers), curves


def print_table(nb):
    print(f"The paper's example: freeze at {nb['freeze']:g} s, a 30% loss of effectiveness at "
          f"{nb['fault']:g} s, learning again from {nb['relearn']:g} s, end at {nb['T']:g} s:")
    print(format_table({
        "run": nb["run"], "RMS before freezing": nb["rms_before_fault"],
        "RMS after the fault": nb["rms_after_fault"], "RMS at the end": nb["rms_end"],
        "theta, psi change frozen": nb["learned_change_while_frozen"],
        "eta change frozen": nb["eta_change_while_frozen"]},
        formats={"run": "s", "RMS before freezing": ".4f", "RMS after the fault": ".4f",
                 "RMS at the end": ".4f", "theta, psi change frozen": ".3g",
                 "eta change frozen": ".3g"}))


def plot(nb, curves, out):
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 1]})
    for label, (t, e, adapt) in curves.items():
        axes[0].semilogy(t, np.maximum(e, 1e-6), lw=0.8, label=label)
        axes[1].plot(t, adapt, label=label)
    for ax in axes:
        ax.axvline(nb["fault"], color="r", ls=":", lw=1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("|e(t)|")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Learn, freeze, a fault while frozen (red), learn again")
    axes[1].set_ylabel("adapt")
    axes[1].set_xlabel("time (s)")
    anc.save_figure(fig, out, "lab_adaptation_switch.png")


def main(fast=False, out="out/examples"):
    """Run the lab; returns the numbers behind the claim as a plain dict.

    Keys: the schedule (``freeze``, ``fault``, ``relearn``, ``T``), ``run``
    (the two runs) and, one value per run, ``rms_before_fault``,
    ``rms_after_fault`` (while frozen, for the switched run),
    ``rms_end``, ``learned_change_while_frozen`` (the largest change of
    theta and psi) and ``eta_change_while_frozen``.
    """
    fast, out = check_lab_args(fast, out)
    print(f"Claim: {CLAIM}\n")
    nb, curves = sweep(SETTINGS["fast" if fast else "full"])
    print_table(nb)
    plot(nb, curves, out)
    return nb


# %%
if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
