"""The issue-3 plants through the same builder: bounded as the Lyapunov bound (29)-(30) says."""

import numpy as np
from scipy.integrate import cumulative_trapezoid

import adaptive_nn_control as anc

from conftest import rigid_body_controller, short_period_networks

def test_rigid_body_tracks_within_the_lyapunov_bound():
    plant = anc.rigid_body_plant()
    L, U = anc.rigid_body_bounds(margin=0.3)
    ctrl, clsys = rigid_body_controller(plant, L, U)
    lo, hi = anc.RIGID_BODY_DOMAIN
    t = np.linspace(0, 12, 1201)
    w = np.array([0.5, 0.7, 0.9])
    xd = 0.4 * np.sin(w[:, None] * t)
    xd_dot = 0.4 * w[:, None] * np.cos(w[:, None] * t)
    U_ = np.vstack([xd, xd_dot])
    X0 = anc.closed_loop_initial_state(clsys, [0.2, -0.1, 0.1])
    # tight tolerances: in the chattering regime RK45 at rtol 1e-3 / atol 1e-6
    # misintegrates the small states (psi ~ 1e-3 drifted below psi0, which the
    # exact solution cannot do); at these settings the sampled derivatives
    # integrate to the simulated states
    resp, _ = anc.simulate(clsys, t, U_, X0, solver={"method": "RK45", "rtol": 1e-5,
                                                      "atol": 1e-9})
    x = np.asarray(resp.outputs[:3])
    assert np.all((x >= lo[:, None]) & (x <= hi[:, None]))
    bound = anc.uub_bound(ctrl, lambda om: plant.f(0, om, {}), lambda om: plant.G(0, om, {}),
                          lo, hi, num=21)
    s = np.asarray(resp.outputs[[clsys.output_index[f"s[{j}]"] for j in range(3)]])
    xc = np.asarray(resp.states)[3:]
    V = bound.V(s, xc)
    D = bound.dissipation_bound(s, xc)
    assert np.all(V - V[0] <= cumulative_trapezoid(D, t, initial=0) + 1e-5 * V[0] + 1e-6)
    assert np.all(V <= bound.envelope(t, V[0]) * (1 + 1e-3) + 1e-6)
    e = np.linalg.norm(x - xd, axis=0)
    assert np.sqrt(np.mean(e[t > 8] ** 2)) < np.sqrt(np.mean(e[t < 2] ** 2))


def test_short_period_runs_through_the_builder_and_the_runner():
    plant = anc.short_period_plant()
    L, U = anc.short_period_bounds()
    f_nets, G_nets = short_period_networks(L, U)

    def neural(sc):
        ctrl, _ = anc.create_neural_smc_iosystem(sc.plant, f_nets, G_nets, L, U, eps=0.05,
                                                 gamma_psi=[[0.5, 1e-3, 1e-3]] * 2,
                                                 name="neural")
        return ctrl

    t = np.linspace(0, 6, 601)
    xd = np.array([0.1 + 0.15 * np.sin(0.8 * t), 0.12 * np.cos(0.8 * t)])
    xd_dot = np.array([0.12 * np.cos(0.8 * t), -0.096 * np.sin(0.8 * t)])
    sc = anc.Scenario("truth-known", plant, plant)
    specs = [anc.ControllerSpec("neural", neural),
             anc.ControllerSpec("lqr", lambda sc: anc.lqr_baseline(
                 sc.model, x_op=[0.1, 0.0], Q=[400, 100], Qi=[400, 100], R=[1.0, 1.0]),
                 {"method": "RK45", "rtol": 1e-6, "atol": 1e-8})]
    table = anc.run_comparison([sc], specs, t, np.vstack([xd, xd_dot]), [0.05, 0.0])
    assert all(r["success"] for r in table), [r["message"] for r in table]
    neural_rec = table[0]
    assert neural_rec["rms_error_last_third"] < 0.5 * np.sqrt(np.mean((xd[:, 0] - [0.05, 0.0]) ** 2))


def test_rigid_body_runs_through_the_comparison_runner():
    plant = anc.rigid_body_plant()
    L, U = anc.rigid_body_bounds(margin=0.3)
    t = np.linspace(0, 3, 301)
    w = np.array([0.5, 0.7, 0.9])
    refs = np.vstack([0.4 * np.sin(w[:, None] * t), 0.4 * w[:, None] * np.cos(w[:, None] * t)])
    specs = [anc.ControllerSpec("neural", lambda sc: rigid_body_controller(sc.plant, L, U)[0]),
             anc.ControllerSpec("lqr", lambda sc: anc.lqr_baseline(
                 sc.model, Q=[100] * 3, Qi=[100] * 3, R=[1e-4] * 3),
                 {"method": "RK45", "rtol": 1e-6, "atol": 1e-9})]
    table = anc.run_comparison([anc.Scenario("truth-known", plant, plant)], specs, t, refs,
                               [0.2, -0.1, 0.1])
    assert [r["success"] for r in table] == [True, True], [r["message"] for r in table]
    for r in table:       # both pull the initial error in
        e = np.linalg.norm(r["_error"], axis=0)
        assert e[-1] < e[0]
