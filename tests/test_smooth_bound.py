"""The smooth variant's ultimate bound: (29)-(30) with the residual of its tanh switching.

``sliding='smooth'`` replaces sgn(s_k) by tanh(s_k / delta), so (23) holds up to
a residual r_j <= kappa delta gbar_j sum_m (M^-1 psi)_jm |q_m| per row.
``smooth_residual`` bounds its sum along a run, and ``uub_bound(...,
residual=...)`` adds it to lambda. The Lyapunov function along the run must
then respect the sharper form (29) and the envelope (30), as for the exact law.
"""

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

import adaptive_nn_control as anc
from adaptive_nn_control.law.analysis import smooth_residual, uub_bound
from adaptive_nn_control.law.gains import KAPPA

from test_controller import hat_networks, loose_bounds, plant_and_truth, sine_refs


def _run(n, sliding, delta=0.05):
    plant, f, G = plant_and_truth(n)
    L, U = loose_bounds(G, n)
    basis = anc.HatBasis(-4.0, 4.0, 17)
    f_nets, G_nets = hat_networks(n, basis, 2.0, 0.05, 0.5 * (L + U))
    ctrl, clsys = anc.create_neural_smc_iosystem(
        plant, f_nets, G_nets, L, U, eps=0.1, sigma=0.05, gamma_psi=0.5, psi0=0.01,
        sliding=sliding, delta=delta)
    t, refs = sine_refs(n, 30.0)
    X0 = anc.closed_loop_initial_state(clsys, 0.5 - 0.3 * np.arange(n))
    resp, _ = anc.simulate(clsys, t, refs, X0, max_evaluations=2_000_000)
    return plant, f, G, ctrl, clsys, t, refs, resp


@pytest.mark.parametrize("n", [1, 3])
def test_smooth_variant_respects_its_widened_lyapunov_bound(n):
    plant, f, G, ctrl, clsys, t, refs, resp = _run(n, "smooth")
    lo, hi = -np.full(n, 4.0), np.full(n, 4.0)
    x = resp.outputs[:n]
    assert np.all((x >= lo[:, None]) & (x <= hi[:, None]))
    xc = np.asarray(resp.states)[n:]
    u_ce = resp.outputs[[clsys.output_index[f"u_ce[{k}]"] for k in range(n)]]
    r = smooth_residual(ctrl, ctrl.psi(xc), u_ce)
    assert r > 0
    bound = uub_bound(ctrl, f, G, lo, hi, residual=r)
    exact = uub_bound(_run(n, "exact")[3], f, G, lo, hi)
    assert bound.lam == pytest.approx(exact.lam + r, rel=1e-9)   # the same design plus r
    assert bound.mu > exact.mu                                   # what smoothing costs
    s = resp.outputs[[clsys.output_index[f"s[{j}]"] for j in range(n)]]
    V = bound.V(s, xc)
    D = bound.dissipation_bound(s, xc)
    assert np.all(V - V[0] <= cumulative_trapezoid(D, t, initial=0) + 1e-5 * V[0] + 1e-6)
    assert np.all(V <= bound.envelope(t, V[0]) * (1 + 1e-3) + 1e-6)


def test_smooth_residual_is_the_formula():
    """At one sample: kappa delta sum_j gbar_j sum_m (M^-1 psi)_jm |q_m|, delta from params."""
    _, _, _, ctrl, clsys, t, refs, resp = _run(1, "smooth")
    law = ctrl.law
    psi = np.array([[0.3, 0.7]])
    u = np.array([[-2.0]])
    gbar = max(abs(law.G_lower[0, 0]), abs(law.G_upper[0, 0]))
    want = KAPPA * 0.2 * gbar * law.Minv[0, 0] * (0.3 * 1.0 + 0.7 * 2.0)
    got = smooth_residual(ctrl, psi.reshape(2, 1), u, params={ctrl.law.prefix + "delta": 0.2})
    assert got == pytest.approx(want, rel=1e-12)


def test_the_bound_refuses_what_it_cannot_guarantee():
    plant, f, G, ctrl, *_ = _run(1, "smooth")
    lo, hi = [-4.0], [4.0]
    with pytest.raises(ValueError, match="residual"):
        uub_bound(ctrl, f, G, lo, hi)                           # smooth without its residual
    exact = _run(1, "exact")[3]
    with pytest.raises(ValueError, match="residual"):
        uub_bound(exact, f, G, lo, hi, residual=0.1)
    with pytest.raises(ValueError, match="sliding"):
        smooth_residual(exact, np.zeros((2, 3)), np.zeros((1, 3)))
    off = anc.neural_no_sliding_baseline(exact)
    with pytest.raises(ValueError, match="sliding term is off"):
        uub_bound(off, f, G, lo, hi)
    with pytest.raises(TypeError, match="residual"):
        uub_bound(ctrl, f, G, lo, hi, residual="1")
