"""Lab: the neural controller against LQR and gain scheduling.

The LQR baselines need a model; the neural controller needs only bounds on
G. With the true model LQR with feedforward is hard to beat; when the
designer's model is 30% off, or the actuators lose 30% of their
effectiveness, the learning pays. Run ``python examples/lab_neural_vs_lqr.py [--fast]``.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.studies.compare import (paper_controller_specs, paper_scenarios,  # noqa: E402
                                         plot_overlay, run_comparison)


def main(fast=False, out="out/examples"):
    T = 6.0 if fast else 60.0
    t = np.linspace(0, T, int(100 * T) + 1)
    xd, xd_dot = anc.paper_reference(t)
    scen = [s for s in paper_scenarios(t_loss=T / 2) if s.name == "model-mismatch"]
    specs = [s for s in paper_controller_specs() if s.label in ("neural", "lqr", "gainsched-lqr")]
    table = run_comparison(scen, specs, t, np.vstack([xd, xd_dot]), [0.5, -0.5], progress=print)
    fig, ax = plt.subplots(figsize=(8, 4))
    plot_overlay(table, "model-mismatch", ax=ax)
    anc.save_figure(fig, out, "lab_neural_vs_lqr.png")
    return table


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--out", default="out/examples")
    a = ap.parse_args()
    main(fast=a.fast, out=a.out)
