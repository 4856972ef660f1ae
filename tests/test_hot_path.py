"""The fast right-hand side computes the law of the array form, for every basis and size.

``NeuralSMCLaw.evaluate`` lays the features out per weight, sums network
outputs by one product (or a segment sum for large controllers) and does
the n-sized part in scalar arithmetic. These tests recompute each quantity
the plain way, network by network with numpy, and compare.
"""

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.law import build as law_mod
from adaptive_nn_control.bases import (GaussianRBF, HatBasis, MultiResolutionRBF,
                                       NormalizedGaussianRBF, TensorProductBasis)
from adaptive_nn_control.law.gains import sliding_control


def _plant(n):
    A = -np.eye(n) + 0.1 * np.ones((n, n))
    B = np.eye(n) + 0.05 * (np.ones((n, n)) - np.eye(n))
    return anc.control_affine_plant(lambda x: A @ x + 0.1 * np.sin(x), lambda x: B, n,
                                    name="p"), B


def _bounds(n, rng):
    L = np.where(np.eye(n) > 0, 0.5, -0.1 / n)
    U = np.where(np.eye(n) > 0, 1.6, 0.1 / n)
    sign = rng.choice([-1.0, 1.0], size=n)            # random signs of control authority
    L2, U2 = L.copy(), U.copy()
    for j in range(n):
        if sign[j] < 0:
            L2[j, j], U2[j, j] = -U[j, j], -L[j, j]
    return L2, U2


def _controller(n, kind, rng, sliding="exact"):
    plant, _ = _plant(n)
    L, U = _bounds(n, rng)
    if kind == "mra":
        bases = [MultiResolutionRBF(-4, 4, levels=3)]
    elif kind == "gauss":
        bases = [GaussianRBF.grid(-3, 3, 7), GaussianRBF.grid(-4, 4, 5)]
    elif kind == "mixed":
        bases = [HatBasis(-3, 3, 6), NormalizedGaussianRBF.grid(-3, 3, 5),
                 GaussianRBF.grid([-3, -3], [3, 3], [3, 4])]
    else:
        raise AssertionError(kind)

    def net(j, m):
        b = bases[(j + m) % len(bases)]
        inputs = [j] if b.n_inputs == 1 else [j, (j + 1) % n][:b.n_inputs]
        if b.n_inputs == 2 and n == 1:
            b, inputs = bases[0], [0]
        theta0 = None
        if m > 0 and b.partition_of_unity:
            theta0 = np.full(b.n_features, 0.5 * (L[j, m - 1] + U[j, m - 1]))
        return anc.Network(b, inputs, theta0=theta0, rate=rng.uniform(0.1, 2.0))

    f_nets = [[net(j, 0), net(j, 1)] for j in range(n)]      # two networks summed
    G_nets = [[net(j, k + 1) for k in range(n)] for j in range(n)]
    ctrl = anc.NeuralSMCController(plant, f_nets, G_nets, L, U, eps=0.3, sigma=0.02,
                                   gamma_psi=0.5, psi0=0.05, sliding=sliding,
                                   pairing=list(range(n)) if n > 3 else "auto")
    return ctrl


def _reference(law, xc, x, xd, xd_dot, P):
    """The law, network by network, with numpy only."""
    n = law.n
    theta = xc[law.sl_theta]
    f_hat, G_hat = np.zeros(n), np.zeros((n, n))
    xis = []
    for d in law.networks:
        xi = d["network"].basis(x[list(d["inputs"])])
        xis.append(xi)
        out = theta[d["theta"]] @ xi
        if d["channel"] == 0:
            f_hat[d["row"]] += out
        else:
            G_hat[d["row"], d["channel"] - 1] += out
    G_clip = np.clip(G_hat, law.G_lower, law.G_upper)
    e = x - xd
    s = e + P["c"] * xc[law.sl_eta]
    u = np.linalg.solve(G_clip, xd_dot - f_hat - P["c"] * e - P["k"] * s)
    q = np.concatenate([[1.0], u])
    psi = xc[law.sl_psi].reshape(n, n + 1)
    if law.sliding == "off":
        u_s = np.zeros(n)
    else:
        u_s = sliding_control(s, q, psi, P["eps"], law.Minv, law.pairing, law.diag_sign,
                              None if law.sliding == "exact" else P["delta"])
    t = np.tanh(np.outer(s, q) / P["eps"])
    dtheta = np.concatenate([
        d["rate"] * (xi * s[d["row"]] * q[d["channel"]]
                     - P["sigma"] * (theta[d["theta"]] - law.theta0[d["theta"]]))
        for d, xi in zip(law.networks, xis)])
    dpsi = P["gamma_psi"] * (np.outer(s, q) * t - P["sigma"] * (psi - P["psi0"]))
    return dict(f_hat=f_hat, G_raw=G_hat, G_hat=G_clip, s=s, u=u, u_s=u_s, e=e,
                deriv=np.concatenate([e, dtheta, dpsi.ravel()]))


