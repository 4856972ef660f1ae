import numpy as np
import pytest

import adaptive_nn_control as anc


def test_paper_plant_is_the_sum_of_its_truth_functions(rng):
    plant = anc.paper_plant()
    w = plant.truth
    for _ in range(50):
        x, z = rng.uniform(-8, 8, size=2)
        u = rng.normal(size=2) * 50
        xdot = w["w1x"](x) + w["w1z"](z) + w["w2"](x) * u[0] + w["w3"](x) * u[1]   # (48)
        zdot = w["w4x"](x) + w["w4z"](z) + w["w5"](x) * u[0] + w["w6"](x) * u[1]
        np.testing.assert_allclose(plant.dynamics(0.0, [x, z], u), [xdot, zdot], rtol=1e-12)


def test_plant_signatures_and_params():
    p1 = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2), 2)
    p2 = anc.control_affine_plant(lambda x, params: -params["a"] * x,
                                  lambda x, params: np.eye(2), 2, params={"a": 2.0})
    p3 = anc.control_affine_plant(lambda t, x, params: -x * (1 + t), lambda t, x, params: np.eye(2), 2)
    x, u = np.array([1.0, -1.0]), np.zeros(2)
    np.testing.assert_allclose(p1.dynamics(0, x, u), -x)
    np.testing.assert_allclose(p2.dynamics(0, x, u), -2 * x)
    np.testing.assert_allclose(p2.dynamics(0, x, u, params={"a": 3.0}), -3 * x)
    np.testing.assert_allclose(p3.dynamics(1.0, x, u), -2 * x)
    assert p1.nstates == 2 and p1.noutputs == 2


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(f=lambda x: -x, G=lambda x: np.eye(3), n=2), ValueError, r"G: expected shape \(2, 2\)"),
    (dict(f=lambda x: x[:1], G=lambda x: np.eye(2), n=2), ValueError, r"f: expected shape \(2,\)"),
    (dict(f=3.0, G=lambda x: np.eye(2), n=2), TypeError, "f: expected a callable"),
    (dict(f=lambda x: x / 0.0, G=lambda x: np.eye(2), n=2), ValueError, "non-finite"),
    (dict(f=lambda x: -x, G=lambda x: np.eye(2), n=0), ValueError, "n: expected an integer"),
    (dict(f=lambda x: -x, G=lambda x: np.eye(2), n=2, states=["a"]), ValueError, "states"),
])
def test_plant_construction_errors(kwargs, err, match):
    with np.errstate(all="ignore"), pytest.raises(err, match=match):
        anc.control_affine_plant(**kwargs)


def test_a_diverging_simulation_says_so():
    # a plant whose dynamics blow up to NaN: simulate() must raise, never return NaNs
    plant = anc.control_affine_plant(
        lambda t, x, params: np.array([np.nan if t > 0.05 else -x[0]]),
        lambda x: np.eye(1), 1)
    ctrl, clsys = anc.create_neural_smc_iosystem(plant, G_lower=[[0.5]], G_upper=[[2.0]])
    t = np.linspace(0, 0.2, 21)
    with pytest.raises(anc.SimulationError, match="non-finite|diverged"):
        anc.simulate(clsys, t, np.zeros((2, t.size)), anc.closed_loop_initial_state(clsys, [0.1]))


def test_paper_plant_closed_form_matches_f_plus_G_u():
    plant = anc.paper_plant()
    rng = np.random.default_rng(7)
    for _ in range(50):
        x, u = rng.uniform(-8, 8, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(plant.updfcn(0.0, x, u, {}),
                                   plant.f(0.0, x, {}) + plant.G(0.0, x, {}) @ u,
                                   rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("dyn, exc, match", [
    (lambda x, u: -x + 2.0 * u, ValueError, r"^dynamics: expected f\(x\) \+ G\(x\) u; received"),
    (lambda x, u: np.zeros(3), ValueError, r"^dynamics: expected shape \(2,\) for n = 2"),
    (lambda x, u: np.full(2, np.nan), ValueError, r"^dynamics: returned non-finite values"),
    ("fast", TypeError, r"^dynamics: expected a callable"),
])
def test_bad_closed_form_is_refused(dyn, exc, match):
    with pytest.raises(exc, match=match):
        anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2), 2, dynamics=dyn)
