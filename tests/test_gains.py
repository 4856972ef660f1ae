"""The sliding gains: reduction to (44)-(45), inequality (23), the M-matrix."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import adaptive_nn_control as anc
from adaptive_nn_control.law.gains import comparison_matrix, find_pairing, sliding_control

from conftest import diagonally_dominant_bounds

HYP = settings(derandomize=True, max_examples=150, deadline=None)


def random_admissible(n, seed):
    """Bounds that pass the M-matrix condition under a random pairing, and a G inside."""
    rng = np.random.default_rng(seed)
    L, U, p = diagonally_dominant_bounds(n, rng)
    Gx = L + rng.uniform(size=(n, n)) * (U - L)
    return L, U, p, Gx, rng


def paper_gains_44_45(psi1, psi4, s1, s2, eps, w2L, w3U, w5U, w6L):
    """K1 and K4 exactly as printed in (44)-(45) (identity pairing)."""
    R = np.tanh(s2 / eps) / np.tanh(s1 / eps)                         # (41)
    f = 1.0 / (1.0 - w5U * w3U / (w2L * w6L))
    K1 = f * (psi1 / w2L + w3U * psi4 * abs(R) / (w2L * w6L))          # (44)
    K4 = f * (psi4 / w6L + w5U * psi1 / (w2L * w6L * abs(R)))          # (45)
    return K1, K4


@HYP
@given(seed=st.integers(0, 2 ** 31 - 1))
def test_general_gains_reduce_to_44_45(seed):
    rng = np.random.default_rng(seed)
    w2L, w6L = rng.uniform(0.5, 2.0, size=2)
    w3U = rng.uniform(0.0, 0.9) * w2L
    w5U = rng.uniform(0.0, 0.9) * w6L
    L = np.array([[w2L, -w3U], [-w5U, w6L]])
    U = np.array([[2 * w2L, w3U], [w5U, 2 * w6L]])
    p, M, _ = find_pairing(L, U, pairing=[0, 1])
    s = rng.uniform(-1, 1, size=2)
    s[np.abs(s) < 1e-3] = 1e-3
    eps = rng.uniform(0.05, 2.0)
    psi = np.zeros((2, 3))
    psi[:, 0] = rng.uniform(0.0, 1.0, size=2)                         # channel q_0 = 1
    q = np.array([1.0, 0.0, 0.0])
    u_s = sliding_control(s, q, psi, eps, np.linalg.inv(M), np.array(p), np.ones(2))
    K1, K4 = paper_gains_44_45(psi[0, 0], psi[1, 0], s[0], s[1], eps, w2L, w3U, w5U, w6L)
    # (33)-(34) with only the q_0 channel: u_s1 = -K1 tanh(s1/eps), u_s2 = -K4 tanh(s2/eps)
    np.testing.assert_allclose(u_s, [-K1 * np.tanh(s[0] / eps), -K4 * np.tanh(s[1] / eps)],
                               rtol=1e-9, atol=1e-12)


@HYP
@given(n=st.integers(1, 4), seed=st.integers(0, 2 ** 31 - 1),
       smooth=st.booleans())
def test_inequality_23_holds_inside_the_bounds(n, seed, smooth):
    L, U, p_true, Gx, rng = random_admissible(n, seed)
    p, M, rho = find_pairing(L, U)
    assert rho < 1
    s = rng.normal(size=n) * rng.choice([1e-4, 1e-2, 1.0, 10.0])
    u = rng.normal(size=n) * rng.choice([0.1, 10.0, 300.0])
    q = np.concatenate([[1.0], u])
    psi = rng.uniform(0, 2, size=(n, n + 1))
    eps = rng.uniform(0.01, 2.0)
    delta = rng.uniform(0.01, 1.0) if smooth else None
    dsign = np.sign(L[np.arange(n), p])
    Minv = np.linalg.inv(M)
    u_s = sliding_control(s, q, psi, eps, Minv, np.array(p), dsign, delta=delta)
    rhs = -np.sum(psi * np.outer(s, q) * np.tanh(np.outer(s, q) / eps), axis=1)
    lhs = s * (Gx @ u_s)
    tol = 1e-9 * (1 + np.abs(rhs))
    if smooth:   # the documented residual kappa * delta * |g_{j,p(j)}| sum_m a_jm |q_m|
        a = Minv @ (psi * np.abs(np.tanh(np.outer(s, q) / eps)))
        tol = tol + anc.KAPPA * delta * np.abs(Gx[np.arange(n), list(p)]) * (a @ np.abs(q))
    assert np.all(lhs <= rhs + tol), (lhs, rhs)                  # per row, hence (23)


@HYP
@given(n=st.integers(1, 4), seed=st.integers(0, 2 ** 31 - 1))
def test_every_G_in_the_bounds_is_an_H_matrix(n, seed):
    # |A^-1| <= M^-1 elementwise for the paired matrix A = G[:, p]: nonsingular, bounded inverse
    L, U, _, Gx, _ = random_admissible(n, seed)
    p, M, _ = find_pairing(L, U)
    A = Gx[:, list(p)]
    Ainv = np.linalg.inv(A)
    assert np.all(np.abs(Ainv) <= np.linalg.inv(M) * (1 + 1e-9) + 1e-12)


def test_kappa_is_the_sharp_constant_of_26():
    eta = np.linspace(0, 5, 200001)
    gap = np.max(np.abs(eta) - eta * np.tanh(eta))
    assert gap <= anc.KAPPA + 1e-12
    assert gap >= anc.KAPPA - 1e-6
    assert 0.2784 < anc.KAPPA < 0.2786


def test_paper_bounds_need_the_swapped_pairing():
    L, U = anc.paper_bounds()
    with pytest.raises(ValueError, match="pairing \\[0, 1\\]"):
        find_pairing(L, U, pairing=[0, 1])
    p, M, rho = find_pairing(L, U)
    assert p == (1, 0)                  # u2 drives x, u1 drives z
    # for n = 2 the condition is 1 - w3U w5U ... > 0 in the paired form
    assert M[0, 0] * M[1, 1] > M[0, 1] * M[1, 0]


def test_rejects_bounds_that_fail_every_pairing():
    L = np.array([[1.0, 0.9], [0.9, 1.0]])
    U = np.array([[1.2, 1.1], [1.1, 1.2]])
    with pytest.raises(ValueError, match="fails for every pairing.*closest pairing.*spectral radius"):
        find_pairing(L, U)
    # and the controller refuses it at construction
    plant = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2), 2)
    with pytest.raises(ValueError, match="M-matrix condition fails for every pairing"):
        anc.NeuralSMCController(plant, G_lower=L, G_upper=U)


def test_zero_in_every_paired_interval():
    L = np.array([[-1.0, -1.0], [-1.0, -1.0]])
    U = -L
    with pytest.raises(ValueError, match="contains 0"):
        find_pairing(L, U)


def test_comparison_matrix_entries():
    L = np.array([[0.5, -0.2], [0.1, -3.0]])
    U = np.array([[1.0, 0.1], [0.3, -2.0]])
    M = comparison_matrix(L, U, (0, 1))
    np.testing.assert_allclose(M, [[0.5, -0.2], [-0.3, 2.0]])
    assert comparison_matrix(L, U, (1, 0)) is None        # paired [-0.2, 0.1] contains 0


def test_lower_above_upper_is_named():
    with pytest.raises(ValueError, match=r"bounds for G\[0,1\]: lower 0.3 > upper 0.2"):
        find_pairing([[1.0, 0.3], [0.0, 1.0]], [[2.0, 0.2], [0.1, 2.0]])


def test_auto_pairing_is_the_best_margin():
    rng = np.random.default_rng(7)
    for _ in range(20):
        L, U, _, _, _ = random_admissible(3, int(rng.integers(1 << 30)))
        p, _, rho = find_pairing(L, U)
        for perm in itertools.permutations(range(3)):
            M = comparison_matrix(L, U, perm)
            if M is not None:
                assert anc.m_matrix_margin(M) >= rho - 1e-12
