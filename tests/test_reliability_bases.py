"""Bases that lie or explode (issue 10, class 5).

A basis's claims (``partition_of_unity``) are checked at construction on a
seeded sample of its domain; its features must be real, finite and of the
declared count; degenerate domains and widths that would give NaN, inf or
features that all underflow are refused; sizes are checked against a stated
limit before anything is allocated; integer arguments refuse bools, floats
and strings. One bad input per row, as in ``tests/test_validation.py``.
"""

import math
import pickle
import tracemalloc

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.bases import (Basis, FunctionBasis, GaussianRBF, HatBasis,
                                       MultiResolutionRBF, NormalizedGaussianRBF,
                                       TensorProductBasis)
from adaptive_nn_control.bases import base, claims

from conftest import bad_input_tests, case



VE, TE = ValueError, TypeError


# -- small objects the rows build on ---------------------------------------------------

def _sums_to_0_7(Z):
    return np.hstack([0.5 + 0 * Z, 0.2 + 0 * Z])


def _negative_feature(Z):
    return np.hstack([1.5 + 0 * Z, -0.5 + 0 * Z])


def _inf_at_centre(Z):
    with np.errstate(divide="ignore"):
        return np.hstack([1.0 / (Z - 0.5), Z])


def _one_feature_per_point(Z):
    return np.ones((Z.shape[0], Z.shape[0]))


def _complex_outside_domain(Z):
    xi = np.hstack([Z, 1 + 0 * Z])
    return xi * np.where(Z > 5.0, 1j, 1.0) if np.any(Z > 5.0) else xi


class _LyingPartition(Basis):
    """Claims a partition of unity; its two features are z and z."""

    partition_of_unity = True

    def __init__(self):
        super().__init__(0.0, 1.0)
        self.n_features = 2

    def _evaluate(self, Z):
        return np.hstack([Z, Z])


class _NoFeatureCount(Basis):
    """Forgets to set n_features."""

    def __init__(self):
        super().__init__(0.0, 1.0)

    def _evaluate(self, Z):
        return Z


def _claim_changed_after_construction():
    b = FunctionBasis(lambda Z: np.hstack([Z, Z]), 0.0, 1.0)
    b.partition_of_unity = True                         # now a lie the controller would trust
    return anc.Network(b)


def _big_product():
    return TensorProductBasis(HatBasis(0, 1, 300), HatBasis(0, 1, 300))   # 90 000 features