@pytest.mark.parametrize("dense", [True, False], ids=["small-layout", "large-layout"])
@pytest.mark.parametrize("sliding", ["exact", "smooth", "off"])
@pytest.mark.parametrize("kind", ["mra", "gauss", "mixed"])
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_fast_law_equals_the_array_form(n, kind, sliding, dense, monkeypatch, rng):
    if not dense:        # the code paths of a large controller, at a small size
        monkeypatch.setattr(law_mod, "DENSE_ASSIGN_MAX", 0)
        monkeypatch.setattr(law_mod, "DIRECT_FEATURES_MAX", 0)
    ctrl = _controller(n, kind, rng, sliding)
    law = ctrl.law
    assert (law._H is not None) == dense
    assert law._direct == (dense and kind != "mixed")
    P = law.parse_params(ctrl.params)
    for _ in range(5):
        x = rng.uniform(-3, 3, n)
        xd, xd_dot = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        xc = ctrl.initial_state().copy()
        xc[law.sl_eta] = rng.uniform(-1, 1, n)
        xc[law.sl_theta] += rng.normal(0, 0.05, law.n_theta)
        if law.proj_lo is not None:          # keep projected weights inside their box
            xc[law.sl_theta] = np.clip(xc[law.sl_theta], law.proj_lo, law.proj_hi)
        xc[law.sl_psi] = rng.uniform(0, 0.3, law.n_psi)
        ev = law.evaluate(xc, x, xd, xd_dot, P)
        ref = _reference(law, xc, x, xd, xd_dot, P)
        for key in ("f_hat", "G_raw", "G_hat", "s", "u", "u_s", "e"):
            np.testing.assert_allclose(ev[key], ref[key], rtol=1e-10, atol=1e-12,
                                       err_msg=key)
        np.testing.assert_allclose(ev["ustar"], ref["u"] + ref["u_s"], rtol=1e-10,
                                   atol=1e-12)
        deriv = law.derivatives(ev, P)
        if law.proj_lo is None:
            np.testing.assert_allclose(deriv, ref["deriv"], rtol=1e-10, atol=1e-12)
        else:                                 # the projection only removes outward parts
            free = np.ones(law.nstates, bool)
            free[law.sl_theta.start + law._proj_idx] = False
            np.testing.assert_allclose(deriv[free], ref["deriv"][free], rtol=1e-10,
                                       atol=1e-12)
        # the array views and the scalar lists agree
        np.testing.assert_array_equal(ev["sq"].ravel(), ev.raw("sq"))


def test_mutating_an_evaluation_cannot_change_the_next(rng):
    ctrl = _controller(2, "mra", rng)
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    xc = ctrl.initial_state()
    x, xd, v = np.array([0.3, -0.2]), np.zeros(2), np.zeros(2)
    a = ctrl.step(0.0, xc, x, xd, v, ctrl.params)[2].copy()
    ctrl.step(0.0, xc, x, xd, v, ctrl.params)[2][:] = 99.0  # a careless caller
    # a new params dict misses the cache; the law is recomputed from the arguments
    b = ctrl.step(0.0, xc, x, xd, v, dict(ctrl.params))[2]
    np.testing.assert_array_equal(a, b)


def test_cache_key_is_the_arguments(rng):
    """Same arguments give the cached result; any change recomputes."""
    ctrl = _controller(2, "gauss", rng)
    params = dict(ctrl.params)
    xc = ctrl.initial_state().copy()
    x, xd, v = np.array([0.3, -0.2]), np.zeros(2), np.zeros(2)
    first = ctrl.step(0.0, xc, x, xd, v, params)
    assert ctrl.step(0.0, xc.copy(), x.copy(), xd, v, params) is first
    xc2 = xc.copy()
    xc2[0] += 1e-300                                  # one ulp-level change of eta
    assert ctrl.step(0.0, xc2, x, xd, v, params) is not first
    assert ctrl.step(1e-12, xc, x, xd, v, params) is not first


def test_evaluation_gives_arrays_and_lists(rng):
    ctrl = _controller(2, "mra", rng)
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    ev = law.evaluate(ctrl.initial_state(), np.array([0.2, 0.1]), np.zeros(2), np.zeros(2), P)
    assert isinstance(ev.raw("s"), list)
    s = ev["s"]
    assert isinstance(s, np.ndarray) and s.tolist() == ev.raw("s")
    assert ev["sq"].shape == (2, 3) and ev["G_hat"].shape == (2, 2)
    assert ev["G_raw"].shape == (2, 2) and ev["f_hat"].shape == (2,)
    assert ev.raw("xi_w") is ev["xi_w"]
    with pytest.raises(KeyError):
        ev["nothing"]


def test_nominal_model_without_networks(rng):
    """No networks at all (a fixed controller on f0, G0): still the array form."""
    plant, B = _plant(2)
    L = np.where(np.eye(2) > 0, 0.5, -0.1)
    U = np.where(np.eye(2) > 0, 1.6, 0.1)
    ctrl = anc.NeuralSMCController(plant, None, None, L, U, f0=lambda x: -x,
                                   G0=lambda x: B)
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    x = np.array([0.4, -0.3])
    ev = law.evaluate(ctrl.initial_state(), x, np.zeros(2), np.zeros(2), P)
    np.testing.assert_allclose(ev["f_hat"], -x)
    np.testing.assert_allclose(ev["G_raw"], B)
    assert law.derivatives(ev, P).shape == (law.nstates,)
