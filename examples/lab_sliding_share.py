# %% [markdown]
# # Lab: the sliding mode's share of the control
#
# Section 4 of the paper says that as the networks improve, the certainty-equivalent
# control takes a larger share of the control and the sliding mode a smaller one. This
# lab measures that share, RMS|u_s| / RMS|u_ce| per 10 s window, in the paper's example
# under the settings that could make it fall, and measures why it does or does not.
# (The per-network leakage, `nsmc_sigma_<network>`, acts on the weights, not on psi,
# whose leakage is the shared sigma, so it is not among the settings.)

# %%
"""The sliding mode's share of the control
=======================================

Claim: in the paper's example the sliding mode's share of the control,
RMS|u_s| / RMS|u_ce|, grows as the networks learn whenever the bounds psi adapt by the
paper's law (28), whatever sigma, eps, rate or leakage of psi, psi0 or sliding variant
is tried, because psi only rises; it falls, as section 4 says, only with psi held fixed
(gamma_psi = 0, psi0 > 0) and a boundary layer eps wide enough for tanh(s q / eps) to
leave saturation as s shrinks, and then because the networks learn: with them frozen it
stays flat.

The sliding term is ``u_s ~ M^-1 sum_m psi_jm |tanh(s_j q_m / eps)| |q_m|`` with
``q = (1, u_ce)``; its multiplier channels (m >= 1, ``|q_m| = |u_ce,m|``) make
nearly all of it, so the share is about ``M^-1 psi_g tanh_g``: it grows with the
bounds psi and falls only as tanh leaves saturation. psi obeys (28),
``psi' = gamma_psi (s q tanh(s q / eps) - sigma (psi - psi0))``: it rises towards
``psi0 + s q tanh(s q / eps) / sigma`` (with ``|q|`` in the tens, far above what the
model error needs) and leaks only at the rate ``sigma gamma_psi``.

The study itself is :mod:`adaptive_nn_control.studies.sliding_share` (its full run
is committed as ``docs/results/sliding_share.json``); this lab runs it, prints the
mechanism window by window, checks the claim against its own numbers and plots it.
Run ``python examples/lab_sliding_share.py [--fast] [--out DIR]``; ``--fast`` runs
only the default, the fixed bounds with eps = 20 and both with the networks frozen.
"""


import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import adaptive_nn_control as anc
from adaptive_nn_control.commands.labs import run_lab  # noqa: E402
from adaptive_nn_control.studies.sliding_share import run_study  # noqa: E402

#: The docstring's claim, as a constant: a lab opened as a notebook has no docstring.
CLAIM = ("Claim: in the paper's example the sliding mode's share of the control, RMS|u_s| / "
         "RMS|u_ce|, grows as the networks learn whenever the bounds psi adapt by the paper's "
         'law (28), whatever sigma, eps, rate or leakage of psi, psi0 or sliding variant is '
         'tried, because psi only rises; it falls, as section 4 says, only with psi held fixed '
         '(gamma_psi = 0, psi0 > 0) and a boundary layer eps wide enough for tanh(s q / eps) '
         'to leave saturation as s shrinks, and then because the networks learn: with them '
         'frozen it stays flat.')

#: The cases drawn in the figure (those the run has).
SHOWN = ("default", "fixed, eps=20", "fixed, eps=20, frozen", "default, frozen")


# %% [markdown]
# What sets the share, window by window
# -------------------------------------
#
# For each case: the share, psi's multiplier channels (RMS of their norm), the value
# they relax towards, the `|q|`-weighted `|tanh(s q / eps)|`, the fraction of samples with
# `|s q / eps| > 2`, and the share the sliding term would need to cancel the networks'
# remaining model error exactly (their reconstruction error, relative to u_ce).

# %%
def _number(v, fmt):
    """``v`` formatted, or '-' right-aligned in the same width when it is None."""
    width = fmt.split(".")[0]
    return format(v, fmt) if v is not None else "-".rjust(int(width or 1))


