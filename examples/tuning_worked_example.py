"""Tuning on your own plant: a worked example
==========================================

Claim: on a plant of your own, bounds on G measured over the domain, hat-function
networks on that domain and rates scaled to the channels they learn give a loop whose
tracking error over the last third is less than a fifth of its error over the first
third, while bounds that are wrong (a lower bound above the truth) show: the adaptive
bounds psi end more than 1.5 times larger, and the tracking error is larger.

The tuning guide's worked example (docs/tuning.md), step by step, on a two-room thermal
plant that is not in the package. Run ``python examples/tuning_worked_example.py
[--fast] [--out DIR]``; the file is in jupytext's percent format.
"""

# %%

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.plants.demo import widen_bounds  # noqa: E402
from adaptive_nn_control.commands.labs import run_lab, check_lab_args, plain_numbers  # noqa: E402

#: The docstring's claim, without its prefix.
CLAIM = ("on a plant of your own, bounds on G measured over the domain, hat-function "
         "networks on that domain and rates scaled to the channels they learn give a loop "
         "whose tracking error over the last third is less than a fifth of its error over "
         "the first third, while bounds that are wrong (a lower bound above the truth) show: "
         "the adaptive bounds psi end more than 1.5 times larger, and the tracking error is "
         "larger.")

#: Horizon (s) of each mode.
SETTINGS = {"full": {"T": 60.0}, "fast": {"T": 30.0}}

#: The domain of the temperatures (deviation from ambient, K), where the networks live.
DOMAIN = (-4.0, 4.0)

# %% [markdown]
# Step 0: the plant
# -----------------
#
# Two rooms, temperatures x1 and x2 (deviations from ambient), heat loss to
# outside and between the rooms, and a heater per room whose effectiveness
# falls as its room warms (`G` depends on the state), with some heat leaking
# into the other room. The designer knows the structure only roughly; the
# networks learn f and every entry of G.

# %%
def f(x):
    """Losses: to outside, between the rooms, and a nonlinear convection term."""
    return np.array([-0.5 * x[0] - 0.3 * (x[0] - x[1]) - 0.05 * x[0] * abs(x[0]),
                     -0.4 * x[1] + 0.3 * (x[0] - x[1]) - 0.05 * x[1] * abs(x[1])])


def G(x):
    """Heater effectiveness: falls with the room's temperature; a tenth leaks across."""
    return np.array([[1.0 / (1.0 + 0.05 * x[0] ** 2), 0.1],
                     [0.1, 0.8 / (1.0 + 0.05 * x[1] ** 2)]])


def the_plant():
    return anc.control_affine_plant(f, G, 2, states=["x1", "x2"], name="rooms")


# %% [markdown]
# Step 1: bounds on G, and the M-matrix condition
# -----------------------------------------------
#
# Sample G over the domain, take each entry's range and widen it by a margin
# (here 20%) for what the model does not know. The bounds must pass the
# M-matrix condition: `anc.find_pairing` picks the pairing and returns the
# Jacobi radius rho (below 1 is required; smaller gives smaller sliding gains).

# %%
def measured_bounds(margin=0.2, num=41):
    axis = np.linspace(*DOMAIN, num)
    Gs = np.array([G(np.array([a, b])) for a in axis for b in axis])
    return widen_bounds(Gs.min(axis=0), Gs.max(axis=0), margin)


# %% [markdown]
# Step 2: bases, rates, eps, sigma, c and k
# -----------------------------------------
#
# - Bases: hat functions on the domain, 9 knots per state; a network on x1
#   and one on x2 per unknown function (summed), so every f_j and g_jk is
#   learned. Hat functions are a partition of unity, so the weights of the G
#   networks are projected into the bounds.
# - Rates: the f networks see `s_j`, the G networks `s_j u_k` with `|u|` of a
#   few units here, so their rate is ten times smaller.
# - eps (the tanh layer of psi's switching) 0.1, sigma 0.01, c = 1, k = 1.

# %%
def controller(plant, L, U):
    hat = anc.HatBasis(*DOMAIN, 9)
    f_nets = [[anc.Network(hat, "x1", rate=2.0), anc.Network(hat, "x2", rate=2.0)]
              for _ in range(2)]
    mid = 0.5 * (L + U)
    G_nets = [[[anc.Network(hat, "x1", theta0=0.5 * mid[j, k], rate=0.2),
                anc.Network(hat, "x2", theta0=0.5 * mid[j, k], rate=0.2)]
               for k in range(2)] for j in range(2)]
    return anc.create_neural_smc_iosystem(plant, f_nets, G_nets, L, U, c=1.0, k=1.0,
                                          eps=0.1, sigma=0.01, gamma_psi=0.5, psi0=0.01)


