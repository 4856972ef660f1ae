"""Lab: the boundary layer eps trades chattering against tracking error.

The sliding term uses tanh(s q / eps). A thin layer (small eps) switches
hard: small tracking error, much chattering. A thick layer is smooth but
lets the error grow. The sweep changes eps through ``params`` only, without
rebuilding the controller. Run ``python examples/lab_boundary_layer.py [--fast]``.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import adaptive_nn_control as anc  # noqa: E402
from adaptive_nn_control.studies.metrics import tracking_metrics  # noqa: E402


def main(fast=False, out="out/examples"):
    T = 6.0 if fast else 40.0
    eps_values = [0.1, 2.0] if fast else [0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0]
    ex = anc.paper_example(T=T)
    rows = []
    for eps in eps_values:
        resp, info = ex.simulate(params={"nsmc_eps": eps})
        e = np.asarray(resp.outputs[:2]) - ex.inputs[:2]
        u = np.asarray(resp.outputs[2:4])
        m = tracking_metrics(ex.timepts, e, u)
        rows.append((eps, m.rms_error_last_third, m.chattering_index, info["rhs_evaluations"]))
        print(f"eps = {eps:5.2f}: RMS error (last third) {m.rms_error_last_third:.4f}, "
              f"chattering {m.chattering_index:9.1f} /s, {info['rhs_evaluations']} evaluations, "
              f"{info['wall_time_s']:.2f} s on the {info['engine']} engine")
    rows = np.array(rows)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(rows[:, 2], rows[:, 1], "o-")
    for eps, err, chat, _ in rows:
        ax.annotate(f"eps={eps:g}", (chat, err), fontsize=8, xytext=(4, 4),
                    textcoords="offset points")
    ax.set_xlabel("chattering index (total variation of u per second)")
    ax.set_ylabel("RMS tracking error, last third")
    ax.set_title("Boundary layer: chattering against tracking error")
    ax.grid(alpha=0.3, which="both")
    anc.save_figure(fig, out, "lab_boundary_layer.png")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--out", default="out/examples")
    a = ap.parse_args()
    main(fast=a.fast, out=a.out)
