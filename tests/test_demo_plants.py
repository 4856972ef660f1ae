"""Properties of the demo plants and their bounds on G."""

import control as ct
import numpy as np
import pytest

from adaptive_nn_control.plants.demo import (
    RIGID_BODY_DOMAIN,
    SHORT_PERIOD_DOMAIN,
    WIE_INERTIA,
    rigid_body_bounds,
    rigid_body_plant,
    short_period_bounds,
    short_period_plant,
)
from adaptive_nn_control.law.gains import find_pairing


@pytest.fixture
def rng():
    return np.random.default_rng(20260611)


def sample(domain, rng, size):
    lo, hi = domain
    return rng.uniform(lo, hi, size=(size, lo.size))


CASES = {
    "short_period": (short_period_plant, short_period_bounds, SHORT_PERIOD_DOMAIN,
                     ["alpha", "q"], ["u[0]", "u[1]"]),
    "rigid_body": (rigid_body_plant, rigid_body_bounds, RIGID_BODY_DOMAIN,
                   ["p", "q", "r"], ["u[0]", "u[1]", "u[2]"]),
}


# -- common properties -------------------------------------------------------------

@pytest.mark.parametrize("case", CASES)
def test_shapes_and_signal_names(case):
    make, bounds, domain, states, inputs = CASES[case]
    plant = make()
    n = len(states)
    assert plant.state_labels == states and plant.input_labels == inputs
    assert plant.output_labels == states
    assert plant.nstates == plant.ninputs == plant.noutputs == n
    x = 0.5 * (domain[0] + domain[1])
    assert plant.f(0.0, x, {}).shape == (n,)
    assert plant.G(0.0, x, {}).shape == (n, n)
    L, U = bounds()
    assert L.shape == U.shape == (n, n)
    assert np.all(L <= U)


