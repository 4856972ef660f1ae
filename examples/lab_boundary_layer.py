"""The boundary layer: eps against chattering and error
====================================================

Claim: on the paper's example, raising the boundary layer eps from 0.05 to 5 lowers
chattering monotonically while the RMS tracking error stays within 15% of that of the
same controller without a sliding term, because the learning networks absorb the
sliding term's push; with learning frozen the classical trade appears and the error
grows more than threefold.

Lab: the boundary layer of the sliding term, on the paper's example (section 4).
The sweep changes eps through ``params`` only (``nsmc_eps``), on the compiled
engine. Run ``python examples/lab_boundary_layer.py [--fast] [--out DIR]``; the
file is in jupytext's percent format, so ``jupytext --to notebook`` opens it as
a notebook.
"""

# %%

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.commands.labs import (check_lab_args, format_table,  # noqa: E402
                                              plain_numbers, run_lab)
from adaptive_nn_control.evaluation.metrics.tracking import tracking_metrics  # noqa: E402

#: The docstring's claim, without its prefix (tests/test_labs.py holds the two equal).
CLAIM = ("on the paper's example, raising the boundary layer eps from 0.05 to 5 lowers "
         "chattering monotonically while the RMS tracking error stays within 15% of that of "
         "the same controller without a sliding term, because the learning networks absorb the "
         "sliding term's push; with learning frozen the classical trade appears and the error "
         "grows more than threefold.")

#: Horizon (s) and boundary layers of each mode; the fast mode spans the same
#: range of eps with fewer values, on half the paper's horizon.
SETTINGS = {"full": {"T": 60.0, "eps": (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)},
            "fast": {"T": 30.0, "eps": (0.05, 0.2, 1.0, 5.0)}}

#: Budget of right-hand-side evaluations per simulated second (the runs
#: need under 2000; a regression that makes the solver crawl fails fast).
EVALUATIONS_PER_SECOND = 4000

#: |s q / eps| above this is a saturated tanh (|tanh| > 0.995).
SATURATED = 3.0

# %% [markdown]
# What eps does in this law
# -------------------------
#
# The sliding term (33)-(34) is `u_s[p(k)] = -sgn(s_k) sgn(g_k,p(k)) (M^-1 w)_k`
# with `w_j = sum_m psi_jm |tanh(s_j q_m / eps)| |q_m|` and `q = (1, u_ce)`.
# eps does not smooth the switch, which stays the paper's `sgn(s)`; it sets the
# gain near `s = 0`: where `|s_j q_m| > 3 eps` the tanh is saturated and the term
# gets its full gain `psi_jm |q_m|`, and inside the layer the gain falls off.
# Classical sliding-mode reasoning then says: the thicker the layer, the smaller
# `u_s` and the less chattering, but the larger the tracking error.
#
# The lab runs the paper's example once per eps, once with the sliding term
# switched off (`sliding='off'`, the same networks and rates), and once per eps
# with learning frozen (every network's rate 0; psi still adapts), and measures
# over the last third of each run:
#
# - the RMS tracking error and the chattering index (total variation of `u` per
#   second, whole run);
# - the share of the sliding term in the control, `RMS(u_s) / RMS(u)`;
# - the share of the terms `tanh(s_j q_m / eps)` that are saturated;
# - the two parts of `ds/dt` the law leaves: with `u = u_ce + u_s`,
#   `ds/dt = -k s + r + G u_s`, where `r = (f - f_hat) + (G - G_hat) u_ce` is the
#   networks' residual (computed from the truth model, which the controller never
#   sees) and `G u_s` the sliding term's push; their RMS and their correlation.

# %%
def outputs(resp, labels):
    """The rows of ``resp.outputs`` with these labels, shape (len(labels), T)."""
    index = [list(resp.output_labels).index(lab) for lab in labels]
    return np.asarray(resp.outputs)[index]