CASES = [
    # -- claims: checked on the sample (corners, centre, seeded random points) --------
    case("FunctionBasis-partition-sums-to-0.7",
         lambda: FunctionBasis(_sums_to_0_7, 0.0, 1.0, partition_of_unity=True), VE,
         r"^FunctionBasis: partition_of_unity: declared, but the features sum to 0\.7 at "
         r"z = \[0\.0\]", "partition_of_unity"),
    case("FunctionBasis-partition-negative-feature",
         lambda: FunctionBasis(_negative_feature, 0.0, 1.0, partition_of_unity=True), VE,
         r"^FunctionBasis: partition_of_unity: declared, but feature 1 is -0\.5 < 0 at "
         r"z = \[0\.0\]", "partition_of_unity"),
    case("FunctionBasis-partition-not-a-bool",
         lambda: FunctionBasis(_sums_to_0_7, 0.0, 1.0, partition_of_unity="no"), TE,
         r"^partition_of_unity: expected True or False; received 'no'", "partition_of_unity"),
    case("Basis-subclass-lying-partition", _LyingPartition, VE,
         r"^_LyingPartition: partition_of_unity: declared, but the features sum to 0 at "
         r"z = \[0\.0\]", "partition_of_unity"),
    case("Basis-subclass-without-n_features", _NoFeatureCount, TE,
         r"^_NoFeatureCount: n_features: expected an integer >= 1 set by the constructor; "
         r"received None", "n_features"),
    case("Network-claim-changed-after-construction", _claim_changed_after_construction, VE,
         r"^FunctionBasis: partition_of_unity: declared, but the features sum to 0 at "
         r"z = \[0\.0\]", "partition_of_unity"),
    # -- features: real, finite, of the declared count --------------------------------
    case("FunctionBasis-complex", lambda: FunctionBasis(lambda Z: np.hstack([Z, 1j + Z]), 0, 1),
         TE, r"^func: expected real features; received dtype complex128 at z = \[0\.0\] "
         r"\(the imaginary part would be lost\)", "func"),
    case("FunctionBasis-complex-at-evaluation",
         lambda: FunctionBasis(_complex_outside_domain, 0.0, 1.0)(6.0), TE,
         r"^func: expected real features; received dtype complex128 at z = \[6\.0\]", "func"),
    case("FunctionBasis-inf-at-centre", lambda: FunctionBasis(_inf_at_centre, 0.0, 1.0), VE,
         r"^func: expected finite features; feature 0 is (-)?inf at z = \[0\.5\]", "func"),
    case("FunctionBasis-count-depends-on-batch",
         lambda: FunctionBasis(_one_feature_per_point, 0.0, 1.0), VE,
         r"^func: expected features of shape \(1, 35\) for 1 points; received shape \(1, 1\)",
         "func"),
    case("FunctionBasis-above-max-features",
         lambda: FunctionBasis(lambda Z: np.ones((len(Z), 11)), 0, 1, max_features=10), VE,
         r"^func: expected at most 10 features \(max_features\); received a result of shape "
         r"\(35, 11\) = 11 features", "max_features"),
    # -- degenerate domains and widths: no NaN, no inf, no division by 0 ---------------
    case("HatBasis-lower-equals-upper", lambda: HatBasis(1.0, 1.0, 3), VE,
         r"^HatBasis: lower, upper: expected a domain with lower < upper in every input; "
         r"received lower=\[1\.0\], upper=\[1\.0\]", "lower"),
    case("HatBasis-inf-lower", lambda: HatBasis(-np.inf, 1.0, 3), VE,
         r"^HatBasis: lower, upper: expected finite domain bounds", "lower"),
    case("HatBasis-subnormal-domain", lambda: HatBasis(0.0, 1e-320, 3), VE,
         r"^HatBasis: lower, upper, num: expected knots far enough apart to divide by their "
         r"spacing; received 3 knots on \[0\.0, 1e-320\]", "num"),
    case("HatBasis-width-overflows", lambda: HatBasis(-1e308, 1e308, 3), VE,
         r"^HatBasis: lower, upper: expected a domain whose width upper - lower is a finite "
         r"number", "upper"),
    case("GaussianRBF-subnormal-width", lambda: GaussianRBF([0.0, 1.0], 1e-310), VE,
         r"^widths: expected widths whose inverse is finite; received min 1e-310", "widths"),
    case("GaussianRBF-exponent-overflows", lambda: GaussianRBF([0.0, 1.0], 1e-200), VE,
         r"^centres, widths: expected \(\(z - c\) / w\)\*\*2 finite for z in the domain; "
         r"received centre \[0\.0\] with width \[1e-200\]", "widths"),
    case("NormalizedGaussianRBF-exponent-overflows",
         lambda: NormalizedGaussianRBF([0.0, 1.0], 1e-160), VE,
         r"^centres, widths: expected \(\(z - c\) / w\)\*\*2 finite", "widths"),
    case("GaussianRBF-all-underflow", lambda: GaussianRBF([0.0, 1.0], 0.01), VE,
         r"^GaussianRBF: widths: expected Gaussians that do not all underflow to 0 on the "
         r"domain; received widths down to 0\.01, and every feature is 0 at z = \[0\.5\]",
         "widths"),
    case("GaussianRBF.grid-width-factor-underflows",
         lambda: GaussianRBF.grid(0.0, 1.0, 5, width_factor=1e-320), VE,
         r"^width_factor: expected widths whose inverse is finite", "width_factor"),
    case("MultiResolutionRBF-width-factor-overflows",
         lambda: MultiResolutionRBF(width_factor=1e308), VE,
         r"^width_factor: expected finite values > 0; received min .*, max inf", "width_factor"),
    case("MultiResolutionRBF-lower-equals-upper", lambda: MultiResolutionRBF(2.0, 2.0), VE,
         r"^MultiResolutionRBF: lower, upper: expected a domain with lower < upper", "lower"),
    # -- sizes: checked before allocation, the size and the limit in the message -------
    case("MultiResolutionRBF-levels-40", lambda: MultiResolutionRBF(levels=40), VE,
         r"^levels: expected at most 100000 features \(max_features\); received levels=40 "
         r"\(2\*\*40 - 1 Gaussians and a bias\) = 1099511627776 features; pass max_features=",
         "levels"),
    case("MultiResolutionRBF-levels-10**9", lambda: MultiResolutionRBF(levels=10 ** 9), VE,
         r"^levels: expected at most 100000 features \(max_features\); received "
         r"levels=1000000000 \(2\*\*1000000000 - 1 Gaussians and a bias\); pass", "levels"),
    case("MultiResolutionRBF-levels-3-max-features-7",
         lambda: MultiResolutionRBF(levels=3, max_features=7), VE,
         r"^levels: expected at most 7 features .*= 8 features", "max_features"),
    case("HatBasis-num-10**12", lambda: HatBasis(0.0, 1.0, 10 ** 12), VE,
         r"^num: expected at most 100000 features \(max_features\); received "
         r"num=1000000000000 knots = 1000000000000 features", "num"),
    case("GaussianRBF.grid-num-per-input-product",
         lambda: GaussianRBF.grid([0, 0], [1, 1], [400, 400]), VE,
         r"^num: expected at most 100000 features \(max_features\); received num=\[400, 400\] "
         r"centres per input = 160000 features", "num"),
    case("TensorProductBasis-product-above-limit",
         lambda: TensorProductBasis(HatBasis(0, 1, 400), HatBasis(0, 1, 400)), VE,
         r"^factors: expected at most 100000 features \(max_features\); received factors of "
         r"400 x 400 = 160000 features", "factors"),
    case("TensorProductBasis-max-features-bool",
         lambda: TensorProductBasis(HatBasis(0, 1, 3), HatBasis(0, 1, 3), max_features=True),
         TE, r"^max_features: expected an integer >= 1; received True \(bool\)", "max_features"),
    case("domain_grid-too-many-points",
         lambda: TensorProductBasis(HatBasis(0, 1, 3), HatBasis(0, 1, 3)).domain_grid(2000), VE,
         r"^num: expected a grid of at most 2000000 points \(MAX_GRID_POINTS\); received "
         r"num=2000 per input for 2 inputs = 4000000 points", "num"),
    case("fit_weights-batch-too-large", lambda: anc.fit_weights(_big_product(), 1.0), VE,
         r"^num: expected at most 50000000 entries \(MAX_BATCH_ENTRIES\) in one evaluation of "
         r"the basis; received a grid of num=201 per input for 2 inputs: 40401 points x 90000 "
         r"features x 2 inputs = 7272180000", "num"),
    # -- integer arguments: no bools, floats or strings ----------------------------------
    case("HatBasis-num-2.5", lambda: HatBasis(0.0, 1.0, 2.5), TE,
         r"^num: expected an integer >= 2; received 2\.5 \(float\)", "num"),
    case("HatBasis-num-string", lambda: HatBasis(0.0, 1.0, "3"), TE,
         r"^num: expected an integer >= 2; received '3' \(str\)", "num"),
    case("HatBasis-num-bool", lambda: HatBasis(0.0, 1.0, True), TE,
         r"^num: expected an integer >= 2; received True \(bool\)", "num"),
    case("MultiResolutionRBF-levels-2.5", lambda: MultiResolutionRBF(levels=2.5), TE,
         r"^levels: expected an integer >= 1; received 2\.5 \(float\)", "levels"),
    case("MultiResolutionRBF-levels-string", lambda: MultiResolutionRBF(levels="5"), TE,
         r"^levels: expected an integer >= 1; received '5' \(str\)", "levels"),
    case("MultiResolutionRBF-bias-string", lambda: MultiResolutionRBF(bias="no"), TE,
         r"^bias: expected True or False; received 'no'", "bias"),
    case("GaussianRBF.grid-num-2.5", lambda: GaussianRBF.grid(0.0, 1.0, 2.5), TE,
         r"^num: expected an integer >= 2 or one per input; received 2\.5", "num"),
    case("GaussianRBF.grid-num-bool", lambda: GaussianRBF.grid(0.0, 1.0, True), TE,
         r"^num: expected an integer >= 2 or one per input; received True", "num"),
    case("GaussianRBF.grid-num-ragged", lambda: GaussianRBF.grid([0, 0], [1, 1], [[2], [3, 4]]),
         TE, r"^num: expected an integer >= 2 or one per input; received \[\[2\], \[3, 4\]\]",
         "num"),
    case("FunctionBasis-ragged-result", lambda: FunctionBasis(lambda Z: [[1.0], [1.0, 2.0]], 0, 1),
         TE, r"^func: expected an array of shape \(N, n_features\); received a ragged sequence",
         "func"),
    case("domain_grid-num-float", lambda: HatBasis(0, 1, 3).domain_grid(10.0), TE,
         r"^num: expected an integer >= 1; received 10\.0 \(float\)", "num"),
    # -- evaluation: wrong number of inputs, NaN, strings, complex -----------------------
    case("Basis-call-three-values-for-two-inputs",
         lambda: TensorProductBasis(HatBasis(0, 1, 3), HatBasis(0, 1, 3))([0.1, 0.2, 0.3]), VE,
         r"^TensorProductBasis: z: expected a point of 2 inputs or a batch of shape \(N, 2\); "
         r"received shape \(3,\)", "z"),
    case("Basis-call-nan-in-a-batch", lambda: HatBasis(0, 1, 3)([[0.5], [np.nan]]), VE,
         r"^z: expected finite values; received nan at index \(1, 0\)", "z"),
    case("Basis-call-complex", lambda: HatBasis(0, 1, 3)(0.5 + 1j), TE,
         r"^z: expected a point or a batch of points \(numbers\); received \(0\.5\+1j\)", "z"),
    case("Basis-contains-string", lambda: HatBasis(0, 1, 3).contains("a"), TE,
         r"^z: expected a point or a batch of points \(numbers\); received 'a'", "z"),
    case("Basis-contains-wrong-inputs",
         lambda: TensorProductBasis(HatBasis(0, 1, 3), HatBasis(0, 1, 3)).contains([1, 2, 3]),
         VE, r"^TensorProductBasis: z: expected points of 2 inputs; received shape \(3,\)", "z"),
]


