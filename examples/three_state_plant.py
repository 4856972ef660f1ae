"""A three-state plant of your own
===============================

A 3 x 3 plant through the same builder: hat-function networks, learning from zero.

The plant is ``xdot = -x + 0.5 sin(roll(x)) + G(x) u`` with a diagonally
dominant, state-dependent G. The controller knows only elementwise bounds
on G. Run ``python examples/three_state_plant.py [--fast]``.
"""


import control as ct
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc
from adaptive_nn_control.commands.labs import run_lab  # noqa: E402


def f(x):
    return -x + 0.5 * np.sin(np.roll(x, -1))


def G(x):
    g = 0.1 * np.sin(x)[None, :] * np.ones((3, 1))
    np.fill_diagonal(g, 1.0 + 0.2 * np.cos(x))
    return g


def main(fast=False, out="out/examples"):
    n = 3
    plant = anc.control_affine_plant(f, G, n)
    G_lower = np.full((n, n), -0.12)
    G_upper = np.full((n, n), 0.12)
    np.fill_diagonal(G_lower, 0.75)
    np.fill_diagonal(G_upper, 1.25)
    basis = anc.HatBasis(-4.0, 4.0, 17)                    # partition of unity
    # each f_j and g_jk is a sum of one-state networks
    f_nets = [[anc.Network(basis, k, rate=2.0) for k in range(n)] for _ in range(n)]
    G_nets = [[anc.Network(basis, k, theta0=0.5 * (G_lower[j, k] + G_upper[j, k]), rate=0.05)
               for k in range(n)] for j in range(n)]
    ctrl, clsys = anc.create_neural_smc_iosystem(
        plant, f_nets, G_nets, G_lower, G_upper, eps=0.1, sigma=0.05, gamma_psi=0.5)

    T = 10.0 if fast else 60.0
    t = np.linspace(0, T, int(100 * T) + 1)
    w = np.array([0.4, 0.55, 0.7])
    xd = np.sin(w[:, None] * t) * np.array([1.0, 1.5, 2.0])[:, None]
    xd_dot = np.cos(w[:, None] * t) * (w * np.array([1.0, 1.5, 2.0]))[:, None]
    X0 = anc.closed_loop_initial_state(clsys, [0.5, 0.2, -0.1])
    resp = ct.input_output_response(clsys, t, np.vstack([xd, xd_dot]), X0,
                                    solve_ivp_kwargs={"rtol": 1e-3, "atol": 1e-6})
    anc.check_response(resp)
    e = np.linalg.norm(resp.outputs[:n] - xd, axis=0)
    print(f"RMS error first 5 s: {np.sqrt(np.mean(e[t <= 5] ** 2)):.4f}, "
          f"last third: {np.sqrt(np.mean(e[t >= 2 * T / 3] ** 2)):.4f}")
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.semilogy(t, e)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|e|")
    ax.set_title("3 x 3 plant: tracking error")
    anc.save_figure(fig, out, "three_state_plant.png")
    return resp


if __name__ == "__main__":
    run_lab(main, 'A three-state plant of your own')