def print_mechanism(case):
    """The measures of one case, one line per window and one for the last third."""
    print(f"\n{case['key']}: {case['what']}")
    if not case["success"]:
        print(f"  failed: {case['error']}")
        return
    leak = {k: "never" if v is None else f"{v:.3g} s" for k, v in case["leak_time_s"].items()}
    print(f"  psi leaks in 1/(sigma gamma_psi) = {leak['f']} (f channels), {leak['g']} "
          "(multiplier channels)")
    print("      window     share    psi_g   target  tanh_g  saturated  needed   |u_ce|")
    for w in [*case["windows"], case["last_third"]]:
        cells = [_number(w[k], f) for k, f in (("share", "8.3g"), ("psi_g", "8.3g"),
                                                ("psi_g_target", "8.3g"), ("tanh_g", "7.2f"),
                                                ("saturated_g", "10.2f"),
                                                ("needed_share", "7.3g"), ("rms_u_ce", "8.3g"))]
        print(f"  {w['start']:4.0f}-{w['end']:<4.0f} s " + " ".join(cells))
    print(f"  share x{_number(case['change'], '.2f')} from the first 10 s to the last third: "
          f"{case['trend']}; tracking error over the last third "
          f"{case['rms_error_last_third']:.3g}")


# %% [markdown]
# The claim, checked against the run's own numbers
# ------------------------------------------------

# %%
def check_claim(result):
    """Each part of the claim, as a named boolean, from the study's numbers."""
    ok = [c for c in result["cases"] if c["success"]]
    learning = [c for c in ok if not c["frozen"]]
    adaptive = [c for c in learning if c["adaptive"]]
    falls = [c for c in ok if c["trend"] == "falls"]
    twins = {c["control_of"]: c for c in ok if c["control_of"]}

    def first_last(c, key):
        return c["windows"][0][key], c["last_third"][key]

    return {
        "the default share grows": any(c["key"] == "default" and c["trend"] == "grows"
                                       for c in ok),
        "every adaptive case grows": bool(adaptive) and all(c["trend"] == "grows"
                                                            for c in adaptive),
        "in every adaptive case psi grows by at least the share's factor": all(
            first_last(c, "psi_g")[1] >= c["change"] * first_last(c, "psi_g")[0]
            for c in adaptive),
        "in every adaptive case tanh_g falls (so the growth is psi's)": all(
            first_last(c, "tanh_g")[1] < first_last(c, "tanh_g")[0] for c in adaptive),
        "the share falls in some case": bool(falls),
        "where it falls psi is fixed": all(not c["adaptive"] for c in falls),
        "where it falls tanh_g falls": all(
            first_last(c, "tanh_g")[1] < first_last(c, "tanh_g")[0] for c in falls),
        "fixed bounds with the default eps do not fall": all(
            c["trend"] != "falls" for c in learning
            if not c["adaptive"] and c["case"]["eps"] is None),
        "with the networks frozen it does not fall": bool(falls) and all(
            c["key"] in twins and twins[c["key"]]["trend"] != "falls" for c in falls),
    }


# %% [markdown]
# The figure
# ----------

# %%
def plot(result, out):
    """Share, psi_g, tanh_g and the needed share per window for the cases in SHOWN."""
    cases = [c for key in SHOWN for c in result["cases"] if c["key"] == key and c["success"]]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    panels = (("share", "share RMS|u_s| / RMS|u_ce|"), ("psi_g", "psi, multiplier channels"),
              ("tanh_g", "|tanh(s q / eps)|, weighted"), ("needed_share", "needed share"))
    for ax, (key, label) in zip(axes.flat, panels):
        for c in cases:
            mid = [0.5 * (w["start"] + w["end"]) for w in c["windows"]]
            ax.plot(mid, [w[key] for w in c["windows"]], "o--" if c["frozen"] else "o-",
                    label=c["key"])
        ax.set_ylabel(label)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("window centre (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("The sliding mode's share of the control, per 10 s window")
    return anc.save_figure(fig, out, "lab_sliding_share.png")


# %% [markdown]
# Run it
# ------

# %%
def main(fast=False, out="out/examples"):
    print(CLAIM)
    result = run_study(fast=fast, echo=None)
    for case in result["cases"]:
        print_mechanism(case)
    checks = check_claim(result)
    print()
    for name, ok in checks.items():
        print(f"{'holds' if ok else 'FAILS'}: {name}")
    plot(result, out)
    return {"claim": CLAIM, "checks": checks, **result}


if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
