"""Actuator limits: the output respects u_max, and the anti-windup rule prevents windup."""

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.evaluation.metrics.tracking import iae

from conftest import one_state_plant

T_ON, T_OFF, T_END = 2.0, 10.0, 22.0
U_MAX = 1.0
SOLVER = {"method": "RK45", "rtol": 1e-4, "atol": 1e-6}


def _step_reference(t, height=3.0, tau=0.3):
    """A smooth pulse: up at T_ON, down at T_OFF, with its exact derivative."""
    up = 0.5 * (1 + np.tanh((t - T_ON) / tau))
    down = 0.5 * (1 + np.tanh((t - T_OFF) / tau))
    xd = height * (up - down)
    xdd = height * 0.5 / tau * ((1 - np.tanh((t - T_ON) / tau) ** 2)
                               - (1 - np.tanh((t - T_OFF) / tau) ** 2))
    return xd[None, :], xdd[None, :]


def _run(anti_windup, u_max=U_MAX):
    plant, f, G = one_state_plant()
    basis = anc.GaussianRBF.grid(-5.0, 5.0, 21)
    ctrl = anc.NeuralSMCController(
        plant, [anc.Network(basis, [0], rate=2.0)],
        [[anc.Network(basis, [0], theta0=np.zeros(21), rate=0.0)]],
        G_lower=[[0.6]], G_upper=[[1.4]], G0=lambda x: np.array([[1.0]]),
        eps=0.2, sigma=0.01, gamma_psi=0.2, psi0=0.05, u_max=u_max,
        anti_windup=anti_windup)
    clsys = anc.closed_loop(plant, ctrl)
    t = np.linspace(0.0, T_END, 4401)
    xd, xdd = _step_reference(t)
    X0 = anc.closed_loop_initial_state(clsys, [0.0])
    resp, _ = anc.simulate(clsys, t, np.vstack([xd, xdd]), X0,
                           solver=SOLVER)
    return ctrl, resp, t, xd


@pytest.fixture(scope="module")
def runs():
    return {rule: _run(rule) for rule in ("none", "freeze")}


def test_output_respects_the_limit(runs):
    for ctrl, resp, t, xd in runs.values():
        u = resp.outputs[list(resp.output_labels).index("u[0]")]
        assert np.max(np.abs(u)) <= U_MAX * (1 + 1e-12)
        # the limit is reached: the pulse is out of the actuator's reach
        assert np.max(np.abs(u)) >= U_MAX * (1 - 1e-9)


def test_the_pulse_is_unreachable_so_both_saturate(runs):
    for ctrl, resp, t, xd in runs.values():
        x = resp.states[0]
        window = (t > T_ON + 2) & (t < T_OFF)
        assert np.max(x[window]) < 0.8 * np.max(xd)   # the state cannot follow


def test_windup_without_the_rule_and_not_with_it(runs):
    """Without anti-windup eta integrates the unreachable error, and theta and psi
    adapt to the limit instead of the plant; after the pulse the loop overshoots
    and recovers slowly. With the freeze rule eta and the weights are held while
    saturated, and the loop recovers at once."""
    eta, recovery, drift_th, drift_psi = {}, {}, {}, {}
    for rule, (ctrl, resp, t, xd) in runs.items():
        law = ctrl.law
        xc = resp.states[1:]
        eta[rule] = np.max(np.abs(xc[law.sl_eta][0]))
        after = t >= T_OFF
        e = resp.states[0][after] - xd[0][after]
        recovery[rule] = iae(t[after], e)
        th = xc[law.sl_theta]
        drift_th[rule] = np.max(np.abs(th - th[:, :1]))
        drift_psi[rule] = np.max(xc[law.sl_psi])
        hold = resp.outputs[list(resp.output_labels).index("aw_hold")]
        if rule == "freeze":
            # the hold engages in the window, and only while saturated
            assert np.max(hold[(t > T_ON + 2) & (t < T_OFF)]) == pytest.approx(1.0)
            assert np.max(hold[t > T_OFF + 3]) == 0.0
        else:
            assert np.max(hold) == 0.0
    assert eta["none"] > 5 * eta["freeze"]
    assert recovery["none"] > 3 * recovery["freeze"]
    assert drift_th["none"] > 3 * drift_th["freeze"]
    assert drift_psi["none"] > drift_psi["freeze"]


def test_without_saturation_the_limit_changes_nothing():
    """A limit never reached leaves the loop exactly the paper's (no u_max at all)."""
    _, loose, t, _ = _run("freeze", u_max=1e6)
    _, plain, _, _ = _run("freeze", u_max=None)
    np.testing.assert_array_equal(loose.states, plain.states)


@pytest.mark.parametrize("bad, match", [
    (0.0, r"u_max: expected finite limits > 0"),
    (-1.0, r"u_max: expected finite limits > 0"),
    (np.inf, r"u_max: expected finite limits > 0"),
    ([1.0, 2.0], r"u_max: expected a scalar or shape \(1,\)"),
    ("big", r"u_max: expected None, a number"),
])
def test_bad_limits_are_refused(bad, match):
    plant, _, _ = one_state_plant()
    with pytest.raises((ValueError, TypeError), match=match):
        anc.NeuralSMCController(plant, G_lower=[[0.5]], G_upper=[[2.0]], u_max=bad)


def test_bad_rule_is_refused():
    plant, _, _ = one_state_plant()
    with pytest.raises(ValueError, match=r"anti_windup: expected one of"):
        anc.NeuralSMCController(plant, G_lower=[[0.5]], G_upper=[[2.0]], u_max=1.0,
                                anti_windup="clamp")


def test_fused_loop_saturates_and_holds_like_the_interconnected_one(rng):
    plant, f, G = one_state_plant()
    basis = anc.GaussianRBF.grid(-5.0, 5.0, 9)
    ctrl = anc.NeuralSMCController(
        plant, [anc.Network(basis, [0], rate=2.0)],
        [[anc.Network(basis, [0], theta0=np.full(9, 0.1), rate=0.1)]],
        G_lower=[[0.6]], G_upper=[[1.4]], eps=0.2, u_max=0.5)
    clsys = anc.closed_loop(plant, ctrl)
    fused = anc.fused_closed_loop(plant, ctrl)
    clsys._update_params({})
    fused._update_params({})
    X0 = anc.closed_loop_initial_state(clsys, [0.0])
    held = 0
    for _ in range(20):
        x = X0 + rng.normal(0, 0.3, X0.size)
        x[-2:] = np.abs(x[-2:])                      # psi >= 0
        u = rng.uniform(-3, 3, 2)
        np.testing.assert_allclose(fused._rhs(0.0, x, u), clsys._rhs(0.0, x, u),
                                   rtol=1e-12, atol=1e-12)
        y_f, y_c = fused._out(0.0, x, u), clsys._out(0.0, x, u)
        np.testing.assert_allclose(y_f, y_c, rtol=1e-12, atol=1e-12)
        labels = list(fused.output_labels)
        assert abs(y_f[labels.index("u[0]")]) <= 0.5
        held += y_f[labels.index("aw_hold")] > 0
    assert held > 0                                  # some samples saturate