def forcing(ex, resp, window):
    """The networks' residual ``r`` and the sliding push ``G u_s`` at the samples in ``window``.

    ``ds/dt = -k s + r + G u_s`` with ``r = (f - f_hat) + (G - G_hat) u_ce``,
    from the truth model ``ex.plant`` and the controller's estimates along
    the run. Returns two arrays of shape (n, number of samples).
    """
    ctrl, plant, n = ex.ctrl, ex.plant, ex.plant.nstates
    x = outputs(resp, plant.output_labels)
    u_ce = outputs(resp, [f"u_ce[{k}]" for k in range(n)])
    u_s = outputs(resp, [f"u_s[{k}]" for k in range(n)])
    xc = ctrl.controller_state(resp)
    residual, push = [], []
    for i in np.flatnonzero(window):
        f_hat, G_hat = ctrl.estimates(x[:, i], xc[:, i])
        f, G = plant.f(ex.timepts[i], x[:, i], {}), plant.G(ex.timepts[i], x[:, i], {})
        residual.append(f - f_hat + (G - G_hat) @ u_ce[:, i])
        push.append(G @ u_s[:, i])
    return np.array(residual).T, np.array(push).T


def rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def sliding_figures(ex, resp, last, eps, residual, push):
    """The sliding term's share of u, its saturated tanh terms, its push against the residual."""
    n = ex.plant.nstates
    s = outputs(resp, [f"s[{j}]" for j in range(n)])[:, last]
    u_ce = outputs(resp, [f"u_ce[{k}]" for k in range(n)])[:, last]
    u_s = outputs(resp, [f"u_s[{k}]" for k in range(n)])[:, last]
    u = outputs(resp, ex.ctrl.control_labels)[:, last]
    q = np.vstack([np.ones(s.shape[1]), u_ce])                 # q = (1, u_ce)
    sq = np.abs(s[:, None, :] * q[None, :, :])                 # |s_j q_m| at each sample
    return {"u_s_share": rms(u_s) / rms(u),
            "saturated_share": float(np.mean(sq > SATURATED * eps)),
            "rms_sliding_push": rms(push),
            "residual_push_correlation": float(np.corrcoef(residual.ravel(), push.ravel())[0, 1])}


def measure(ex, resp, eps=None):
    """The lab's numbers for one run; the sliding term's figures if it has one."""
    n = ex.plant.nstates
    e = outputs(resp, ex.plant.output_labels) - ex.inputs[:n]
    m = tracking_metrics(ex.timepts, e, outputs(resp, ex.ctrl.control_labels))
    last = ex.timepts >= m.last_third[0]
    residual, push = forcing(ex, resp, last)
    row = {"rms_error_last_third": m.rms_error_last_third,
           "chattering_index": m.chattering_index, "rms_network_residual": rms(residual)}
    if ex.ctrl.law.sliding != "off":
        row.update(sliding_figures(ex, resp, last, eps, residual, push))
    return row


def run(ex, params=None):
    """One run of the example within the budget; ``(resp, info)``."""
    budget = int(EVALUATIONS_PER_SECOND * ex.timepts[-1])
    return anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, params=params,
                        solver=ex.solver, max_evaluations=budget)


def frozen(ctrl):
    """params that stop every network's learning (rate 0); psi still adapts."""
    return {ctrl.param(f"rate_{name}"): 0.0 for name in ctrl.network_names}


# %% [markdown]
# Why the error is flat
# ---------------------
#
# The table answers the hypotheses one by one:
#
# 1. *Not because the tanh stays saturated.* The saturated share and the share
#    of `u_s` in `u` both fall by more than half from the thinnest layer to the
#    thickest: eps does change the sliding term, and the chattering index falls
#    with it.
# 2. *The sliding term does not set the error.* The same controller with the
#    sliding term switched off ("off") tracks about as well: the error of every
#    eps is within 15% of its error.
# 3. *The networks absorb the push.* With a sliding term the networks' residual
#    `r` is more than five times larger than without one, and anti-correlated
#    with the push `G u_s` (correlation below -0.5). The adaptive law (27),
#    `theta' = Gamma (xi s q - ...)`, integrates `s`: to the networks the
#    sliding term's push is part of the plant, so they learn it, and their
#    estimates move off the truth to offset it. What is left is what learning
#    alone leaves: the error of the run without a sliding term.
# 4. *Freeze the learning* and nothing absorbs the push: the sliding term alone
#    holds `s`, and the classical trade appears, the error growing with eps.
#
# So on this example eps is a free knob for smoothness; the sliding term is
# there for the guarantee (bounded trajectories while the networks are still
# poor), not for accuracy. The claim is about the paper's 60 s: on longer
# runs, as the networks settle, the thinnest layers begin to lower the error
# below that of the run without a sliding term (`sweep(T, eps_values)` with a larger
# T shows it).