def test_the_table_is_large_and_distinct():
    ids = [p.id for p in CASES]
    assert len(ids) >= 10
    assert len(set(ids)) == len(ids), sorted({i for i in ids if ids.count(i) > 1})


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- sizes are refused before anything is allocated ---------------------------------------

@pytest.mark.parametrize("make", [
    lambda: MultiResolutionRBF(levels=40),
    lambda: MultiResolutionRBF(levels=10 ** 9),
    lambda: HatBasis(0.0, 1.0, 10 ** 12),
    lambda: GaussianRBF.grid(0.0, 1.0, 10 ** 12),
    lambda: GaussianRBF.grid([0, 0, 0], [1, 1, 1], 10 ** 6),
    lambda: HatBasis(0, 1, 3).domain_grid(10 ** 9),
], ids=["mra-levels-40", "mra-levels-1e9", "hat-num-1e12", "grid-num-1e12", "grid-3d-1e6",
        "domain-grid-1e9"])
def test_a_size_above_the_limit_fails_without_allocating(make):
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="expected at most|expected a grid of at most"):
            make()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2 * 2 ** 20, f"peak {peak / 2 ** 20:.1f} MB while refusing"


def test_the_product_is_refused_before_its_features_are_formed():
    a, b, c = HatBasis(0, 1, 100), HatBasis(0, 1, 100), HatBasis(0, 1, 100)
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"factors of 100 x 100 x 100 = 1000000 features"):
            TensorProductBasis(a, b, c)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2 * 2 ** 20, f"peak {peak / 2 ** 20:.1f} MB while refusing"


