"""The controller block: the mathematics of the closed loop, and the python-control contract."""

import control as ct
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.ndimage import maximum_filter1d
from hypothesis import given, settings, strategies as st

import adaptive_nn_control as anc
from adaptive_nn_control.law.analysis import lyapunov_function, uub_bound
from adaptive_nn_control.law.truth_fit import best_weights

from conftest import one_state_plant, three_state_plant

TIGHT = {"method": "RK45", "rtol": 1e-9, "atol": 1e-11}


def sine_refs(n, T, dt=0.01):
    t = np.linspace(0, T, int(round(T / dt)) + 1)
    amp = 1.0 + 0.5 * np.arange(n)
    w = 0.4 + 0.15 * np.arange(n)
    ph = 0.3 * np.arange(n)
    xd = amp[:, None] * np.sin(w[:, None] * t + ph[:, None])
    xdd = (amp * w)[:, None] * np.cos(w[:, None] * t + ph[:, None])
    return t, np.vstack([xd, xdd])


def plant_and_truth(n):
    if n == 1:
        return one_state_plant()
    if n == 3:
        return three_state_plant()
    plant = anc.paper_plant()
    return plant, (lambda x: anc.plants.PAPER_A @ x), (lambda x: plant.G(0, x, {}))


def loose_bounds(G, n, rng_pts=None):
    """Elementwise bounds of G over [-4, 4]^n with a 10% margin."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-4, 4, size=(4000, n))
    Gs = np.array([G(x) for x in X])
    lo, hi = Gs.min(axis=0), Gs.max(axis=0)
    span = np.maximum(np.abs(lo), np.abs(hi))
    return lo - 0.1 * span, hi + 0.1 * span


def hat_networks(n, basis, rate_f, rate_g, theta0_g):
    f_nets = [[anc.Network(basis, j, rate=rate_f) for j in range(n)] for _ in range(n)]
    G_nets = [[anc.Network(basis, k, theta0=theta0_g[j, k], rate=rate_g) for k in range(n)]
              for j in range(n)]
    return f_nets, G_nets


# ---------------------------------------------------------------------------
# exact knowledge: s' = -s
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3])
def test_exact_knowledge_gives_s_dot_equals_minus_s(n):
    plant, f, G = plant_and_truth(n)
    if n == 2:
        L, U = anc.paper_bounds()
    else:
        L, U = loose_bounds(G, n)
    basis = anc.HatBasis(-4, 4, 9)
    # networks present but at zero, adaptation and psi off, truth as nominal model
    f_nets, G_nets = hat_networks(n, basis, 0.0, 0.0, np.zeros((n, n)))
    ctrl, clsys = anc.create_neural_smc_iosystem(
        plant, f_nets, G_nets, L, U, f0=f, G0=G, gamma_psi=0.0, psi0=0.0, projection=False)
    # fine sampling: python-control interpolates the reference linearly, so
    # xd_dot is the exact derivative of xd only up to O(dt^2)
    t, refs = sine_refs(n, 6.0, dt=0.001)
    x0 = 0.5 - 0.3 * np.arange(n)
    X0 = anc.closed_loop_initial_state(clsys, x0)
    resp, _ = anc.simulate(clsys, t, refs, X0, solver=TIGHT)
    s = resp.outputs[[clsys.output_index[f"s[{j}]"] for j in range(n)]]
    s0 = x0 - refs[:n, 0]
    np.testing.assert_allclose(s, s0[:, None] * np.exp(-t), atol=1e-6)


# ---------------------------------------------------------------------------
# networks fitted offline: |s| within the bound their reconstruction error implies
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3])
def test_fitted_networks_keep_s_within_reconstruction_bound(n):
    plant, f, G = plant_and_truth(n)
    L, U = anc.paper_bounds() if n == 2 else loose_bounds(G, n)
    basis = anc.GaussianRBF.grid(-4.5, 4.5, 10)
    f_nets, G_nets = hat_networks(n, basis, 0.0, 0.0, np.zeros((n, n)))
    ctrl0 = anc.NeuralSMCController(plant, f_nets, G_nets, L, U)
    theta_star, psi_star = best_weights(ctrl0, f, G, -np.full(n, 4.5), np.full(n, 4.5))
    # rebuild with theta0 = theta*, adaptation off, sliding off
    f_fit, G_fit = ctrl0.networks_with_weights(theta_star)
    ctrl, clsys = anc.create_neural_smc_iosystem(plant, f_fit, G_fit, L, U, sliding="off",
                                                 gamma_psi=0.0)
    t, refs = sine_refs(n, 8.0)
    x0 = 0.5 - 0.3 * np.arange(n)
    resp, _ = anc.simulate(clsys, t, refs, anc.closed_loop_initial_state(clsys, x0),
                           solver={"method": "RK45", "rtol": 1e-8, "atol": 1e-10})
    s = resp.outputs[[clsys.output_index[f"s[{j}]"] for j in range(n)]]
    u = resp.outputs[[clsys.output_index[f"u_ce[{k}]"] for k in range(n)]]
    assert np.all(np.abs(resp.outputs[:n]) <= 4.5)        # stayed in the fitted domain
    # |delta_j| <= psi*_j0 + sum_k psi*_jk |u_k|, and s' = -s + delta
    dmax = psi_star[:, :1] + psi_star[:, 1:] @ np.abs(u)
    running = np.maximum.accumulate(dmax, axis=1)
    s0 = np.abs(x0 - refs[:n, 0])
    bound = s0[:, None] * np.exp(-t) + running * (1 - np.exp(-t))
    assert np.all(np.abs(s) <= bound * (1 + 1e-6) + 1e-7)
    # and the bound is not vacuous: the fit beats no network at all
    _, psi_none = best_weights(anc.NeuralSMCController(plant, None, G_fit, L, U), f, G,
                               -np.full(n, 4.5), np.full(n, 4.5))
    assert np.all(psi_star[:, 0] < psi_none[:, 0])


# ---------------------------------------------------------------------------
# learning: V(t) respects V' <= -c V + lambda (29)-(30) for n = 1 and n = 3
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("n, modification", [(1, "sigma"), (3, "sigma"), (1, "e"), (3, "e"),
                                             (1, "none")])
def test_learning_respects_the_lyapunov_bound(n, modification):
    """(29) for every learning modification; sigma-modification's envelope (30) too.

    V (16) along the run never exceeds V(0) plus the integral of the bound (29)
    on V'; with the leakage scaled by |s_j| ('e') or absent ('none') the bound
    keeps its terms, with l_j = |s_j| or 0, and (30) has no constant c. For
    sigma-modification one network leaks with its own sigma.
    """
    plant, f, G = plant_and_truth(n)
    L, U = loose_bounds(G, n)
    lo, hi = -np.full(n, 4.0), np.full(n, 4.0)
    basis = anc.HatBasis(-4.0, 4.0, 17)       # a partition of unity: G_hat projected
    mid = 0.5 * (L + U)
    f_nets, G_nets = hat_networks(n, basis, 2.0, 0.05, mid)
    f_nets[0][0] = f_nets[0][0].with_(sigma=0.2)                   # its own leakage
    ctrl, clsys = anc.create_neural_smc_iosystem(
        plant, f_nets, G_nets, L, U, eps=0.1, sigma=0.05 if modification != "e" else 1.0,
        gamma_psi=0.5, psi0=0.01, modification=modification)
    bound = (uub_bound if modification == "sigma" else lyapunov_function)(ctrl, f, G, lo, hi)
    t, refs = sine_refs(n, 30.0)
    X0 = anc.closed_loop_initial_state(clsys, 0.5 - 0.3 * np.arange(n))
    resp, _ = anc.simulate(clsys, t, refs, X0, max_evaluations=400_000)
    x = resp.outputs[:n]
    assert np.all((x >= lo[:, None]) & (x <= hi[:, None]))   # the theorem's domain
    s = resp.outputs[[clsys.output_index[f"s[{j}]"] for j in range(n)]]
    xc = np.asarray(resp.states)[n:]
    V = bound.V(s, xc)
    # the sharper form (29), before completing squares: V(t) - V(0) <= int D
    D = bound.dissipation_bound(s, xc)
    assert np.all(V - V[0] <= cumulative_trapezoid(D, t, initial=0) + 1e-5 * V[0] + 1e-6)
    # the learning shows: the tracking error shrinks
    e = np.linalg.norm(x - refs[:n], axis=0)
    assert np.sqrt(np.mean(e[t > 20] ** 2)) < np.sqrt(np.mean(e[t < 5] ** 2))
    if modification == "sigma":
        env = bound.envelope(t, V[0])
        assert np.all(V <= env * (1 + 1e-3) + 1e-6)                # (30)
        assert np.all(np.abs(s) <= np.sqrt(2 * env) + 1e-9)
    if modification != "none":
        u_ce = resp.outputs[[clsys.output_index[f"u_ce[{k}]"] for k in range(n)]]
        assert_leakage_bounds(ctrl, x, s, u_ce, xc)


def assert_leakage_bounds(ctrl, x, s, u_ce, xc):
    """Each weight's and bound's leakage inequality, along a run (see law/analysis.py).

    d/dt (theta_v - theta0_v)^2 <= 2 Gamma l |theta_v - theta0_v| (|xi_v s_j q_m| / l
    - sigma_v |theta_v - theta0_v|), l = 1 ('sigma') or |s_j| ('e'): so |theta_v -
    theta0_v| never exceeds its start or the running sup of |xi_v s_j q_m| / sigma_v
    ('sigma'), of |xi_v q_m| / sigma_v ('e'); psi_jm - psi0_jm likewise with xi = 1.
    """
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    x, s, u_ce, xc = (np.asarray(v, dtype=float) for v in (x, s, u_ce, xc))
    q = np.vstack([np.ones(s.shape[1]), u_ce])                      # (n + 1, T)
    xi = np.array([law.features(x[:, i]) for i in range(x.shape[1])]).T
    e_mod = law.modification == "e"
    theta, psi = xc[law.sl_theta], xc[law.sl_psi]

    def check(dev, drive, sigma):
        """dev, drive: (k, T); the running bound, with the dense output's tolerance.

        The drive is sampled: between samples it can exceed both neighbours (a
        weight whose hat function the state enters moves before a sample sees
        its feature), so each sample's drive is the largest within two samples
        of it."""
        near = maximum_filter1d(np.abs(drive), size=5, axis=1, mode="nearest")
        sup = np.maximum.accumulate(near, axis=1) / sigma
        bound = np.maximum(np.abs(dev[:, :1]), sup)
        excess = np.abs(dev) - (1.02 * bound + 1e-5)      # RK23 at rtol 1e-3, atol 1e-6
        assert np.all(excess <= 0), (float(excess.max()), np.unravel_index(excess.argmax(),
                                                                           excess.shape))
        return np.abs(dev).max()

    moved = 0.0
    for d in law.networks:
        j, m, sl = d["row"], d["channel"], d["theta"]
        feats = xi[law.groups[d["group"]]["xi"]]
        drive = feats * q[m] * (1.0 if e_mod else s[j])
        sigma = P["sigmas"][law.network_index[d["name"]]]
        moved = max(moved, check(theta[sl] - law.theta0[sl, None], drive, sigma))
    psi0 = P["psi0"].ravel()
    drive_psi = np.repeat(q[None], law.n, axis=0).reshape(-1, s.shape[1]) * (
        1.0 if e_mod else np.repeat(s, law.n + 1, axis=0))
    check(np.maximum(psi - psi0[:, None], 0.0), drive_psi, P["sigma"])
    assert moved > 0.0                                               # the run learned


# ---------------------------------------------------------------------------
# bounded estimates keep G_hat nonsingular
# ---------------------------------------------------------------------------
@settings(derandomize=True, max_examples=100, deadline=None)
@given(seed=st.integers(0, 2 ** 31 - 1), scale=st.sampled_from([1e-3, 1.0, 1e3, 1e8]))
def test_G_hat_nonsingular_for_any_weights(seed, scale):
    rng = np.random.default_rng(seed)
    ex_ctrl = anc.paper_controller()
    law = ex_ctrl.law
    xc = ex_ctrl.initial_state()
    xc[law.sl_theta] = rng.normal(size=law.n_theta) * scale        # wild weights
    x = rng.uniform(-20, 20, size=2)
    _, G_hat = ex_ctrl.estimates(x, xc)
    p = list(ex_ctrl.pairing)
    Ainv = np.linalg.inv(G_hat[:, p])
    assert np.all(np.isfinite(Ainv))
    assert np.all(np.abs(Ainv) <= np.linalg.inv(ex_ctrl.M) * (1 + 1e-9))
    # and the block's output is finite
    u = ex_ctrl.output(0.0, xc, np.r_[x, rng.normal(size=4)])
    assert np.all(np.isfinite(u))


def test_projection_keeps_partition_of_unity_weights_in_bounds():
    plant, f, G = three_state_plant()
    L, U = loose_bounds(G, 3)
    basis = anc.NormalizedGaussianRBF.grid(-4, 4, 9)
    f_nets, G_nets = hat_networks(3, basis, 1.0, 5.0, 0.5 * (L + U))   # fast g learning
    ctrl, clsys = anc.create_neural_smc_iosystem(plant, f_nets, G_nets, L, U)
    law = ctrl.law
    t, refs = sine_refs(3, 10.0)
    # the exact solution stays in the box; rtol 1e-4 resolves the fast early transient
    # (solve_ivp's RMS error norm over ~180 states dilutes one weight's overshoot)
    resp, _ = anc.simulate(clsys, t, refs, anc.closed_loop_initial_state(clsys, [0.3, 0, -0.3]),
                           solver={"method": "RK45", "rtol": 1e-4, "atol": 1e-8})
    th = np.asarray(resp.states)[3:][law.sl_theta]
    fin = np.isfinite(law.proj_hi)
    assert fin.sum() == 9 * 9                     # every g weight is projected
    tol = 1e-4 * (law.proj_hi - law.proj_lo)[fin].max()
    assert np.abs(th[fin] - th[fin][:, :1]).max() > 10 * tol      # and they did move
    assert np.all(th[fin] <= law.proj_hi[fin, None] + tol)
    assert np.all(th[fin] >= law.proj_lo[fin, None] - tol)


# ---------------------------------------------------------------------------
# python-control contract
# ---------------------------------------------------------------------------
def test_signal_names_and_implicit_wiring():
    ex = anc.paper_example(T=1.0)
    ctrl, plant = ex.ctrl, ex.plant
    assert ctrl.input_labels[:2] == plant.output_labels
    assert ctrl.output_labels[:2] == plant.input_labels
    assert ctrl.input_labels[2:] == ["xd[0]", "xd[1]", "xd_dot[0]", "xd_dot[1]"]
    assert "theta_w3[0]" in ctrl.state_labels and "psi[1,2]" in ctrl.state_labels
    assert ctrl.state_labels[:2] == ["eta[0]", "eta[1]"]
    assert ex.clsys.input_labels == ["xd[0]", "xd[1]", "xd_dot[0]", "xd_dot[1]"]


def test_callbacks_are_pure():
    ex = anc.paper_example(T=1.0)
    ctrl = ex.ctrl
    rng = np.random.default_rng(3)
    xc = ctrl.initial_state() + rng.normal(size=ctrl.nstates) * 1e-3
    u = rng.normal(size=6)
    xc_copy, u_copy = xc.copy(), u.copy()
    y1 = ctrl.output(0.0, xc, u)
    d1 = ctrl.dynamics(0.0, xc, u)
    ctrl.output(0.0, np.zeros_like(xc), np.zeros_like(u))   # python-control's zero-input call
    y2 = ctrl.output(0.0, xc, u)
    d2 = ctrl.dynamics(0.0, xc, u)
    np.testing.assert_array_equal(y1, y2)
    np.testing.assert_array_equal(d1, d2)
    np.testing.assert_array_equal(xc, xc_copy)
    np.testing.assert_array_equal(u, u_copy)


def test_user_script_matches_paper_example():
    """A user's own wiring, by signal name, agrees with paper_example().clsys."""
    T = 4.0
    ex = anc.paper_example(T=T)
    plant = anc.paper_plant()
    ctrl = anc.paper_controller(plant)
    loop = ct.interconnect(
        [plant, ctrl], inplist=["xd[0]", "xd[1]", "xd_dot[0]", "xd_dot[1]"],
        outlist=["x", "z", "u[0]", "u[1]", "s[0]", "s[1]", "u_ce[0]", "u_ce[1]",
                 "u_s[0]", "u_s[1]", "domain_excess", "G_clipped"])
    t = np.linspace(0, T, 401)
    xd, xd_dot = anc.paper_reference(t)
    X0 = np.concatenate([[0.5, -0.5], ctrl.initial_state()])
    kw = dict(solve_ivp_method="RK23", solve_ivp_kwargs={"rtol": 1e-3, "atol": 1e-6})
    mine = ct.input_output_response(loop, t, np.vstack([xd, xd_dot]), X0, **kw)
    ref = ct.input_output_response(ex.clsys, ex.timepts, ex.inputs, ex.X0,
                                   t_eval=t, **ex.input_output_kwargs)
    assert mine.success and ref.success
    np.testing.assert_allclose(mine.outputs[:2], ref.outputs[:2], atol=2e-3)
    np.testing.assert_allclose(X0, ex.X0)