@pytest.mark.parametrize("case", CASES)
def test_dynamics_is_f_plus_G_u_and_finite_on_domain(case, rng):
    make, _, domain, _, _ = CASES[case]
    plant = make()
    n = domain[0].size
    for x in sample(domain, rng, 200):
        fx, Gx = plant.f(0.0, x, {}), plant.G(0.0, x, {})
        assert np.all(np.isfinite(fx)) and np.all(np.isfinite(Gx))
        u = rng.normal(size=n)
        np.testing.assert_allclose(plant.dynamics(0.0, x, u), fx + Gx @ u, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_G_stays_within_bounds_on_domain(case, margin, rng):
    make, bounds, domain, _, _ = CASES[case]
    plant = make()
    L, U = bounds(margin=margin)
    tol = 1e-12 * np.max(np.abs(U))
    for x in sample(domain, rng, 500):
        Gx = plant.G(0.0, x, {})
        assert np.all(Gx >= L - tol) and np.all(Gx <= U + tol), (x, Gx, L, U)


@pytest.mark.parametrize("case", CASES)
def test_bounds_pass_the_m_matrix_condition_and_nest_with_margin(case):
    _, bounds, _, _, _ = CASES[case]
    rhos = []
    for margin in (0.0, 0.1, 0.2, 0.3):
        L, U = bounds(margin=margin)
        pairing, _M, rho = find_pairing(L, U)
        assert sorted(pairing) == list(range(L.shape[0])) and rho < 1
        rhos.append(rho)
    assert np.all(np.diff(rhos) > 0)           # wider bounds, smaller margin of safety
    L0, U0 = bounds(margin=0.1)
    L1, U1 = bounds(margin=0.3)
    assert np.all(L1 <= L0) and np.all(U0 <= U1)


@pytest.mark.parametrize("case", CASES)
def test_bounds_entries_keep_their_sign(case):
    # widening is relative to each entry's magnitude, so no interval crosses 0
    _, bounds, _, _, _ = CASES[case]
    L, U = bounds(margin=0.5)
    assert np.all((L > 0) | (U < 0) | ((L == 0) & (U == 0)))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("margin", [-0.1, 1.0, np.nan, "big"])
def test_bad_margin_raises_naming_it(case, margin):
    _, bounds, _, _, _ = CASES[case]
    # a string is not a number: TypeError (the package's one rule); bad numbers: ValueError
    with pytest.raises(TypeError if isinstance(margin, str) else ValueError, match="margin"):
        bounds(margin=margin)


# -- short-period plant --------------------------------------------------------------

def test_short_period_matches_its_truth_functions(rng):
    plant = short_period_plant()
    w = plant.truth
    for alpha, q in sample(SHORT_PERIOD_DOMAIN, rng, 100):
        x = np.array([alpha, q])
        np.testing.assert_allclose(plant.f(0.0, x, {}),
                                   [q + w["Z"](alpha), w["M"](alpha) + w["Mq"](q)], rtol=1e-12)
        np.testing.assert_allclose(plant.G(0.0, x, {}),
                                   [[w["g00"](alpha), w["g01"](alpha)],
                                    [w["g10"](alpha), w["g11"](alpha)]], rtol=1e-12)
    # truth functions are vectorized
    for name in ("Z", "M", "g00", "g01", "g10", "g11"):
        assert np.shape(w[name](np.linspace(-0.1, 0.3, 7))) == (7,)


def _jacobian(fun, x, h=1e-6):
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((fun(x + e) - fun(x - e)) / (2 * h))
    return np.column_stack(cols)


def test_short_period_f_is_far_from_its_linearization_at_high_alpha():
    plant = short_period_plant()

    def f(x):
        return plant.f(0.0, x, {})

    x0 = np.zeros(2)
    A = _jacobian(f, x0)
    alpha_hi = SHORT_PERIOD_DOMAIN[1][0]
    x = np.array([alpha_hi, 0.0])
    f_true, f_lin = f(x), f(x0) + A @ x
    # the linear model at trim mispredicts f by more than half its size
    assert np.linalg.norm(f_true - f_lin) > 0.5 * np.linalg.norm(f_true)
    # and near trim the linearization is good (the error is from the nonlinearity)
    xs = 1e-3 * x
    assert np.linalg.norm(f(xs) - f(x0) - A @ xs) < 1e-2 * np.linalg.norm(f(xs))


def test_short_period_pitch_up_and_lift_loss_past_stall():
    plant = short_period_plant()
    M, Z = plant.truth["M"], plant.truth["Z"]
    h = 1e-6
    slope = lambda fun, a: (fun(a + h) - fun(a - h)) / (2 * h)
    alpha_hi = SHORT_PERIOD_DOMAIN[1][0]
    assert slope(M, 0.0) < 0 < slope(M, alpha_hi)      # statically stable at trim, not past stall
    assert slope(Z, 0.0) < 0 < slope(Z, alpha_hi)      # lift-curve slope reverses
    # without the pitch-up break the moment stays stabilizing over the domain
    a = np.linspace(0.0, alpha_hi, 201)
    M0 = short_period_plant(pitch_up=0.0).truth["M"]
    assert np.all(np.diff(M0(a)) < 0)


def test_short_period_effectiveness_drops_past_stall():
    plant = short_period_plant()
    w = plant.truth
    lo, hi = SHORT_PERIOD_DOMAIN[0][0], SHORT_PERIOD_DOMAIN[1][0]
    for name in ("g00", "g01", "g10", "g11"):
        assert abs(w[name](hi)) < abs(w[name](0.0))
    # without the losses the canard is constant and the elevator changes only through alpha^2
    w0 = short_period_plant(elevator_loss=0.0, canard_loss=0.0).truth
    assert abs(w0["g11"](hi) - w0["g11"](lo)) < 1e-9
    assert abs(w["g10"](hi)) < abs(w0["g10"](hi))


def test_short_period_bounds_follow_keywords_and_domain():
    L, U = short_period_bounds(canard_M=4.0)
    L0, U0 = short_period_bounds()
    assert U[1, 1] > U0[1, 1]
    narrow = (np.array([-0.1, -1.0]), np.array([0.1, 1.0]))
    Ln, Un = short_period_bounds(domain=narrow)
    assert np.all(Ln >= L0) and np.all(Un <= U0)
    plant = short_period_plant(canard_M=4.0)
    assert L[1, 1] <= plant.truth["g11"](0.3) <= U[1, 1]


def test_short_period_open_loop_simulation_runs():
    plant = short_period_plant()
    t = np.linspace(0.0, 2.0, 41)
    resp = ct.input_output_response(plant, t, np.zeros((2, t.size)), [0.1, 0.0])
    assert np.all(np.isfinite(resp.states))


@pytest.mark.parametrize("kwargs, match", [
    ({"stall_width": 0.0}, "stall_width"),
    ({"stall_width": -0.1}, "stall_width"),
    ({"elevator_loss": 1.0}, "elevator_loss"),
    ({"canard_loss": -0.2}, "canard_loss"),
    ({"pitch_up": -1.0}, "pitch_up"),
    ({"Z_coeffs": (1.0, 2.0)}, "Z_coeffs"),
    ({"M_coeffs": (1.0, np.inf, 0.0)}, "M_coeffs"),
    ({"elevator_M": (1.0,)}, "elevator_M"),
    ({"alpha_stall": np.nan}, "alpha_stall"),
    ({"Mq": "fast"}, "Mq"),
    ({"canard_Z": None}, "canard_Z"),
])
def test_short_period_bad_keywords_raise_naming_them(kwargs, match):
    # not a number (a string, None): TypeError, the package's one rule; a bad number: ValueError
    exc = TypeError if any(v is None or isinstance(v, str) for v in kwargs.values()) \
        else ValueError
    with pytest.raises(exc, match=match):
        short_period_plant(**kwargs)
    with pytest.raises(exc, match=match):
        short_period_bounds(**kwargs)


@pytest.mark.parametrize("domain", [
    (np.array([0.4, -1.0]), np.array([-0.2, 1.0])),
    (np.array([-0.2]), np.array([0.4])),
    (np.array([-0.2, -np.inf]), np.array([0.4, 1.0])),
])
def test_short_period_bad_domain_raises(domain):
    with pytest.raises(ValueError, match="domain"):
        short_period_bounds(domain=domain)


def test_short_period_bounds_reject_unknown_keyword():
    with pytest.raises(TypeError, match="unexpected"):
        short_period_bounds(elevatr_loss=0.1)


# -- rigid body ----------------------------------------------------------------------

def test_rigid_body_default_inertia_is_full_and_valid():
    J = np.asarray(WIE_INERTIA)
    assert np.count_nonzero(J - np.diag(np.diag(J))) == 6       # products of inertia
    np.testing.assert_array_equal(J, J.T)
    assert np.all(np.linalg.eigvalsh(J) > 0)
    with pytest.raises(ValueError):
        WIE_INERTIA[0, 0] = 1.0                                  # read-only constant


def test_rigid_body_f_and_G_are_euler_equations(rng):
    J = np.asarray(WIE_INERTIA)
    plant = rigid_body_plant()
    np.testing.assert_allclose(plant.G(0.0, np.zeros(3), {}) @ J, np.eye(3), atol=1e-12)
    for w in sample(RIGID_BODY_DOMAIN, rng, 50):
        tau = rng.normal(size=3) * 10
        # J wdot + w x J w = tau
        wdot = plant.dynamics(0.0, w, tau)
        np.testing.assert_allclose(J @ wdot + np.cross(w, J @ w), tau, rtol=1e-10, atol=1e-10)
    W = sample(RIGID_BODY_DOMAIN, rng, 7).T                     # truth is vectorized
    assert plant.truth["f"](W).shape == (3, 7)
    assert plant.truth["kinetic_energy"](W).shape == (7,)


def test_rigid_body_gyroscopic_term_does_no_work(rng):
    J = np.asarray(WIE_INERTIA)
    plant = rigid_body_plant()
    for w in sample(RIGID_BODY_DOMAIN, rng, 50):
        fw = plant.f(0.0, w, {})
        # d/dt (0.5 w^T J w) = w^T J f(w) = 0 and d/dt |J w|^2 = 2 (J w)^T J f(w) = 0
        scale = np.linalg.norm(J @ w) * np.linalg.norm(J @ fw) + 1e-300
        assert abs(w @ J @ fw) <= 1e-12 * scale
        assert abs((J @ w) @ (J @ fw)) <= 1e-12 * scale * np.linalg.norm(J)


def test_rigid_body_conserves_energy_and_momentum_magnitude_with_zero_torque():
    plant = rigid_body_plant()
    E, H = plant.truth["kinetic_energy"], plant.truth["angular_momentum"]
    w0 = np.array([0.3, -0.5, 0.4])
    t = np.linspace(0.0, 60.0, 301)
    resp = ct.input_output_response(plant, t, np.zeros((3, t.size)), w0,
                                    solve_ivp_method="DOP853",
                                    solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13})
    W = resp.states
    assert np.ptp(W[0]) > 0.05 * np.abs(w0).max()           # the rates do change
    energy = E(W)
    hmag = np.linalg.norm(H(W), axis=0)
    np.testing.assert_allclose(energy, E(w0), rtol=1e-8)
    np.testing.assert_allclose(hmag, np.linalg.norm(H(w0)), rtol=1e-8)