def test_max_features_goes_beyond_the_default_limit():
    assert base.MAX_FEATURES == 100_000
    assert MultiResolutionRBF(levels=3, max_features=8).n_features == 8
    with pytest.raises(ValueError, match="expected at most 100000 features"):
        MultiResolutionRBF(levels=17)
    big = MultiResolutionRBF(-1.0, 1.0, levels=17, bias=False, max_features=2 ** 17)
    assert big.n_features == 2 ** 17 - 1


# -- the claims and the sample ---------------------------------------------------------------

def test_the_sample_is_seeded_and_covers_corners_and_centre():
    lower, upper = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    Z = base.sample_points(lower, upper)
    np.testing.assert_array_equal(Z, base.sample_points(lower, upper))
    assert Z.shape == (4 + 1 + claims.SAMPLE_RANDOM, 2)
    corners = {tuple(z) for z in Z[:4]}
    assert corners == {(-1.0, 0.0), (1.0, 0.0), (-1.0, 2.0), (1.0, 2.0)}
    np.testing.assert_array_equal(Z[4], [0.0, 1.0])
    assert np.all((Z >= lower) & (Z <= upper))
    # many inputs: a bounded, seeded choice of corners
    assert base.sample_points(np.zeros(10), np.ones(10)).shape == (97, 10)