def test_params_override_without_rebuilding():
    ex = anc.paper_example(T=2.0)
    base, _ = ex.simulate()
    slow, _ = ex.simulate(params={"nsmc_rate_w1x": 0.0, "nsmc_rate_w1z": 0.0,
                                  "nsmc_rate_w4x": 0.0, "nsmc_rate_w4z": 0.0})
    law = ex.ctrl.law
    n = 2
    w1x = law.networks[law.network_index["w1x"]]["theta"]
    th_base = base.states[n:][law.sl_theta][w1x]
    th_slow = slow.states[n:][law.sl_theta][w1x]
    assert np.abs(th_base[:, -1] - th_base[:, 0]).max() > 0
    np.testing.assert_array_equal(th_slow[:, -1], th_slow[:, 0])   # rate 0 -> frozen


def test_params_do_not_collide_with_the_plants():
    ex = anc.paper_example(T=1.0)
    assert not set(ex.ctrl.params) & set(ex.plant.params)
    # a plant with tunables named like the controller's, unprefixed, keeps its own values
    seen = {}

    def f(x, params):
        seen["eps"] = params["eps"]
        seen["c"] = params["c"]
        return -params["c"] * x

    plant = anc.control_affine_plant(f, lambda x: np.eye(1), 1, params={"eps": 7.0, "c": 3.0})
    ctrl, clsys = anc.create_neural_smc_iosystem(plant, G_lower=[[0.5]], G_upper=[[2.0]],
                                                 eps=0.2, c=0.5)
    assert not set(ctrl.params) & set(plant.params)
    assert set(clsys.params) >= set(ctrl.params) | set(plant.params)
    t = np.linspace(0, 0.1, 11)
    ct.input_output_response(clsys, t, np.zeros((2, t.size)),
                             anc.closed_loop_initial_state(clsys, [0.1]))
    assert seen == {"eps": 7.0, "c": 3.0}
    # a plant param that *would* collide is refused at construction
    bad = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), 1,
                                   params={"nsmc_eps": 1.0})
    with pytest.raises(ValueError, match="collide"):
        anc.NeuralSMCController(bad, G_lower=[[0.5]], G_upper=[[2.0]])