def test_rigid_body_bounds_follow_J():
    J = np.diag([2.0, 3.0, 4.0])
    L, U = rigid_body_bounds(margin=0.1, J=J)
    np.testing.assert_allclose(L, np.diag(0.9 / np.diag(J)), atol=1e-15)
    np.testing.assert_allclose(U, np.diag(1.1 / np.diag(J)), atol=1e-15)
    plant = rigid_body_plant(J)
    G = plant.G(0.0, np.zeros(3), {})
    assert np.all(L <= G) and np.all(G <= U)


@pytest.mark.parametrize("J, match", [
    (np.diag([1.0, 2.0, -3.0]), "positive definite"),
    (np.array([[1.0, 0.1, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.5]]), "symmetric"),
    (np.eye(2), "3 x 3"),
    (np.diag([1.0, 1.0, 5.0]), "triangle"),
    (np.diag([1.0, np.nan, 1.0]), "finite"),
    ("heavy", "J"),
])
def test_rigid_body_bad_inertia_raises_naming_J(J, match):
    for call in (lambda: rigid_body_plant(J), lambda: rigid_body_bounds(J=J)):
        with pytest.raises(ValueError, match=r"^J: ") as info:
            call()
        assert match in str(info.value)


def test_rigid_body_with_large_products_of_inertia_can_fail_the_m_matrix_check():
    # the documented check: a J whose inverse is not diagonally dominant fails
    J = np.array([[2.0, 1.4, 0.0], [1.4, 2.0, 0.0], [0.0, 0.0, 3.0]])
    rigid_body_plant(J)                                   # a valid inertia ...
    with pytest.raises(ValueError, match="M-matrix"):
        find_pairing(*rigid_body_bounds(J=J))             # ... but not usable with margin 0.2
