"""Lab: what drifts without sigma-modification.

With sigma = 0 the adaptive bounds obey psi' = gamma s q tanh(s q / eps) >= 0:
they can only grow, and under a persistent disturbance s never settles, so
psi (and with it the sliding gains) drifts upward without limit; the weights
wander too. The leakage -sigma (psi - psi0) in (27)-(28) bounds them.
Run ``python examples/lab_sigma_modification.py [--fast]``.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402


def disturbed_paper_plant(amplitude=0.5):
    """The paper's plant with a persistent additive disturbance on both rows."""
    base = anc.paper_plant()

    def f(t, x, params):
        d = amplitude * np.array([np.sin(2.3 * t) + 0.5, np.cos(1.7 * t) - 0.3])
        return base.f(t, x, params) + d

    return anc.control_affine_plant(f, base.G, 2, states=base.state_labels,
                                    inputs=base.input_labels, name="plant", truth=base.truth)


def main(fast=False, out="out/examples"):
    T = 8.0 if fast else 120.0
    plant = disturbed_paper_plant()
    t = np.linspace(0, T, int(50 * T) + 1)
    xd, xd_dot = anc.paper_reference(t)
    runs = {}
    for sigma in (0.0, 0.05):
        ctrl = anc.paper_controller(plant, sigma=sigma,
                                    gamma_psi=((0.5, 1e-4, 1e-4), (0.5, 1e-4, 1e-4)))
        loop = anc.closed_loop(plant, ctrl)
        X0 = anc.closed_loop_initial_state(loop, [0.5, -0.5])
        resp, info = anc.simulate(loop, t, np.vstack([xd, xd_dot]), X0)
        xc = np.asarray(resp.states)[2:]
        runs[sigma] = (np.linalg.norm(ctrl.psi(xc).reshape(6, -1), axis=0),
                       np.linalg.norm(xc[ctrl.law.sl_theta], axis=0))
        print(f"sigma = {sigma:4.2f}: |psi| at the end {runs[sigma][0][-1]:.3f}, "
              f"|theta| at the end {runs[sigma][1][-1]:.3f} ({info['engine']} engine: "
              f"{info['engine_reason']})")
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for sigma, (psi, th) in runs.items():
        axes[0].plot(t, psi, label=f"sigma = {sigma:g}")
        axes[1].plot(t, th, label=f"sigma = {sigma:g}")
    axes[0].set_ylabel("|psi|")
    axes[1].set_ylabel("|theta|")
    axes[1].set_xlabel("time (s)")
    axes[0].set_title("Adaptive bounds and weights under a persistent disturbance")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    anc.save_figure(fig, out, "lab_sigma_modification.png")
    return runs


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--out", default="out/examples")
    a = ap.parse_args()
    main(fast=a.fast, out=a.out)
