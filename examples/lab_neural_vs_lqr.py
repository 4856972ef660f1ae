"""The neural controller against LQR at equal effort
=================================================

Claim: on the paper's example, at equal peak control magnitude LQR designed on the true
model tracks better than the neural controller while the neural controller tracks better than
LQR designed on a model 30% off (at equal control energy too), and in both cases LQR's
runs dominate the neural controller's in chattering and error together.

Lab: the neural controller against LQR, at equal effort. A higher-gain
controller tracks better and spends more, so each controller runs over its
aggressiveness knob (the neural controller's k and c together, LQR's Q and Qi
by the level squared against R) and the two are compared on their Pareto fronts
of tracking error against effort. Run
``python examples/lab_neural_vs_lqr.py [--fast] [--out DIR]``; the file is in
jupytext's percent format, so ``jupytext --to notebook`` opens it as a notebook.
"""

# %%

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.evaluation.effort_matched import EFFORT_METRICS  # noqa: E402
from adaptive_nn_control.commands.labs import (check_lab_args, format_table,  # noqa: E402
                                              plain_numbers, run_lab)
from adaptive_nn_control.studies.setups.paper import paper_study  # noqa: E402

#: The docstring's claim, without its prefix (tests/test_labs.py holds the two equal).
CLAIM = ("on the paper's example, at equal peak control magnitude LQR designed on the true "
         "model tracks better than the neural controller while the neural controller tracks "
         "better than LQR "
         "designed on a model 30% off (at equal control energy too), and in both cases LQR's "
         "runs dominate the neural controller's in chattering and error together.")

#: Horizon and levels in each mode (the fast mode: three levels a factor 4 apart).
SETTINGS = {"full": {"T": 60.0, "quick": False}, "fast": {"T": 20.0, "quick": True}}

SCENARIOS = ("truth-known", "model-mismatch")
CONTROLLERS = ("neural", "lqr")

# %% [markdown]
# Set-up
# ------
#
# The paper's plant and reference, in two of the comparison's scenarios: LQR
# (with model-inverting feedforward and integral action) designed on the true
# model (47), and on the designer's model with every entry of A and B off by
# 30%. The neural controller never sees either model: it has only its bounds
# on G. Each run is a point (effort, RMS error over the last third); the
# verdict interpolates each front log-log and compares the two over the effort
# both cover.

# %%
def study(fast):
    st = paper_study(**SETTINGS["fast" if fast else "full"])
    st.scenarios = [st.scenario(name) for name in SCENARIOS]
    st.controllers = [st.controller(label) for label in CONTROLLERS]
    return st


def verdicts(table):
    """``{scenario: {effort: (outcome, ratio_min, ratio_max, sentence)}}`` of neural vs lqr."""
    out = {}
    for effort in EFFORT_METRICS:
        for sc, rival, cmp_, sentence in table.verdict("neural", effort=effort):
            ratio = (float(cmp_.ratio.min()), float(cmp_.ratio.max())) \
                if cmp_ is not None and cmp_.ratio.size else (None, None)
            outcome = cmp_.outcome if cmp_ is not None else "no run"
            out.setdefault(sc, {})[effort] = (outcome, *ratio, sentence)
    return out


# %% [markdown]
# The fronts and the verdict
# --------------------------

# %%
def main(fast=False, out="out/examples"):
    """Run the lab; returns the verdicts behind the claim as a plain dict."""
    fast, out = check_lab_args(fast, out)
    print(f"Claim: {CLAIM}\n")
    st = study(fast)
    table = anc.effort_sweep(st, executor="serial")
    failed = [r["message"] for r in table if not r["success"]]
    if failed:
        raise RuntimeError(f"{len(failed)} runs failed: {failed[0]}")
    v = verdicts(table)
    rows = {"scenario": [], "effort": [], "outcome": [], "error ratio neural/lqr": []}
    for sc in SCENARIOS:
        for effort in EFFORT_METRICS:
            outcome, lo, hi, _ = v[sc][effort]
            rows["scenario"].append(sc)
            rows["effort"].append(effort)
            rows["outcome"].append(outcome)
            rows["error ratio neural/lqr"].append("-" if lo is None else f"{lo:.3g}-{hi:.3g}")
    print(format_table(rows))
    for sc in SCENARIOS:
        for effort in EFFORT_METRICS:
            print(f"{sc}, {effort}: {v[sc][effort][3]}")

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, sc in zip(axes, SCENARIOS):
        for label, front in table.fronts(sc, "peak_control").items():
            ax.loglog(front.effort, front.error, "-o", label=label)
        ax.set_title(sc)
        ax.set_xlabel("peak |u|")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("RMS |e|, last third")
    axes[0].legend()
    fig.suptitle("Pareto fronts at equal peak |u|: neural controller against LQR")
    anc.save_figure(fig, out, "lab_neural_vs_lqr.png")

    numbers = {"T": st.T, "levels": list(st.controllers[0].sweep_levels), **rows}
    for sc in SCENARIOS:
        for label, f in table.fronts(sc, "peak_control").items():
            numbers[f"front {sc} {label} peak_control"] = f.effort.tolist()
            numbers[f"front {sc} {label} rms_error_last_third"] = f.error.tolist()
    return plain_numbers(numbers)


# %%
if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