# %%
def sweep(T, eps_values):
    """Every run of the lab; a plain dict of the numbers (see :func:`main`)."""
    ex = anc.paper_example(T=T)
    bare = anc.paper_example(T=T, sliding="off")
    rows = [measure(ex, run(ex, {ex.ctrl.param("eps"): eps})[0], eps) for eps in eps_values]
    off = measure(bare, run(bare)[0])
    still = [measure(ex, run(ex, {**frozen(ex.ctrl), ex.ctrl.param("eps"): eps})[0], eps)
             for eps in eps_values]
    numbers = {"T": T, "eps": list(eps_values)}
    numbers.update({key: [r[key] for r in rows] for key in rows[0]})
    numbers.update({f"no_sliding_{key}": value for key, value in off.items()})
    numbers.update({f"frozen_{key}": [r[key] for r in still]
                    for key in ("rms_error_last_third", "chattering_index")})
    return plain_numbers(numbers)


def print_tables(nb):
    """The numbers behind the claim, as two tables."""
    print(f"The paper's example, {nb['T']:g} s; last third of each run (learning on):")
    print(format_table({
        "eps": nb["eps"] + ["off"],
        "RMS error": nb["rms_error_last_third"] + [nb["no_sliding_rms_error_last_third"]],
        "chattering (1/s)": nb["chattering_index"] + [nb["no_sliding_chattering_index"]],
        "u_s share": nb["u_s_share"] + ["-"],
        "tanh saturated": nb["saturated_share"] + ["-"],
        "RMS push G u_s": nb["rms_sliding_push"] + ["-"],
        "RMS residual r": nb["rms_network_residual"] + [nb["no_sliding_rms_network_residual"]],
        "corr(r, G u_s)": nb["residual_push_correlation"] + ["-"]},
        formats={"RMS error": ".4f", "chattering (1/s)": ".1f", "u_s share": ".3f",
                 "tanh saturated": ".3f", "RMS push G u_s": ".3f", "RMS residual r": ".3f",
                 "corr(r, G u_s)": ".3f"}))
    print("(off: the same controller without its sliding term)\n")
    print("The same with learning frozen (every network's rate 0):")
    print(format_table({"eps": nb["eps"], "RMS error": nb["frozen_rms_error_last_third"],
                        "chattering (1/s)": nb["frozen_chattering_index"]},
                       formats={"RMS error": ".4f", "chattering (1/s)": ".1f"}))


def plot(nb, out):
    fig, (ax_e, ax_c) = plt.subplots(1, 2, figsize=(10, 4))
    ax_e.loglog(nb["eps"], nb["rms_error_last_third"], "o-", label="learning")
    ax_e.loglog(nb["eps"], nb["frozen_rms_error_last_third"], "s--", label="learning frozen")
    ax_e.axhline(nb["no_sliding_rms_error_last_third"], color="k", lw=1, ls=":",
                 label="no sliding term")
    ax_e.set_ylabel("RMS tracking error, last third")
    ax_c.loglog(nb["eps"], nb["chattering_index"], "o-", label="learning")
    ax_c.loglog(nb["eps"], nb["frozen_chattering_index"], "s--", label="learning frozen")
    ax_c.set_ylabel("chattering index (variation of u per second)")
    for ax in (ax_e, ax_c):
        ax.set_xlabel("boundary layer eps")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle("Boundary layer: chattering falls with eps; the error is set by learning")
    anc.save_figure(fig, out, "lab_boundary_layer.png")


def main(fast=False, out="out/examples"):
    """Run the lab; returns the numbers behind the claim as a plain dict.

    Keys: ``T``, ``eps``; per eps (learning on) ``rms_error_last_third``,
    ``chattering_index``, ``u_s_share``, ``saturated_share``,
    ``rms_sliding_push``, ``rms_network_residual``,
    ``residual_push_correlation``; the run without a sliding term
    ``no_sliding_rms_error_last_third``, ``no_sliding_chattering_index``,
    ``no_sliding_rms_network_residual``; per eps with learning frozen
    ``frozen_rms_error_last_third``, ``frozen_chattering_index``.
    """
    fast, out = check_lab_args(fast, out)
    settings = SETTINGS["fast" if fast else "full"]
    print(f"Claim: {CLAIM}\n")
    nb = sweep(settings["T"], settings["eps"])
    print_tables(nb)
    plot(nb, out)
    return nb


# %%
if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