def reference(t):
    xd = np.vstack([2.0 * np.sin(0.3 * t), 1.5 * np.sin(0.2 * t + 1.0)])
    xd_dot = np.vstack([0.6 * np.cos(0.3 * t), 0.3 * np.cos(0.2 * t + 1.0)])
    return xd, xd_dot


def run(L, U, T):
    """One run with bounds (L, U); the numbers and the error curve."""
    plant = the_plant()
    ctrl, loop = controller(plant, L, U)
    t = np.linspace(0.0, T, int(50 * T) + 1)
    xd, xd_dot = reference(t)
    X0 = anc.closed_loop_initial_state(loop, [0.5, -0.5])
    resp, info = anc.simulate(loop, t, np.vstack([xd, xd_dot]), X0,
                              max_evaluations=int(20_000 * T))
    e = np.linalg.norm(resp.outputs[:2] - xd, axis=0)
    first, last = t <= T / 3, t >= 2 * T / 3
    clipped = resp.outputs[loop.output_index["G_clipped"]]
    psi = ctrl.psi(resp)
    u_s = np.abs(resp.outputs[[loop.output_index[f"u_s[{k}]"] for k in range(2)]])
    return {"rms_first_third": float(np.sqrt(np.mean(e[first] ** 2))),
            "psi_end": float(np.linalg.norm(psi[:, :, -1])),
            "mean_abs_u_s_last_third": float(np.mean(u_s[:, last])),
            "rms_last_third": float(np.sqrt(np.mean(e[last] ** 2))),
            "mean_G_clipped": float(np.mean(clipped)),
            "max_domain_excess": float(np.max(resp.outputs[loop.output_index["domain_excess"]])),
            "engine": info["engine"]}, (t, e)


# %% [markdown]
# Step 3: read the diagnostics, and what wrong bounds look like
# -------------------------------------------------------------
#
# The controller's outputs `G_clipped` (how many entries of the raw estimate
# of G are held at a bound), `domain_excess` (how far the state is outside
# the networks' domain) and `u_s` (the sliding term), with the states psi,
# say whether the design's assumptions hold. The second run declares a lower
# bound on g_22 above its true range. The estimate of g_22 cannot reach the
# truth; the reconstruction error it leaves is what psi learns to bound, so
# psi grows, and the error is larger. (With hat-function networks the
# projection keeps the raw estimate inside its box, so `G_clipped` stays low
# here; with bases that are not a partition of unity it is the first sign.)

# %%
def main(fast=False, out="out/examples"):
    """Run the worked example; returns the numbers behind its claim as a plain dict."""
    fast, out = check_lab_args(fast, out)
    print(f"Claim: {CLAIM}\n")
    T = SETTINGS["fast" if fast else "full"]["T"]
    L, U = measured_bounds()
    p, M, rho = anc.find_pairing(L, U)
    print(f"bounds on G over {DOMAIN}: lower {L.round(3).tolist()}, upper "
          f"{U.round(3).tolist()}; pairing {tuple(int(i) for i in p)}, Jacobi radius "
          f"{rho:.3f} (< 1 required)")
    good, curve = run(L, U, T)
    L_bad = L.copy()
    L_bad[1, 1] = 1.2 * U[1, 1]                      # a lower bound above the truth
    U_bad = U.copy()
    U_bad[1, 1] = 1.5 * U[1, 1]
    bad, curve_bad = run(L_bad, U_bad, T)
    for label, r in (("measured bounds", good), ("wrong bound on g22", bad)):
        print(f"{label}: RMS error first third {r['rms_first_third']:.4f}, last third "
              f"{r['rms_last_third']:.4f}; |psi| at the end {r['psi_end']:.4f}; mean |u_s| "
              f"over the last third {r['mean_abs_u_s_last_third']:.4f}; mean G_clipped "
              f"{r['mean_G_clipped']:.2f}; max domain_excess {r['max_domain_excess']:.3g} "
              f"({r['engine']} engine)")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.semilogy(*curve, label="measured bounds")
    ax.semilogy(*curve_bad, label="wrong bound on g22")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|e(t)|")
    ax.grid(alpha=0.3)
    ax.legend()
    anc.save_figure(fig, out, "tuning_worked_example.png")
    return plain_numbers({"T": T, "rho": rho,
                          **{f"good_{k}": v for k, v in good.items() if k != "engine"},
                          **{f"bad_{k}": v for k, v in bad.items() if k != "engine"}})


# %%
if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
