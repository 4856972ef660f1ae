"""How fast must the controller be sampled
=======================================

Claim: sampled at a period Ts, the paper's controller tracks within 10% of its fastest
rate's error up to Ts = 5 ms, and the error then grows steeply (at least fivefold before
the loop is lost); the loop stays bounded up to a largest stable period between 20 and
100 ms; and faster sampling does not reduce the chattering: at 1 ms the control's total
variation is more than twice its smallest value over the periods tried.

Lab: how fast must the paper's controller be sampled, and what does sampling do to the
chattering? Run ``python examples/lab_sample_rate.py [--fast] [--out DIR]``; the file is
in jupytext's percent format, so ``jupytext --to notebook`` opens it as a notebook.
"""

# %%
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.commands.labs import (check_lab_args, format_table,  # noqa: E402
                                              plain_numbers, run_lab)

#: The docstring's claim, without its prefix (tests/test_labs.py holds the two equal).
CLAIM = ("sampled at a period Ts, the paper's controller tracks within 10% of its fastest "
         "rate's error up to Ts = 5 ms, and the error then grows steeply (at least fivefold "
         "before the loop is lost); the loop stays bounded up to a largest stable period "
         "between 20 and 100 ms; and faster sampling does not reduce the chattering: at 1 ms "
         "the control's total variation is more than twice its smallest value over the "
         "periods tried.")

#: Horizon (s) of each mode: the paper's 60 s, and a third of it.
SETTINGS = {"full": {"T": 60.0}, "fast": {"T": 20.0}}

#: The sample periods tried (s), fastest first; then the largest stable one
#: is found between the last that holds and the first that does not, by
#: bisection to within RESOLUTION.
PERIODS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.04, 0.06, 0.08, 0.1)
RESOLUTION = 0.002

# %% [markdown]
# The sampled-data loop
# ---------------------
#
# `anc.paper_example(Ts=...)` builds the paper's example as a computer would
# run it: the plant sampled by `anc.sampled_plant` (integrated over each
# period with its input held, a zero-order hold) and the controller built
# with `dt=Ts`. At each sample the controller reads the state and the
# reference, computes u* by the same law as the continuous one, and updates
# eta, theta and psi by forward Euler over the period (then keeps the boxed
# weights in their box and psi >= 0). The loop is an ordinary
# `ct.interconnect` of two discrete blocks; `anc.simulate` runs it compiled.
#
# A period counts as stable when the run reaches its end with the state
# inside the networks' domain ([-8, 8] in both states); a run that leaves it
# has lost the local networks, and one whose plant integration fails over a
# period has diverged.
#
# For each period the lab prints the RMS tracking error over the last third,
# the chattering index (the total variation of u* per second, exact for a
# held signal) and the peak `|u*|`, and it reports how far forward Euler's
# adaptation step is from the exact solution of (27)-(28) over one period
# with the samples held.

# %%
def run(Ts, T):
    """The sampled loop at period ``Ts`` over (a whole number of periods of) ``T``.

    Returns the numbers of the run, or None when it is not stable.
    """
    T = Ts * np.floor(T / Ts + 1e-9)
    ex = anc.paper_example(T=T, Ts=Ts)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", anc.DomainWarning)
            resp, info = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, domain="raise",
                                      max_evaluations=ex.timepts.size)
    except anc.SimulationError:
        return None
    t = ex.timepts
    e = resp.outputs[:2] - ex.inputs[:2]
    last = t >= 2 * T / 3
    u = np.asarray(resp.outputs)[[resp.output_labels.index(lab)
                                  for lab in ex.ctrl.control_labels]]
    return {"rms_error_last_third": float(np.sqrt(np.mean(e[:, last] ** 2))),
            "chattering_index": anc.chattering_index(t, u),
            "peak_control": float(np.abs(u).max()), "engine": info["engine"],
            "time": t, "error": np.linalg.norm(e, axis=0)}


def largest_stable(T, stable, unstable):
    """Bisection between a stable and an unstable period, to within RESOLUTION."""
    while unstable - stable > RESOLUTION:
        mid = 0.5 * (stable + unstable)
        if run(mid, T) is None:
            unstable = mid
        else:
            stable = mid
    return stable


def euler_step_gap(Ts):
    """How far one Euler step of (27)-(28) is from the exact one, the samples held.

    With the samples held over a period, (27) is ``theta' = a (g - (theta -
    theta0)) / Ts`` with ``a = Ts Gamma sigma``: its exact step scales the
    update by ``(1 - e^-a) / a``, Euler's by 1. Returns the largest relative
    gap ``1 - (1 - e^-a) / a`` over the paper's networks and psi.
    """
    ctrl = anc.paper_controller()
    P = ctrl.law.parse_params(ctrl.params)
    a = Ts * max(float(np.max(P["rate_theta"] * P["sigma_theta"])),
                 float(np.max(P["gamma_psi"])) * P["sigma"])
    return float(1.0 - (1.0 - np.exp(-a)) / a)