def test_a_partition_that_fails_only_at_one_random_point_is_caught():
    # sums to one everywhere except on a thin band that only the random points reach
    Z = base.sample_points(np.array([0.0]), np.array([1.0]))
    z_bad = float(Z[-1, 0])

    def nearly(Zb):
        bump = np.where(np.abs(Zb - z_bad) < 1e-12, 0.25, 0.0)
        return np.hstack([Zb - bump, 1 - Zb])

    with pytest.raises(ValueError, match=r"partition_of_unity: declared, but the features sum "
                                         r"to 0\.75 at z = \[" + repr(z_bad)):
        FunctionBasis(nearly, 0.0, 1.0, partition_of_unity=True)


def test_honest_claims_and_shipped_bases_are_accepted():
    hats = FunctionBasis(lambda Z: np.hstack([Z, 1 - Z]), 0.0, 1.0, partition_of_unity=True)
    assert hats.partition_of_unity
    for b in (HatBasis(-1, 1, np.int64(5)), NormalizedGaussianRBF.grid(-3, 3, np.array([7])),
              TensorProductBasis(HatBasis(0, 1, 3), NormalizedGaussianRBF.grid(0, 2, 4)),
              MultiResolutionRBF(0.0, 1e-300), GaussianRBF.grid([0, 0], [1, 2], [2, 3])):
        assert base.check_basis(b) is b
    assert not MultiResolutionRBF().partition_of_unity


def test_construction_does_not_mutate_the_inputs():
    centres = np.array([[0.0], [0.5], [1.0]])
    widths = np.array([0.3, 0.3, 0.3])
    saved = centres.copy(), widths.copy()
    b = GaussianRBF(centres, widths)
    np.testing.assert_array_equal(centres, saved[0])
    np.testing.assert_array_equal(widths, saved[1])
    assert b.centres is not centres


@pytest.mark.parametrize("basis", [
    HatBasis(-1, 1, 5), MultiResolutionRBF(levels=3), NormalizedGaussianRBF.grid(-1, 1, 4),
    GaussianRBF.grid(-1, 1, 4),
    TensorProductBasis(HatBasis(0, 1, 3), MultiResolutionRBF(levels=2)),
], ids=lambda b: type(b).__name__)
def test_bases_pickle(basis):
    copy = pickle.loads(pickle.dumps(basis))
    Z = base.sample_points(basis.lower, basis.upper)
    np.testing.assert_array_equal(copy(Z), basis(Z))
    assert copy.partition_of_unity == basis.partition_of_unity


def test_a_constant_prior_on_many_inputs_fits_on_a_grid_within_the_limits():
    three = TensorProductBasis(HatBasis(0, 1, 2), HatBasis(0, 1, 2), HatBasis(0, 1, 2))
    assert three.n_features == 8
    num = base.grid_num_within(three, 201, max_points=201 ** 2)
    assert num == 34                                    # 34**3 <= 201**2 < 35**3
    assert base.grid_num_within(three, 201) == 125      # MAX_GRID_POINTS: 125**3 <= 2e6
    big = _big_product()                                # 90000 features, 2 inputs
    n = base.grid_num_within(big, 201)
    entries = big.n_features * big.n_inputs
    assert n ** 2 * entries <= base.MAX_BATCH_ENTRIES < (n + 1) ** 2 * entries
    net = anc.Network(three, inputs=(0, 1, 2), theta0=0.25)
    np.testing.assert_allclose(net([0.3, 0.6, 0.9]), 0.25, atol=1e-9)
    assert math.isclose(net([1.0, 0.0, 1.0]), 0.25, abs_tol=1e-9)