def test_bad_params_override_is_named():
    ex = anc.paper_example(T=0.5)
    with pytest.raises(ValueError, match="unknown controller parameter.*nsmc_epz"):
        ex.simulate(params={"nsmc_epz": 0.1})
    with pytest.raises(ValueError, match="nsmc_eps.*> 0"):
        ex.simulate(params={"nsmc_eps": 0.0})
    with pytest.raises(ValueError, match="nsmc_gamma_psi.*shape"):
        ex.simulate(params={"nsmc_gamma_psi": np.ones(5)})


def test_two_neural_controllers_in_one_script_do_not_share_params():
    a = anc.paper_controller(name="fast", eps=0.3)
    b = anc.paper_controller(name="slow", eps=0.9)
    assert a.params["fast_eps"] == 0.3 and b.params["slow_eps"] == 0.9
    assert not set(a.params) & set(b.params)


def test_constructor_tunables_become_the_params_defaults():
    plant = anc.paper_plant()
    L, U = anc.paper_bounds()
    vals = dict(c=1.5, k=2.5, eps=0.35, sigma=0.02, gamma_psi=0.3, psi0=0.04, delta=0.07)
    basis = anc.MultiResolutionRBF()
    ctrl = anc.NeuralSMCController(plant, [anc.Network(basis, 0, rate=3.0, name="a"), None],
                                   None, L, U, name="t", **vals)
    for key, v in vals.items():
        np.testing.assert_allclose(ctrl.params[f"t_{key}"], v)
    assert ctrl.params["t_rate_a"] == 3.0