# %% [markdown]
# What the numbers show
# ---------------------
#
# - Up to a few milliseconds the sampled loop is the continuous one: the
#   error is within 10% of the fastest rate's (the convergence test of the
#   suite shows the gap closing at first order in Ts).
# - Beyond, the zero-order hold delays the control by half a period on
#   average, and the error grows steeply, several-fold before the loop is
#   lost; past the largest stable period the state leaves the networks'
#   domain. The longer the run, the shorter that period: the slow growth of
#   the error over a run is what breaks it.
# - The chattering is smallest at intermediate periods. The paper's law
#   switches with sgn(s): in discrete time, inside the boundary layer, the
#   sign flips from one sample to the next, so the faster the sampling, the
#   more often u* jumps.
# - Forward Euler is what an embedded controller runs. Against the exact
#   solution of the adaptive laws over one period with the samples held, its
#   step differs by a fraction of about `a / 2`, with `a = Ts Gamma sigma`:
#   about 0.1% for the paper's fastest network (Gamma = 5, sigma = 0.01) at
#   the largest stable period, and less at shorter ones, so the price of
#   sampling is the hold, not the adaptation's discretization. Euler's step
#   stays stable while `a < 2`, far beyond any period the loop tolerates.

# %%
def sweep(T):
    """Every period of PERIODS, then the bisection: the numbers and the error curves."""
    rows, curves, engines = {}, {}, set()
    for Ts in PERIODS:
        r = run(Ts, T)
        rows[Ts] = r
        if r is not None:
            curves[Ts] = (r.pop("time"), r.pop("error"))
            engines.add(r.pop("engine"))
    stable = [Ts for Ts in PERIODS if rows[Ts] is not None]
    unstable = [Ts for Ts in PERIODS if rows[Ts] is None and Ts > max(stable)]
    if not stable or not unstable:
        raise RuntimeError(f"lab_sample_rate: expected stable and unstable periods in "
                           f"{PERIODS}; stable: {stable}")
    ts_max = largest_stable(T, max(stable), min(unstable))
    top = run(ts_max, T)
    numbers = {
        "T": T, "Ts": list(PERIODS), "stable": [rows[Ts] is not None for Ts in PERIODS],
        "stable_Ts": stable,
        "rms_error_last_third": [rows[Ts]["rms_error_last_third"] for Ts in stable],
        "chattering_index": [rows[Ts]["chattering_index"] for Ts in stable],
        "peak_control": [rows[Ts]["peak_control"] for Ts in stable],
        "largest_stable_Ts": ts_max, "resolution": RESOLUTION,
        "rms_error_at_largest_stable": top["rms_error_last_third"],
        "euler_step_gap_at_largest_stable": euler_step_gap(ts_max),
    }
    return plain_numbers(numbers), curves, sorted(engines)


def print_table(nb, engines):
    print(f"The paper's example sampled at Ts, {nb['T']:g} s ({', '.join(engines)} engine):")
    print(format_table({
        "Ts (ms)": [1e3 * Ts for Ts in nb["stable_Ts"]],
        "RMS error, last third": nb["rms_error_last_third"],
        "chattering (1/s)": nb["chattering_index"], "peak |u*|": nb["peak_control"]},
        formats={"Ts (ms)": "g", "RMS error, last third": ".4f", "chattering (1/s)": ".0f",
                 "peak |u*|": ".1f"}))
    lost = [1e3 * Ts for Ts, ok in zip(nb["Ts"], nb["stable"]) if not ok]
    print(f"Not stable (the loop diverges: its state leaves the networks' domain, or the "
          f"plant's integration over a period fails): Ts = {lost} ms")
    print(f"\nLargest stable period: {1e3 * nb['largest_stable_Ts']:.1f} ms (to within "
          f"{1e3 * nb['resolution']:g} ms), RMS error there "
          f"{nb['rms_error_at_largest_stable']:.4f}; forward Euler's adaptation step there "
          f"differs from the exact one by {100 * nb['euler_step_gap_at_largest_stable']:.2g}%.")


def plot(nb, curves, out):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    Ts = np.array(nb["stable_Ts"]) * 1e3
    ax = axes[0]
    ax.loglog(Ts, nb["rms_error_last_third"], "o-", label="RMS error")
    ax2 = ax.twinx()
    ax2.semilogx(Ts, nb["chattering_index"], "s--", color="C1", label="chattering")
    ax.axvline(1e3 * nb["largest_stable_Ts"], color="k", ls=":", label="largest stable Ts")
    ax.set_xlabel("sample period Ts (ms)")
    ax.set_ylabel("RMS error, last third")
    ax2.set_ylabel("chattering index (1/s)")
    ax.set_xlim(0.8 * Ts.min(), 1.5 * 1e3 * nb["largest_stable_Ts"])
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="upper center", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    for Ts_, (t, e) in curves.items():
        axes[1].semilogy(t, np.maximum(e, 1e-6), lw=0.7, label=f"Ts = {1e3 * Ts_:g} ms")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("|e(t)|")
    axes[1].legend(fontsize=7, ncol=2)
    axes[1].grid(alpha=0.3)
    fig.suptitle("The paper's example, sampled")
    anc.save_figure(fig, out, "lab_sample_rate.png")


def main(fast=False, out="out/examples"):
    """Run the lab; returns the numbers behind the claim as a plain dict.

    Keys: ``T``, ``Ts`` (the periods tried), ``stable`` (one bool per
    period), ``stable_Ts`` and, one value per stable period,
    ``rms_error_last_third``, ``chattering_index``, ``peak_control``; then
    ``largest_stable_Ts`` (to
    within ``resolution``), ``rms_error_at_largest_stable`` and
    ``euler_step_gap_at_largest_stable``.
    """
    fast, out = check_lab_args(fast, out)
    print(f"Claim: {CLAIM}\n")
    nb, curves, engines = sweep(SETTINGS["fast" if fast else "full"]["T"])
    print_table(nb, engines)
    plot(nb, curves, out)
    return nb


# %%
if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
