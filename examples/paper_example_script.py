"""The paper's example, step by step
=================================

The paper's example, wired by hand with plain python-control.

This is what a user's own comparison script looks like: build the truth
plant and the neural sliding-mode controller, connect them by signal name
with ``ct.interconnect``, simulate with ``ct.input_output_response``, and
plot. Run it with ``python examples/paper_example_script.py [--fast]``.
"""


import control as ct
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc
from adaptive_nn_control.commands.labs import run_lab  # noqa: E402


def main(fast=False, out="out/examples"):
    T = 8.0 if fast else 60.0
    plant = anc.paper_plant()                 # truth model (47)
    ctrl = anc.paper_controller(plant)        # eight MRA networks, bounds from (47)

    refs = ["xd[0]", "xd[1]", "xd_dot[0]", "xd_dot[1]"]
    signals = ["x", "z", "u[0]", "u[1]", "s[0]", "s[1]",
               "u_ce[0]", "u_ce[1]", "u_s[0]", "u_s[1]"]
    # outputs= keeps the signal names on the closed loop's outputs
    loop = ct.interconnect([plant, ctrl], inplist=refs, inputs=refs,
                           outlist=signals, outputs=signals)

    t = np.linspace(0.0, T, int(100 * T) + 1)
    xd, xd_dot = anc.paper_reference(t)
    X0 = np.concatenate([[0.5, -0.5], ctrl.initial_state()])
    resp = ct.input_output_response(
        loop, t, np.vstack([xd, xd_dot]), X0,
        solve_ivp_method="RK23", solve_ivp_kwargs={"rtol": 1e-3, "atol": 1e-6})
    anc.check_response(resp)                  # raises on failure or non-finite values

    e = np.linalg.norm(resp.outputs[:2] - xd, axis=0)
    print(f"RMS tracking error, first second: {np.sqrt(np.mean(e[t <= 1] ** 2)):.4f}")
    print(f"RMS tracking error, last third:   {np.sqrt(np.mean(e[t >= 2 * T / 3] ** 2)):.4f}")

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    anc.plot_tracking(resp.time, resp.outputs[:2], xd, ax=axes[:2])
    axes[2].plot(t, resp.outputs["u_ce[0]"], label="u1 (certainty equivalent)")
    axes[2].plot(t, resp.outputs["u_s[0]"], label="u1 (sliding)")
    axes[2].set_ylabel("u1")
    axes[2].legend(fontsize=8)
    anc.save_figure(fig, out, "paper_example_script.png")
    return resp


if __name__ == "__main__":
    run_lab(main, "The paper's example, step by step")
