import numpy as np
import pytest

from adaptive_nn_control.bases import (Basis, FunctionBasis, GaussianRBF, HatBasis,
                                       MultiResolutionRBF, NormalizedGaussianRBF,
                                       TensorProductBasis)


def all_bases():
    return [
        MultiResolutionRBF(),
        GaussianRBF.grid(-2.0, 2.0, 9),
        GaussianRBF.grid([-1.0, 0.0], [1.0, 2.0], [4, 5]),
        NormalizedGaussianRBF.grid(-3.0, 3.0, 7),
        HatBasis(-1.0, 1.0, 11),
        TensorProductBasis(HatBasis(-1, 1, 5), NormalizedGaussianRBF.grid(0, 2, 4)),
        FunctionBasis(lambda Z: np.hstack([np.ones((len(Z), 1)), Z, Z ** 2]), -1.0, 1.0),
    ]


@pytest.mark.parametrize("basis", all_bases(), ids=lambda b: type(b).__name__)
def test_point_and_batch_agree(basis, rng):
    Z = rng.uniform(basis.lower - 1, basis.upper + 1, size=(50, basis.n_inputs))
    batch = basis(Z)
    assert batch.shape == (50, basis.n_features)
    for z, row in zip(Z, batch):
        np.testing.assert_allclose(basis(z), row, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("basis", [b for b in all_bases() if b.partition_of_unity],
                         ids=lambda b: type(b).__name__)
def test_partition_of_unity(basis, rng):
    # inside and far outside the domain: nonnegative, sums to one
    Z = rng.uniform(basis.lower - 50, basis.upper + 50, size=(200, basis.n_inputs))
    xi = basis(Z)
    assert np.all(xi >= 0)
    np.testing.assert_allclose(xi.sum(axis=1), 1.0, rtol=1e-12)


def test_mra_structure():
    b = MultiResolutionRBF()
    assert b.n_features == 32 and b.level_sizes == [1, 2, 4, 8, 16]
    # centres of each level are the midpoints of its dyadic cells
    start = 0
    for level, size in enumerate(b.level_sizes):
        h = 16.0 / 2 ** level
        np.testing.assert_allclose(b.centres[start:start + size, 0],
                                   -8 + (np.arange(size) + 0.5) * h)
        np.testing.assert_allclose(b.widths[start:start + size, 0], 0.5 * h)
        start += size
    # the bias is the last feature
    np.testing.assert_array_equal(b(np.linspace(-20, 20, 7))[:, -1], 1.0)


def test_hat_interpolates_linear_functions():
    b = HatBasis(-2.0, 2.0, 5)
    theta = 3.0 * b.knots - 1.0
    z = np.linspace(-2, 2, 41)
    np.testing.assert_allclose(b(z) @ theta, 3.0 * z - 1.0, atol=1e-12)


def test_gaussian_peak_at_centre():
    b = GaussianRBF.grid(-1.0, 1.0, 3, width_factor=0.7)
    np.testing.assert_allclose(np.diag(b(b.centres)), 1.0)


def test_custom_basis_subclass_contract():
    class Fourier(Basis):
        def __init__(self, k):
            super().__init__(-np.pi, np.pi)
            self.k = k
            self.n_features = 2 * k

        def _evaluate(self, Z):
            w = np.arange(1, self.k + 1)
            return np.hstack([np.sin(Z * w), np.cos(Z * w)])

    b = Fourier(3)
    assert b(0.0).shape == (6,)
    assert b(np.zeros((4, 1))).shape == (4, 6)


@pytest.mark.parametrize("make, match", [
    (lambda: HatBasis(1.0, -1.0, 5), "lower < upper"),
    (lambda: HatBasis(-1.0, 1.0, 1), "num"),
    (lambda: MultiResolutionRBF(levels=0), "levels"),
    (lambda: MultiResolutionRBF(width_factor=-1), "width_factor"),
    (lambda: GaussianRBF(np.zeros((0, 1)), 1.0), "centres"),
    (lambda: GaussianRBF([0.0, 1.0], [1.0, -1.0]), "widths"),
    (lambda: FunctionBasis(3, -1, 1), "func"),
    (lambda: FunctionBasis(lambda Z: Z[:, 0], -1, 1), "func"),
    (lambda: TensorProductBasis(HatBasis(-1, 1, 3)), "TensorProductBasis"),
])
def test_bad_construction(make, match):
    with pytest.raises((ValueError, TypeError), match=match):
        make()


def test_wrong_point_shape():
    with pytest.raises(ValueError, match="expected a point of 2 inputs"):
        GaussianRBF.grid([-1, -1], [1, 1], 3)(np.zeros(3))
