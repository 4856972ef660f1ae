"""Lab: local against global learning, the paper's motivation.

Train two linear-in-the-parameters approximators of the same function with
the same online gradient law, theta' = gamma xi (y - theta^T xi) (the shape
of the paper's adaptive law (27)): first on region A only, then on region B
only. The local network (Gaussian RBFs) keeps what it learned on A while it
learns B; the global one (a polynomial) forgets A: temporal crosstalk.

Run ``python examples/lab_local_vs_global.py [--fast]``.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402


def target(z):
    return np.sin(1.2 * z) + 0.1 * z ** 2


def train(basis, theta, region, steps, gamma, rng):
    """Online gradient learning from samples drawn in ``region`` (a normalized LMS step)."""
    for _ in range(steps):
        z = rng.uniform(*region)
        xi = basis(z)
        theta = theta + gamma * xi * (target(z) - theta @ xi) / (1e-9 + xi @ xi)
    return theta


def main(fast=False, out="out/examples"):
    rng = np.random.default_rng(2026)
    steps = 3000 if fast else 20000
    A, B = (-6.0, -1.0), (1.0, 6.0)
    local = anc.GaussianRBF.grid(-8.0, 8.0, 33, width_factor=0.8)
    scale = 8.0
    poly = anc.FunctionBasis(lambda Z: (Z / scale) ** np.arange(9), -8.0, 8.0)
    z = np.linspace(-7, 7, 561)
    inA = (z >= A[0]) & (z <= A[1])
    results = {}
    for name, basis in (("local (RBF)", local), ("global (polynomial)", poly)):
        th = np.zeros(basis.n_features)
        th_A = train(basis, th, A, steps, 0.2, rng)
        th_AB = train(basis, th_A, B, steps, 0.2, rng)
        errA_before = np.abs(basis(z[inA]) @ th_A - target(z[inA])).max()
        errA_after = np.abs(basis(z[inA]) @ th_AB - target(z[inA])).max()
        results[name] = (basis, th_A, th_AB, errA_before, errA_after)
        print(f"{name:>20s}: max error on region A after training on A {errA_before:.3f}, "
              f"after then training on B {errA_after:.3f}")

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, (name, (basis, th_A, th_AB, _, _)) in zip(axes, results.items()):
        ax.axvspan(*A, color="C0", alpha=0.08, label="region A (first)")
        ax.axvspan(*B, color="C3", alpha=0.08, label="region B (then)")
        ax.plot(z, target(z), "k--", lw=1.3, label="target")
        ax.plot(z, basis(z) @ th_A, "C0", label="after A")
        ax.plot(z, basis(z) @ th_AB, "C3", label="after A then B")
        ax.set_ylim(-3, 6)
        ax.set_title(name)
        ax.set_xlabel("z")
        ax.legend(fontsize=7, loc="upper center")
    fig.suptitle("Local learning remembers region A; global learning forgets it")
    anc.save_figure(fig, out, "lab_local_vs_global.png")
    return results


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--out", default="out/examples")
    a = ap.parse_args()
    main(fast=a.fast, out=a.out)
