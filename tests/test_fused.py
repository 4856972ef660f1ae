"""The fused closed loop behaves exactly as the interconnected one."""

import numpy as np
import pytest

import adaptive_nn_control as anc

from conftest import three_state_plant


def test_fused_rhs_and_outputs_equal_the_interconnected_loop():
    ex = anc.paper_example(T=2.0)
    fused = anc.fused_closed_loop(ex.plant, ex.ctrl)
    assert fused.state_labels == ex.clsys.state_labels
    assert fused.input_labels == ex.clsys.input_labels
    assert fused.output_labels == ex.clsys.output_labels
    assert set(fused.params) == set(ex.clsys.params)
    rng = np.random.default_rng(12)
    for _ in range(20):
        X = ex.X0 + rng.normal(size=ex.X0.size) * rng.choice([1e-3, 1e-1])
        U = rng.normal(size=4)
        t = float(rng.uniform(0, 60))
        np.testing.assert_allclose(fused.dynamics(t, X, U), ex.clsys.dynamics(t, X, U),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fused.output(t, X, U), ex.clsys.output(t, X, U),
                                   rtol=1e-12, atol=1e-12)


def test_fused_simulation_matches_and_params_override():
    plant, _, G = three_state_plant()
    L = np.full((3, 3), -0.15)
    U = np.full((3, 3), 0.15)
    np.fill_diagonal(L, 0.7)
    np.fill_diagonal(U, 1.3)
    basis = anc.HatBasis(-4, 4, 9)
    f_nets = [[anc.Network(basis, k, rate=1.0) for k in range(3)] for _ in range(3)]
    ctrl, clsys = anc.create_neural_smc_iosystem(plant, f_nets, None, L, U, G0=lambda x: np.eye(3))
    fused = anc.fused_closed_loop(plant, ctrl)
    t = np.linspace(0, 3, 301)
    refs = np.vstack([np.sin(t) * np.ones((3, 1)), np.cos(t) * np.ones((3, 1))])
    X0 = anc.closed_loop_initial_state(clsys, [0.3, 0.0, -0.3])
    for params in ({}, {"nsmc_eps": 0.3, "nsmc_rate_f0_0": 0.0}):
        a, _ = anc.simulate(clsys, t, refs, X0, params=params)
        b, _ = anc.simulate(fused, t, refs, X0, params=params)
        np.testing.assert_allclose(np.asarray(b.outputs), np.asarray(a.outputs), atol=1e-9)


def test_fused_rejects_a_mismatched_plant():
    ex = anc.paper_example(T=1.0)
    other = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2), 2)
    with pytest.raises(ValueError, match="signal labels differ"):
        anc.fused_closed_loop(other, ex.ctrl)
    with pytest.raises(TypeError, match="ctrl: expected a NeuralSMCController"):
        anc.fused_closed_loop(ex.plant, ex.plant)
