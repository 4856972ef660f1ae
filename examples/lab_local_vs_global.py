"""Local against global approximators
==================================

Claim: trained with the same online gradient law first on region A and then only on
region B, both approximators learn B, but the local RBF network's error on A grows by
less than 1% while the global polynomial's grows more than fivefold: local learning does
not forget, global learning does (temporal crosstalk), the paper's motivation.

Lab: local against global learning. Two linear-in-the-parameters approximators of
the same function, a Gaussian RBF network and a polynomial, learn it with the same
normalized gradient law, of the shape of the paper's adaptive law (27), from the
same samples. Run ``python examples/lab_local_vs_global.py [--fast] [--out DIR]``;
the file is in jupytext's percent format, so ``jupytext --to notebook`` opens it
as a notebook.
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
CLAIM = ("trained with the same online gradient law first on region A and then only on region "
         "B, both approximators learn B, but the local RBF network's error on A grows by less "
         "than 1% while the global polynomial's grows more than fivefold: local learning does "
         "not forget, global learning does (temporal crosstalk), the paper's motivation.")

#: Online steps per region in each mode.
SETTINGS = {"full": {"steps": 20000}, "fast": {"steps": 3000}}

#: The two regions, the domain of both approximators, the learning rate and
#: the seed of the samples (each approximator sees the same ones).
REGION_A, REGION_B = (-6.0, -1.0), (1.0, 6.0)
DOMAIN = (-8.0, 8.0)
GAMMA = 0.2
SEED = 2026

#: Where the errors are measured: a fine grid over both regions.
GRID = np.linspace(-7.0, 7.0, 561)

# %% [markdown]
# Set-up
# ------
#
# The target is `y(z) = sin(1.2 z) + 0.1 z^2`. Each approximator is
# `theta^T xi(z)`: 33 Gaussian RBFs on a grid over [-8, 8] (local: each feature
# is nonzero only near its centre), or the monomials `(z / 8)^k`, k = 0..8
# (global: every feature is nonzero everywhere). Both learn online from samples
# drawn uniformly in a region, with the normalized gradient step
# `theta += gamma xi (y - theta^T xi) / |xi|^2`: first only on region A, then
# only on region B. The lab prints the largest error on each region after each
# phase.

# %%
def target(z):
    return np.sin(1.2 * z) + 0.1 * z ** 2


def polynomial(Z):
    """The global features ``(z / 8)^k``, k = 0..8."""
    return (Z / DOMAIN[1]) ** np.arange(9)


def approximators():
    """The local and the global approximator, by name."""
    return {"local (RBF)": anc.GaussianRBF.grid(*DOMAIN, 33, width_factor=0.8),
            "global (polynomial)": anc.FunctionBasis(polynomial, *DOMAIN)}


def train(basis, theta, region, steps, gamma, rng):
    """Online gradient learning from samples drawn in ``region`` (a normalized LMS step)."""
    theta = np.array(theta, dtype=float)
    for _ in range(steps):
        z = rng.uniform(*region)
        xi = basis(z)
        theta = theta + gamma * xi * (target(z) - theta @ xi) / (1e-9 + xi @ xi)
    return theta


def max_error(basis, theta, region):
    """The largest error of ``theta^T xi`` on the grid points in ``region``."""
    z = GRID[(GRID >= region[0]) & (GRID <= region[1])]
    return float(np.abs(basis(z) @ theta - target(z)).max())


def learn(basis, steps):
    """Train on A, then on B; the weights after each phase."""
    rng = np.random.default_rng(SEED)
    theta_A = train(basis, np.zeros(basis.n_features), REGION_A, steps, GAMMA, rng)
    return theta_A, train(basis, theta_A, REGION_B, steps, GAMMA, rng)


# %% [markdown]
# What the numbers show
# ---------------------
#
# Both approximators learn B: their error on B falls more than fivefold in the
# second phase. The RBF network's error on A barely moves while it learns B (by
# less than 1%), since its features centred in A are practically zero in B: the
# updates on B do not touch the weights that hold A. Every monomial is nonzero
# in both regions, so every update on B moves the whole polynomial, and its
# error on A grows more than fivefold: what it learned on A is overwritten.
# This temporal crosstalk is why the paper learns with local networks.

# %%
def errors(basis, theta_A, theta_AB):
    """The largest error on each region after each phase."""
    return {"error_A_after_A": max_error(basis, theta_A, REGION_A),
            "error_A_after_B": max_error(basis, theta_AB, REGION_A),
            "error_B_after_A": max_error(basis, theta_A, REGION_B),
            "error_B_after_B": max_error(basis, theta_AB, REGION_B)}


def plot(fits, out):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, (name, (basis, theta_A, theta_AB)) in zip(axes, fits.items()):
        ax.axvspan(*REGION_A, color="C0", alpha=0.08, label="region A (first)")
        ax.axvspan(*REGION_B, color="C3", alpha=0.08, label="region B (then)")
        ax.plot(GRID, target(GRID), "k--", lw=1.3, label="target")
        ax.plot(GRID, basis(GRID) @ theta_A, "C0", label="after A")
        ax.plot(GRID, basis(GRID) @ theta_AB, "C3", label="after A then B")
        ax.set_ylim(-3, 6)
        ax.set_title(name)
        ax.set_xlabel("z")
        ax.legend(fontsize=7, loc="upper center")
    fig.suptitle("Local learning remembers region A; global learning forgets it")
    anc.save_figure(fig, out, "lab_local_vs_global.png")


def main(fast=False, out="out/examples"):
    """Run the lab; returns the numbers behind the claim as a plain dict.

    Keys: ``steps``, ``approximator`` (the two names) and, one value per
    approximator, ``error_A_after_A``, ``error_A_after_B``,
    ``error_B_after_A``, ``error_B_after_B`` (the largest error on each
    region after each phase).
    """
    fast, out = check_lab_args(fast, out)
    steps = SETTINGS["fast" if fast else "full"]["steps"]
    print(f"Claim: {CLAIM}\n")
    fits = {name: (basis,) + learn(basis, steps) for name, basis in approximators().items()}
    rows = [errors(*fit) for fit in fits.values()]
    numbers = {"steps": steps, "approximator": list(fits)}
    numbers.update({key: [r[key] for r in rows] for key in rows[0]})
    nb = plain_numbers(numbers)
    print(f"Largest error on each region, {steps} steps per region:")
    print(format_table({"approximator": nb["approximator"],
                        "on A after A": nb["error_A_after_A"],
                        "on A after B": nb["error_A_after_B"],
                        "on B after A": nb["error_B_after_A"],
                        "on B after B": nb["error_B_after_B"]},
                       formats={k: ".4f" for k in ("on A after A", "on A after B",
                                                   "on B after A", "on B after B")}))
    plot(fits, out)
    return nb


# %%
if __name__ == "__main__":
    run_lab(main, f"Claim: {CLAIM}")
