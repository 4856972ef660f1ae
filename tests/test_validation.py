"""Validation at construction time (issue 4, point 1).

Every public constructor and builder checks its arguments and raises
ValueError or TypeError with a message ``argname: expected ...; received ...``.
The table below holds one bad input per row, as a new user would write it,
with the exception type, a regex for its specific message and the argument
the message must name. A second test checks that no bad input escapes as an
exception from deep inside numpy, scipy or python-control.

Rows marked ``xfail(strict=True)`` need a fix in a module owned elsewhere
(controller.py, simulation.py); their regex is the message to implement.
"""


import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.law import gains
from adaptive_nn_control.baselines._model import equilibrium_input
from adaptive_nn_control.evaluation import comparison_table
from adaptive_nn_control.plants import variants as plant_variants
from adaptive_nn_control.studies.setups import paper as paper_setup
from adaptive_nn_control.bases import (FunctionBasis, GaussianRBF, HatBasis, MultiResolutionRBF,
                                       NormalizedGaussianRBF, TensorProductBasis)

from conftest import bad_input_tests



# -- small, cheap objects the rows build on --------------------------------------------

def plant1():
    return anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1)


def plant2():
    return anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2), n=2)


def ctrl1(**kw):
    return anc.NeuralSMCController(plant1(), None, None, [[0.5]], [[2.0]], **kw)


def ctrl1_net(basis=None, **kw):
    """A 1-state controller with one f network (named 'f0') on ``basis``."""
    net = anc.Network(basis or HatBasis(-1.0, 1.0, 5), inputs=0, rate=1.0)
    return anc.NeuralSMCController(plant1(), [net], None, [[0.5]], [[2.0]], **kw)


def loop1(ctrl=None):
    plant = plant1()
    return anc.closed_loop(plant, ctrl or ctrl1())


def sim1(inputs=None, X0=None, timepts=None, params=None, solver=None, sys=None):
    cl = loop1() if sys is None else sys
    t = np.linspace(0.0, 1.0, 11) if timepts is None else timepts
    U = np.zeros((2, 11)) if inputs is None else inputs
    X = anc.closed_loop_initial_state(cl, [0.0]) if X0 is None else X0
    return anc.simulate(cl, t, U, X, params=params, solver=solver)


def mra():
    return MultiResolutionRBF()


def scenario():
    p = anc.paper_plant()
    return anc.Scenario("s", p, p)


T3 = np.linspace(0.0, 1.0, 3)
PAPER_LOWER, PAPER_UPPER = np.array([[1.0, 0.9], [0.9, 1.0]]), np.array([[1.2, 1.1], [1.1, 1.2]])


def case(id, fn, exc, regex, arg, needs=None):
    """One row: ``fn()`` must raise ``exc`` matching ``regex``, naming ``arg``.

    ``needs`` marks a row whose fix belongs to a module owned elsewhere
    (strict xfail; the regex is the message to implement).
    """
    marks = ()
    if needs:
        marks = pytest.mark.xfail(strict=True, reason=f"needs {needs}")
    return pytest.param(fn, exc, regex, arg, id=id, marks=marks)


VE, TE = ValueError, TypeError
EITHER = (ValueError, TypeError)

CASES = [
    # -- bases: empty, domain, non-finite, wrong types -------------------------------
    case("GaussianRBF-empty-centres", lambda: GaussianRBF([], 1.0), VE,
         r"^centres: expected a non-empty array of shape \(k, n_inputs\); received shape \(0,\)",
         "centres"),
    case("GaussianRBF-negative-width", lambda: GaussianRBF([0.0, 1.0], -1.0), VE,
         r"^widths: expected finite values > 0; received min -1", "widths"),
    case("GaussianRBF-nan-centre", lambda: GaussianRBF([0.0, np.nan], 1.0), VE,
         r"^centres: expected finite values", "centres"),
    case("GaussianRBF-widths-shape", lambda: GaussianRBF([0.0, 1.0, 2.0], [1.0, 2.0]), VE,
         r"^widths: expected a scalar, shape \(3,\) or \(3, 1\); received shape \(2,\)", "widths"),
    case("GaussianRBF-lower-above-upper", lambda: GaussianRBF([0.0, 1.0], 1.0, lower=2, upper=1),
         VE, r"lower, upper: expected a domain with lower < upper in every input; received "
         r"lower=\[2\.0\], upper=\[1\.0\]", "lower"),
    case("GaussianRBF-infinite-domain", lambda: GaussianRBF([0.0], 1.0, lower=-np.inf, upper=1),
         VE, r"lower, upper: expected finite domain bounds; received lower=\[-inf\]", "lower"),
    case("GaussianRBF-string-centres", lambda: GaussianRBF("abc", 1.0), TE,
         r"^centres: expected an array of numbers .*received 'abc'", "centres"),
    case("GaussianRBF-widths-None", lambda: GaussianRBF([0.0, 1.0], None), TE,
         r"^widths: expected a number or an array of numbers > 0; received None", "widths"),
    case("GaussianRBF-single-centre-no-domain", lambda: GaussianRBF([0.5], 1.0), VE,
         r"^lower, upper: the centres span no domain in input\(s\) \[0\].*pass lower and upper",
         "lower"),
    case("GaussianRBF-domain-inputs-mismatch",
         lambda: GaussianRBF([0.0, 1.0], 1.0, lower=[0, 0], upper=[1, 1]), VE,
         r"^lower/upper: expected 1 inputs to match the centres; received 2", "lower"),
    case("GaussianRBF.grid-num-1", lambda: GaussianRBF.grid(0.0, 1.0, 1), VE,
         r"^num: expected an integer >= 2 per input; received \[1\]", "num"),
    case("GaussianRBF.grid-num-string", lambda: GaussianRBF.grid(0.0, 1.0, "5"), TE,
         r"^num: expected an integer >= 2 or one per input; received '5'", "num"),
    case("GaussianRBF.grid-num-per-input-shape",
         lambda: GaussianRBF.grid([0, 0], [1, 1], [3, 3, 3]), VE,
         r"^num: expected an integer or one per input \(shape \(2,\)\); received shape \(3,\)",
         "num"),
    case("GaussianRBF.grid-width-factor-0", lambda: GaussianRBF.grid(0, 1, 5, width_factor=0), VE,
         r"^width_factor: expected a finite value > 0; received 0", "width_factor"),
    case("GaussianRBF.grid-width-factor-string",
         lambda: GaussianRBF.grid(0, 1, 5, width_factor="a"), TE,
         r"^width_factor: expected a finite number > 0; received 'a'", "width_factor"),
    case("GaussianRBF.grid-lower-above-upper", lambda: GaussianRBF.grid(1.0, 0.0, 5), VE,
         r"^lower, upper: expected a domain with lower < upper in every input; received "
         r"lower=\[1\.0\], upper=\[0\.0\]", "lower"),
    case("GaussianRBF.grid-nan-domain", lambda: GaussianRBF.grid(np.nan, 0.0, 5), VE,
         r"^lower, upper: expected finite domain bounds", "lower"),
    case("NormalizedGaussianRBF.grid-empty-domain",
         lambda: NormalizedGaussianRBF.grid(1.0, 1.0, 5), VE,
         r"^lower, upper: expected a domain with lower < upper", "lower"),
    case("HatBasis-num-1", lambda: HatBasis(0.0, 1.0, 1), VE,
         r"^num: expected an integer >= 2; received 1", "num"),
    case("HatBasis-num-float", lambda: HatBasis(0.0, 1.0, 3.0), TE,
         r"^num: expected an integer >= 2; received 3\.0 \(float\)", "num"),
    case("HatBasis-lower-above-upper", lambda: HatBasis(1.0, 0.0, 3), VE,
         r"^HatBasis: lower, upper: expected a domain with lower < upper", "lower"),
    case("HatBasis-two-inputs", lambda: HatBasis([0, 0], [1, 1], 3), VE,
         r"^HatBasis: lower, upper: expected scalars \(one input\); received 2 inputs", "lower"),
    case("HatBasis-nan-upper", lambda: HatBasis(0.0, np.nan, 3), VE,
         r"^HatBasis: lower, upper: expected finite domain bounds; received lower=\[0\.0\], "
         r"upper=\[nan\]", "upper"),
    case("HatBasis-None-lower", lambda: HatBasis(None, 1.0, 3), TE,
         r"^lower: expected a number or a 1-D array of numbers \(the domain\); received None",
         "lower"),
    case("MultiResolutionRBF-levels-0", lambda: MultiResolutionRBF(levels=0), VE,
         r"^levels: expected an integer >= 1; received 0", "levels"),
    case("MultiResolutionRBF-levels-bool", lambda: MultiResolutionRBF(levels=True), TE,
         r"^levels: expected an integer >= 1; received True", "levels"),
    case("MultiResolutionRBF-width-factor-negative",
         lambda: MultiResolutionRBF(width_factor=-1), VE,
         r"^width_factor: expected a finite value > 0; received -1", "width_factor"),
    case("MultiResolutionRBF-width-factor-string",
         lambda: MultiResolutionRBF(width_factor="x"), TE,
         r"^width_factor: expected a finite number > 0; received 'x'", "width_factor"),
    case("MultiResolutionRBF-lower-above-upper", lambda: MultiResolutionRBF(8.0, -8.0), VE,
         r"^MultiResolutionRBF: lower, upper: expected a domain with lower < upper in every "
         r"input; received lower=\[8\.0\], upper=\[-8\.0\]", "lower"),
    case("MultiResolutionRBF-infinite", lambda: MultiResolutionRBF(-np.inf, 8.0), VE,
         r"lower, upper: expected finite domain bounds; received lower=\[-inf\], "
         r"upper=\[8\.0\]", "lower"),
    case("MultiResolutionRBF-vector-domain", lambda: MultiResolutionRBF([0, 1], [2, 3]), VE,
         r"^MultiResolutionRBF: lower, upper: expected scalars \(one input\)", "lower"),
    case("MultiResolutionRBF-string-lower", lambda: MultiResolutionRBF("a", 1.0), TE,
         r"^lower: expected a number .*received 'a'", "lower"),
    case("TensorProductBasis-one-factor", lambda: TensorProductBasis(HatBasis(0, 1, 3)), TE,
         r"^TensorProductBasis: factors: expected two or more Basis instances; received "
         r"\['HatBasis'\]", "factors"),
    case("TensorProductBasis-non-basis", lambda: TensorProductBasis(HatBasis(0, 1, 3), 3), TE,
         r"factors: expected two or more Basis instances; received \['HatBasis', 'int'\]",
         "factors"),
    case("FunctionBasis-not-callable", lambda: FunctionBasis(3, 0.0, 1.0), TE,
         r"^func: expected a callable; received int", "func"),
    case("FunctionBasis-empty", lambda: FunctionBasis(lambda Z: np.zeros((Z.shape[0], 0)), 0, 1),
         VE, r"^func: expected an array of shape \(N, n_features\) with n_features >= 1 .*"
         r"received shape \(35, 0\)", "func"),
    case("FunctionBasis-non-finite", lambda: FunctionBasis(lambda Z: np.hstack([Z, Z + np.inf]),
                                                           0, 1), VE,
         r"^func: expected finite features; feature 1 is inf at z = \[0\.0\]", "func"),
    case("FunctionBasis-1d-result", lambda: FunctionBasis(lambda Z: Z[:, 0], 0, 1), VE,
         r"^func: expected an array of shape \(N, n_features\).*received shape \(35,\)",
         "func"),
    case("FunctionBasis-raises", lambda: FunctionBasis(lambda Z: Z[:, 5], 0, 1), VE,
         r"^func: failed on a batch of shape \(35, 1\) \(first point z = \[0\.0\]\): index 5 "
         r"is out of bounds", "func"),
    case("Basis-call-wrong-shape", lambda: mra()(np.zeros((2, 3))), VE,
         r"^MultiResolutionRBF: z: expected a point of 1 inputs or a batch of shape \(N, 1\); "
         r"received shape \(2, 3\)", "z"),
    case("Basis-call-string", lambda: mra()("a"), TE,
         r"^z: expected a point or a batch of points \(numbers\); received 'a'", "z"),
    case("Basis-call-nan", lambda: mra()(np.nan), VE,
         r"^z: expected finite values; received nan", "z"),

    # -- networks -------------------------------------------------------------------
    case("Network-basis-None", lambda: anc.Network(None), TE,
         r"^basis: expected an adaptive_nn_control\.bases\.Basis; received NoneType", "basis"),
    case("Network-inputs-count", lambda: anc.Network(mra(), inputs=(0, 1)), VE,
         r"^inputs: the basis takes 1 input\(s\); received 2: \(0, 1\)", "inputs"),
    case("Network-inputs-float", lambda: anc.Network(mra(), inputs=1.5), TE,
         r"^inputs: expected a state index, a state label or a sequence of them; received 1\.5",
         "inputs"),
    case("Network-inputs-bool", lambda: anc.Network(mra(), inputs=True), TE,
         r"^inputs: expected state indices or labels; received True", "inputs"),
    case("Network-theta0-shape", lambda: anc.Network(mra(), theta0=np.zeros(3)), VE,
         r"^theta0: expected shape \(32,\); received \(3,\)", "theta0"),
    case("Network-theta0-nan", lambda: anc.Network(mra(), theta0=np.nan), VE,
         r"^theta0: expected a finite number; received nan", "theta0"),
    case("Network-theta0-inf-array", lambda: anc.Network(mra(), theta0=np.full(32, np.inf)), VE,
         r"^theta0: every prior weight must be finite", "theta0"),
    case("Network-theta0-string", lambda: anc.Network(mra(), theta0="a"), TE,
         r"^theta0: expected None, a number or an array of 32 weights; received 'a'", "theta0"),
    case("Network-rate-negative", lambda: anc.Network(mra(), rate=-1), VE,
         r"^rate: expected a finite number >= 0; received -1", "rate"),
    case("Network-rate-nan", lambda: anc.Network(mra(), rate=np.nan), VE,
         r"^rate: expected a finite number >= 0; received nan", "rate"),
    case("Network-rate-bool", lambda: anc.Network(mra(), rate=True), TE,
         r"^rate: expected a finite number >= 0; received True \(a bool is not a number",
         "rate"),
    case("Network-name", lambda: anc.Network(mra(), name="1x"), VE,
         r"^name: expected an identifier-like string; received '1x'", "name"),
    case("fit_weights-basis", lambda: anc.fit_weights(3, 1.0), TE,
         r"^basis: expected an adaptive_nn_control\.bases\.Basis; received int", "basis"),
    case("fit_weights-func-string", lambda: anc.fit_weights(mra(), "a"), TE,
         r"^func: expected a callable of Z \(shape \(N, 1\)\) or a number; received str", "func"),
    case("fit_weights-func-nan", lambda: anc.fit_weights(mra(), np.nan), VE,
         r"^func: expected a finite constant; received nan", "func"),
    case("fit_weights-func-length", lambda: anc.fit_weights(mra(), lambda Z: np.zeros(3)), VE,
         r"^func: expected 201 values for 201 points; received shape \(3,\)", "func"),
    case("fit_weights-num-1", lambda: anc.fit_weights(mra(), lambda Z: Z[:, 0], num=1), VE,
         r"^num: expected an integer >= 2 \(grid points per input\); received 1", "num"),
    case("fit_weights-no-points", lambda: anc.fit_weights(mra(), 1.0, points=[]), VE,
         r"^points: expected a non-empty array of shape \(N, 1\); received shape \(0,\)",
         "points"),

    # -- plants: shapes of f and G against n, labels, non-finite ---------------------
    case("plant-f-shape", lambda: anc.control_affine_plant(lambda x: np.zeros(3),
                                                           lambda x: np.eye(2), n=2), VE,
         r"^f: expected shape \(2,\) for n = 2; received \(3,\)", "f"),
    case("plant-G-shape", lambda: anc.control_affine_plant(lambda x: -x, lambda x: np.eye(3),
                                                           n=2), VE,
         r"^G: expected shape \(2, 2\) for n = 2; received \(3, 3\)", "G"),
    case("plant-G-vector", lambda: anc.control_affine_plant(lambda x: -x, lambda x: np.ones(2),
                                                            n=2), VE,
         r"^G: expected shape \(2, 2\) for n = 2; received \(2,\)", "G"),
    case("plant-f-nan", lambda: anc.control_affine_plant(lambda x: x + np.nan,
                                                         lambda x: np.eye(2), n=2), VE,
         r"^f: returned non-finite values at x = \[0\.0, 0\.0\]", "f"),
    case("plant-G-inf", lambda: anc.control_affine_plant(lambda x: -x,
                                                         lambda x: np.full((2, 2), np.inf), n=2),
         VE, r"^G: returned non-finite values at x = \[0\.0, 0\.0\]", "G"),
    case("plant-f-not-callable", lambda: anc.control_affine_plant(3.0, lambda x: np.eye(2), n=2),
         TE, r"^f: expected a callable; received float", "f"),
    case("plant-f-four-arguments", lambda: anc.control_affine_plant(
        lambda a, b, c, d: a, lambda x: np.eye(2), n=2), TE,
         r"^f: expected a callable of \(x\), \(x, params\) or \(t, x, params\); received one "
         r"with 4 required arguments", "f"),
    case("plant-f-raises", lambda: anc.control_affine_plant(lambda x: x[5], lambda x: np.eye(2),
                                                            n=2), VE,
         r"^f: failed when called as f\(x\) at x = \[0\.0, 0\.0\]: IndexError: index 5 is "
         r"out of bounds",
         "f"),
    case("plant-n-0", lambda: anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2), n=0),
         VE, r"^n: expected an integer >= 1; received 0", "n"),
    case("plant-n-float", lambda: anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2),
                                                           n=2.0), VE,
         r"^n: expected an integer >= 1; received 2\.0", "n"),
    case("plant-n-unknown", lambda: anc.control_affine_plant(lambda x: -x, lambda x: np.eye(2)),
         VE, r"^n: give n, states or x_probe", "n"),
    case("plant-states-count", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, states=["a"]), VE,
         r"^states, inputs: expected 2 labels each; received 1 and 2", "states"),
    case("plant-states-string", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, states="ab"), VE,
         r"^states, inputs: expected 2 labels each; received 1 and 2", "states"),
    case("plant-states-duplicate", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, states=["a", "a"]), VE,
         r"^states: expected unique labels; received \['a'\] more than once", "states"),
    case("plant-states-not-strings", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, states=[1, 2]), TE,
         r"^states: expected non-empty string labels; received 1", "states"),
    case("plant-inputs-count", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, inputs=["a"]), VE,
         r"^states, inputs: expected 2 labels each; received 2 and 1", "inputs"),
    case("plant-states-equal-inputs", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(1), n=1, states=["u"], inputs=["u"]), VE,
         r"^states, inputs: expected distinct labels; both contain \['u'\]", "inputs"),
    case("plant-x_probe-shape", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, x_probe=[0, 0, 0]), VE,
         r"^x_probe: expected shape \(2,\); received \(3,\)", "x_probe"),
    case("plant-x_probe-nan", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, x_probe=[0, np.nan]), VE,
         r"^x_probe: expected finite values; received \[0\.0, nan\]", "x_probe"),
    case("plant-params-list", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, params=[1]), TE,
         r"^params: expected a dict; received list", "params"),
    case("plant-truth-list", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, truth=[1]), TE,
         r"^truth: expected a dict of named functions; received list", "truth"),
    case("plant-name-int", lambda: anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(2), n=2, name=3), TE,
         r"^name: expected a non-empty string; received 3", "name"),
    case("paper_plant-name", lambda: anc.paper_plant(name=""), TE,
         r"^name: expected a non-empty string; received ''", "name"),

    # -- gains: bounds, pairing, M-matrix, sliding_control -----------------------------
    case("find_pairing-bounds-not-square", lambda: anc.find_pairing(np.ones((2, 3)),
                                                                    np.ones((2, 3))), VE,
         r"^G_lower: expected shape \(n, n\); received \(2, 3\)", "G_lower"),
    case("find_pairing-lower-above-upper",
         lambda: anc.find_pairing([[1.0, 0.3], [0.0, 1.0]], [[2.0, 0.2], [0.1, 2.0]]), VE,
         r"^G_lower, G_upper: expected lower <= upper in every entry; received bounds for "
         r"G\[0,1\]: lower 0\.3 > upper 0\.2", "G_lower"),
    case("find_pairing-nan-bound", lambda: anc.find_pairing([[np.nan]], [[1.0]]), VE,
         r"^G_lower\[0,0\]: expected a finite bound; received nan", "G_lower"),
    case("find_pairing-inf-upper", lambda: anc.find_pairing([[1.0]], [[np.inf]]), VE,
         r"^G_upper\[0,0\]: expected a finite bound; received inf", "G_upper"),
    case("find_pairing-string-bounds", lambda: anc.find_pairing("a", "b"), TE,
         r"^G_lower: expected an \(n, n\) array of numbers; received 'a'", "G_lower"),
    case("find_pairing-ragged-bounds", lambda: anc.find_pairing([[1, 2], [3]], [[1, 2], [3, 4]]),
         TE, r"^G_lower: expected an \(n, n\) array of numbers; received \[\[1, 2\], \[3\]\]",
         "G_lower"),
    case("find_pairing-diagonal-contains-0", lambda: anc.find_pairing([[-1.0]], [[1.0]]), VE,
         r"^G_lower, G_upper: M-matrix condition fails for every pairing: every pairing has a "
         r"paired interval that contains 0 \(e\.g\. pairing \[0\]: G\[0,0\] in \[-1, 1\]\)",
         "G_lower"),
    case("find_pairing-given-pairing-diagonal-contains-0",
         lambda: anc.find_pairing([[-1.0, 0.1], [0.2, 1.0]], [[1.0, 0.3], [0.4, 2.0]],
                                  pairing=(0, 1)), VE,
         r"^G_lower, G_upper: M-matrix condition fails for pairing \[0, 1\]: the paired interval "
         r"G\[0,0\] in \[-1, 1\] contains 0", "G_lower"),
    case("find_pairing-m-matrix-every-pairing",
         lambda: anc.find_pairing(np.ones((2, 2)), 2 * np.ones((2, 2))), VE,
         r"^G_lower, G_upper: M-matrix condition fails for every pairing: the closest pairing "
         r"\[0, 1\] \(row j driven by input p\[j\]\) has Jacobi spectral radius 2, needs < 1 "
         r"\(too large by 1\)", "G_lower"),
    case("find_pairing-m-matrix-closest-with-zero-pairings",
         lambda: anc.find_pairing([[1.0, 0.9], [-1.0, 1.0]], [[2.0, 2.0], [1.0, 2.0]]), VE,
         r"fails for every pairing: the closest pairing \[0, 1\] .*spectral radius 1\.414.*"
         r"too large by 0\.414.*1 other pairing\(s\) have a paired interval that contains 0",
         "G_lower"),
    case("find_pairing-m-matrix-given-pairing",
         lambda: anc.find_pairing(PAPER_LOWER, PAPER_UPPER, pairing=(1, 0)), VE,
         r"^G_lower, G_upper: M-matrix condition fails for pairing \[1, 0\]: the pairing "
         r"\[1, 0\] .*spectral radius", "G_lower"),
    case("find_pairing-not-a-permutation",
         lambda: anc.find_pairing(np.eye(2), 2 * np.eye(2), pairing=(0, 0)), VE,
         r"^pairing: expected a permutation of 0\.\.1; received \[0, 0\]", "pairing"),
    case("find_pairing-pairing-string",
         lambda: anc.find_pairing(np.eye(2), 2 * np.eye(2), pairing="best"), VE,
         r"^pairing: expected 'auto' or a permutation; received 'best'", "pairing"),
    case("find_pairing-pairing-float",
         lambda: anc.find_pairing(np.eye(2), 2 * np.eye(2), pairing=3.5), TE,
         r"^pairing: expected 'auto' or a sequence of ints; received 3\.5", "pairing"),
    case("check_bounds-shape-against-n",
         lambda: gains.check_bounds(np.ones((2, 2)), np.ones((2, 2)), n=3), VE,
         r"^G_lower: expected shape \(3, 3\); received \(2, 2\)", "G_lower"),
    case("comparison_matrix-pairing-out-of-range",
         lambda: anc.comparison_matrix(np.eye(2), np.eye(2), (0, 5)), VE,
         r"^pairing: expected a permutation of 0\.\.1; received \[0, 5\]", "pairing"),
    case("m_matrix_margin-zero-diagonal", lambda: anc.m_matrix_margin(np.zeros((2, 2))), VE,
         r"^M: expected a positive diagonal \(a comparison matrix\); received diagonal "
         r"\[0\.0, 0\.0\]", "M"),
    case("m_matrix_margin-string", lambda: anc.m_matrix_margin("a"), TE,
         r"^M: expected an \(n, n\) array of numbers; received 'a'", "M"),
    case("sliding_control-eps-0", lambda: anc.sliding_control(
        np.ones(1), np.ones(2), np.ones((1, 2)), 0.0, np.eye(1), [0], [1.0]), VE,
         r"^eps: expected a finite number > 0; received 0\.0", "eps"),
    case("sliding_control-eps-negative", lambda: anc.sliding_control(
        np.ones(1), np.ones(2), np.ones((1, 2)), -1.0, np.eye(1), [0], [1.0]), VE,
         r"^eps: expected a finite number > 0; received -1\.0", "eps"),
    case("sliding_control-delta-0", lambda: anc.sliding_control(
        np.ones(1), np.ones(2), np.ones((1, 2)), 0.1, np.eye(1), [0], [1.0], delta=0), VE,
         r"^delta: expected a finite number > 0; received 0", "delta"),
    case("sliding_control-q-length", lambda: anc.sliding_control(
        np.ones(2), np.ones(2), np.ones((2, 3)), 0.1, np.eye(2), [0, 1], [1.0, 1.0]), VE,
         r"^q: expected shape \(3,\); received \(2,\)", "q"),
    case("sliding_control-psi-negative", lambda: anc.sliding_control(
        np.ones(1), np.ones(2), -np.ones((1, 2)), 0.1, np.eye(1), [0], [1.0]), VE,
         r"^psi: expected values >= 0; received min -1", "psi"),
    case("sliding_control-s-nan", lambda: anc.sliding_control(
        np.array([np.nan]), np.ones(2), np.ones((1, 2)), 0.1, np.eye(1), [0], [1.0]), VE,
         r"^s: expected finite values; received \[nan\]", "s"),

    # -- controller: tunables, bounds, networks ----------------------------------------
    case("controller-eps-0", lambda: ctrl1(eps=0), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0; received 0", "eps"),
    case("controller-eps-negative", lambda: ctrl1(eps=-1), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0; received -1", "eps"),
    case("controller-eps-nan", lambda: ctrl1(eps=np.nan), VE,
         r"^params\['nsmc_eps'\]: expected finite values; received nan", "eps"),
    case("controller-eps-string", lambda: ctrl1(eps="a"), TE,
         r"^params\['nsmc_eps'\]: expected a number or an array of numbers; received 'a' "
         r"\(a string is not converted\)", "eps"),
    case("controller-sigma-negative", lambda: ctrl1(sigma=-0.1), VE,
         r"^params\['nsmc_sigma'\]: expected values >= 0\.0; received -0\.1", "sigma"),
    case("controller-gamma_psi-negative", lambda: ctrl1(gamma_psi=-1), VE,
         r"^params\['nsmc_gamma_psi'\]: expected values >= 0\.0; received -1", "gamma_psi"),
    case("controller-gamma_psi-shape", lambda: ctrl1(gamma_psi=np.ones(3)), VE,
         r"^params\['nsmc_gamma_psi'\]: expected a scalar or shape \(1, 2\); received shape "
         r"\(3,\)", "gamma_psi"),
    case("controller-psi0-negative", lambda: ctrl1(psi0=-1), VE,
         r"^params\['nsmc_psi0'\]: expected values >= 0\.0; received -1", "psi0"),
    case("controller-c-0", lambda: ctrl1(c=0), VE,
         r"^params\['nsmc_c'\]: expected values > 0\.0; received 0", "nsmc_c"),
    case("controller-c-shape", lambda: ctrl1(c=[1, 2]), VE,
         r"^params\['nsmc_c'\]: expected a scalar or shape \(1,\); received shape \(2,\)",
         "nsmc_c"),
    case("controller-k-negative", lambda: ctrl1(k=-1), VE,
         r"^params\['nsmc_k'\]: expected values > 0\.0; received -1", "nsmc_k"),
    case("controller-delta-0", lambda: ctrl1(delta=0), VE,
         r"^params\['nsmc_delta'\]: expected values > 0\.0; received 0", "delta"),
    case("controller-network-rate-negative",
         lambda: ctrl1_net().law.parse_params({"nsmc_rate_f0": -1.0}), VE,
         r"^params\['nsmc_rate_f0'\]: expected values >= 0\.0; received -1\.0", "rate_f0"),
    case("controller-sliding", lambda: ctrl1(sliding="fast"), VE,
         r"^sliding: expected one of \('exact', 'smooth', 'off'\); received 'fast'", "sliding"),
    case("controller-pairing", lambda: ctrl1(pairing=(1,)), VE,
         r"^pairing: expected a permutation of 0\.\.0; received \[1\]", "pairing"),
    case("controller-no-bounds", lambda: anc.NeuralSMCController(plant1()), VE,
         r"^G_lower, G_upper: known bounds on G are required", "G_lower"),
    case("controller-bounds-shape-against-n", lambda: anc.NeuralSMCController(
        plant1(), None, None, np.ones((2, 2)), np.ones((2, 2))), VE,
         r"^G_lower: expected shape \(1, 1\); received \(2, 2\)", "G_lower"),
    case("controller-lower-above-upper", lambda: anc.NeuralSMCController(
        plant1(), None, None, [[2.0]], [[1.0]]), VE,
         r"^G_lower, G_upper: expected lower <= upper in every entry; received bounds for "
         r"G\[0,0\]: lower 2 > upper 1", "G_upper"),
    case("controller-diagonal-contains-0", lambda: anc.NeuralSMCController(
        plant1(), None, None, [[-1.0]], [[1.0]]), VE,
         r"^G_lower, G_upper: M-matrix condition fails for every pairing: .*contains 0", "G_lower"),
    case("controller-m-matrix", lambda: anc.NeuralSMCController(
        plant2(), None, None, PAPER_LOWER, PAPER_UPPER), VE,
         r"^G_lower, G_upper: M-matrix condition fails for every pairing: the closest pairing "
         r"\[0, 1\] .*spectral radius 1\.1.*too large by 0\.1", "G_lower"),
    case("controller-nan-bounds", lambda: anc.NeuralSMCController(
        plant1(), None, None, [[np.nan]], [[1.0]]), VE,
         r"^G_lower\[0,0\]: expected a finite bound; received nan", "G_lower"),
    case("controller-plant-None", lambda: anc.NeuralSMCController(None, None, None, [[1.0]],
                                                                  [[2.0]]), TE,
         r"^plant: expected a control\.NonlinearIOSystem; received NoneType", "plant"),
    case("controller-f_nets-length", lambda: anc.NeuralSMCController(
        plant1(), [None, None], None, [[1.0]], [[2.0]]), VE,
         r"^f_nets: expected a list of 1 entries \(one per row of f\); received list of length 2",
         "f_nets"),
    case("controller-f_nets-entry-type", lambda: anc.NeuralSMCController(
        plant1(), [3], None, [[1.0]], [[2.0]]), TE,
         r"^f_nets\[0\]: expected None, a Network or a list of Networks; received int", "f_nets"),
    case("controller-G_nets-shape", lambda: anc.NeuralSMCController(
        plant1(), None, [None], [[1.0]], [[2.0]]), VE,
         r"^G_nets: expected a nested list of shape \(1, 1\)", "G_nets"),
    case("controller-network-input-out-of-range", lambda: anc.NeuralSMCController(
        plant1(), [anc.Network(mra(), inputs=3)], None, [[1.0]], [[2.0]]), VE,
         r"^network 'f0': input index 3 out of range 0\.\.0", "input"),
    case("controller-network-input-label", lambda: anc.NeuralSMCController(
        plant1(), [anc.Network(mra(), inputs="q")], None, [[1.0]], [[2.0]]), VE,
         r"^network 'f0': input 'q' is not a plant state; states are \['x\[0\]'\]", "input"),
    case("controller-name", lambda: ctrl1(name="1a"), VE,
         r"^name: expected an identifier-like string; received '1a'", "name"),
    case("controller-f0-shape", lambda: ctrl1(f0=lambda x: np.zeros(3)), VE,
         r"^f0: expected shape \(1,\) for n = 1; received \(3,\) at x = \[0\.0\]", "f0"),
    case("controller-G0-not-callable", lambda: ctrl1(G0=3), TE,
         r"^G0: expected a callable of x; received int", "G0"),
    case("controller-duplicate-network-names", lambda: anc.NeuralSMCController(
        plant1(), [[anc.Network(mra(), name="a"), anc.Network(mra(), name="a")]], None,
        [[1.0]], [[2.0]]), VE, r"^networks: names must be unique; repeated: \['a'\]", "names"),
    case("controller-theta0-outside-projection-box", lambda: anc.NeuralSMCController(
        plant1(), None, [[anc.Network(HatBasis(-1, 1, 3), theta0=5.0)]], [[1.0]], [[2.0]]), VE,
         r"^theta0: the prior weights of \['g00'\] lie outside the projection box", "theta0"),
    case("controller-unknown-keyword", lambda: ctrl1(epsilon=0.1), TE,
         r"unexpected keyword argument 'epsilon'", "epsilon"),
    case("create_neural_smc_iosystem-plant", lambda: anc.create_neural_smc_iosystem("plant"), TE,
         r"^plant: expected a control\.NonlinearIOSystem; received str", "plant"),
    case("create_neural_smc_iosystem-eps", lambda: anc.create_neural_smc_iosystem(
        plant1(), G_lower=[[1.0]], G_upper=[[2.0]], eps=0), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0; received 0", "eps"),
    case("closed_loop-ctrl", lambda: anc.closed_loop(plant1(), 3), TE,
         r"^ctrl: expected a NeuralSMCController or another control block; received int", "ctrl"),
    case("closed_loop-plant", lambda: anc.closed_loop(3, ctrl1()), TE,
         r"^plant: expected a control\.NonlinearIOSystem; received int", "plant"),
    case("closed_loop-ctrl-built-for-another-plant",
         lambda: anc.closed_loop(anc.paper_plant(), ctrl1()), VE,
         r"^plant: its signal labels differ from those the controller was built for", "plant"),
    case("fused_closed_loop-ctrl", lambda: anc.fused_closed_loop(plant1(), 3), TE,
         r"^ctrl: expected a NeuralSMCController; received int", "ctrl"),

    # -- initial state: shape, non-finite, inside the basis domains ----------------------
    case("closed_loop_initial_state-x0-shape",
         lambda: anc.closed_loop_initial_state(loop1(), [0.0, 0.0]), VE,
         r"^plant_x0: expected shape \(1,\) for block 'plant'; received \(2,\)", "plant_x0"),
    case("closed_loop_initial_state-x0-nan",
         lambda: anc.closed_loop_initial_state(loop1(), [np.nan]), VE,
         r"^plant_x0: expected finite values; received \[nan\]", "plant_x0"),
    case("closed_loop_initial_state-clsys", lambda: anc.closed_loop_initial_state(plant1(), [0.0]),
         TE, r"^clsys: expected an interconnected system", "clsys"),
    case("closed_loop_initial_state-params-unknown", lambda: anc.closed_loop_initial_state(
        loop1(), [0.0], params={"nsmc_bogus": 1}), VE,
         r"^params: unknown controller parameter\(s\) \['nsmc_bogus'\]", "nsmc_bogus"),
    case("closed_loop_initial_state-x0-string",
         lambda: anc.closed_loop_initial_state(loop1(), "a"), EITHER,
         r"^plant_x0: expected .*numbers.*received 'a'", "plant_x0"),
    case("closed_loop_initial_state-x0-outside-basis-domain",
         lambda: anc.closed_loop_initial_state(loop1(ctrl1_net()), [5.0]), VE,
         r"x0.*outside.*domain", "x0"),
    case("paper_example-x0-outside-basis-domain",
         lambda: anc.paper_example(T=0.1, x0=(10.0, 0.0)), VE,
         r"x0.*outside.*domain", "x0"),

    # -- params overrides: unknown keys, wrong shapes --------------------------------------
    case("params-unknown-key", lambda: ctrl1().law.parse_params({"nsmc_epsilon": 0.1}), VE,
         r"^params: unknown controller parameter\(s\) \['nsmc_epsilon'\]; known: "
         r"\['nsmc_c', ", "nsmc_epsilon"),
    case("params-eps-0", lambda: ctrl1().law.parse_params({"nsmc_eps": 0.0}), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0; received 0\.0", "nsmc_eps"),
    case("params-sigma-negative", lambda: ctrl1().law.parse_params({"nsmc_sigma": -1.0}), VE,
         r"^params\['nsmc_sigma'\]: expected values >= 0\.0; received -1\.0", "nsmc_sigma"),
    case("params-c-shape", lambda: ctrl1().law.parse_params({"nsmc_c": [1.0, 2.0]}), VE,
         r"^params\['nsmc_c'\]: expected a scalar or shape \(1,\); received shape \(2,\)",
         "nsmc_c"),
    case("params-gamma_psi-shape",
         lambda: ctrl1().law.parse_params({"nsmc_gamma_psi": np.ones((2, 2))}), VE,
         r"^params\['nsmc_gamma_psi'\]: expected a scalar or shape \(1, 2\); received shape "
         r"\(2, 2\)", "nsmc_gamma_psi"),
    case("params-eps-vector", lambda: ctrl1().law.parse_params({"nsmc_eps": [0.1, 0.2]}), VE,
         r"^params\['nsmc_eps'\]: expected a scalar or shape \(\); received shape \(2,\)",
         "nsmc_eps"),
    case("params-eps-string", lambda: ctrl1().law.parse_params({"nsmc_eps": "a"}), TE,
         r"^params\['nsmc_eps'\]: expected a number or an array of numbers; received 'a'",
         "nsmc_eps"),
    case("params-psi0-nan", lambda: ctrl1().law.parse_params({"nsmc_psi0": np.nan}), VE,
         r"^params\['nsmc_psi0'\]: expected finite values", "nsmc_psi0"),
    case("params-initial_state-shape",
         lambda: ctrl1().initial_state({"nsmc_psi0": [1.0, 2.0, 3.0]}), VE,
         r"^params\['nsmc_psi0'\]: expected a scalar or shape \(1, 2\); received shape \(3,\)",
         "nsmc_psi0"),
    case("params-simulate-unknown-key", lambda: sim1(params={"nsmc_epsx": 1.0}), VE,
         r"^params: unknown controller parameter\(s\) \['nsmc_epsx'\]", "nsmc_epsx"),
    case("params-simulate-eps-0", lambda: sim1(params={"nsmc_eps": 0.0}), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0", "nsmc_eps"),
    case("params-simulate-unprefixed-key", lambda: sim1(params={"eps": 1.0}), VE,
         r"^params: unknown parameter\(s\) \['eps'\].*'nsmc_eps'", "eps"),

    # -- simulate: references and X0 of the wrong length ------------------------------------
    case("simulate-references-rows", lambda: sim1(inputs=np.zeros((3, 11))), VE,
         r"^inputs: expected shape \(2, 11\).*received shape \(3, 11\)", "inputs"),
    case("simulate-references-columns", lambda: sim1(inputs=np.zeros((2, 5))), VE,
         r"^inputs: expected shape \(2, 11\).*received shape \(2, 5\)", "inputs"),
    case("simulate-references-nan", lambda: sim1(inputs=np.full((2, 11), np.nan)), VE,
         r"^inputs: expected finite values", "inputs"),
    case("simulate-X0-length", lambda: sim1(X0=np.zeros(2)), VE,
         r"^X0: expected shape \(\d+,\).*received shape \(2,\)", "X0"),
    case("simulate-X0-nan", lambda: sim1(X0=np.full(loop1().nstates, np.nan)), VE,
         r"^X0: expected finite values", "X0"),
    case("simulate-timepts-decreasing", lambda: sim1(timepts=np.linspace(1.0, 0.0, 11)), VE,
         r"^timepts: expected strictly increasing", "timepts"),
    case("simulate-sys", lambda: anc.simulate(3, [0.0, 1.0], np.zeros((2, 2)), np.zeros(2)), TE,
         r"^sys: expected a control\.NonlinearIOSystem; received int", "sys"),
    case("simulate-solver-method", lambda: sim1(solver={"method": "Euler"}), VE,
         r"^solver\['method'\]: expected one of .*RK45.*received 'Euler'", "method"),

    # -- the paper's example builders -----------------------------------------------------
    case("paper_bounds-margin-1.5", lambda: anc.paper_bounds(1.5), VE,
         r"^margin: expected 0 <= margin < 1 \(or a \(lower, upper\) pair of them\); received 1\.5",
         "margin"),
    case("paper_bounds-margin-negative", lambda: anc.paper_bounds(-0.1), VE,
         r"^margin: expected 0 <= margin < 1 .*received -0\.1", "margin"),
    case("paper_bounds-margin-string", lambda: anc.paper_bounds("a"), TE,
         r"^margin: expected 0 <= margin < 1 .*received 'a'", "margin"),
    case("paper_bounds-margin-three", lambda: anc.paper_bounds((0.1, 0.1, 0.1)), VE,
         r"^margin: expected 0 <= margin < 1 .*received 3 values", "margin"),
    case("paper_bounds-domain-reversed", lambda: anc.paper_bounds(domain=(8.0, -8.0)), VE,
         r"^domain: expected finite lower < upper; received \(8\.0, -8\.0\)", "domain"),
    case("paper_bounds-domain-nan", lambda: anc.paper_bounds(domain=(np.nan, 8.0)), VE,
         r"^domain: expected finite lower < upper", "domain"),
    case("paper_bounds-domain-scalar", lambda: anc.paper_bounds(domain=8.0), TE,
         r"^domain: expected a pair \(lower, upper\) of numbers; received 8\.0", "domain"),
    case("paper_bounds-wrong-plant", lambda: anc.paper_bounds(plant=plant1()), TE,
         r"^plant: expected the paper's plant \(2 states, truth functions", "plant"),
    case("paper_controller-eps-0", lambda: anc.paper_controller(eps=0), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0; received 0", "eps"),
    case("paper_controller-sigma-negative", lambda: anc.paper_controller(sigma=-1), VE,
         r"^params\['nsmc_sigma'\]: expected values >= 0\.0; received -1", "sigma"),
    case("paper_controller-rate_f-negative", lambda: anc.paper_controller(rate_f=-1), VE,
         r"^rate_f: expected a finite number >= 0; received -1", "rate_f"),
    case("paper_controller-rate_g-nan", lambda: anc.paper_controller(rate_g=np.nan), VE,
         r"^rate_g: expected a finite number >= 0; received nan", "rate_g"),
    case("paper_controller-bound_margin", lambda: anc.paper_controller(bound_margin=2), VE,
         r"^bound_margin: expected 0 <= margin < 1 .*received 2", "bound_margin"),
    case("paper_controller-basis-type", lambda: anc.paper_controller(basis=3), TE,
         r"^basis: expected an adaptive_nn_control\.bases\.Basis; received int", "basis"),
    case("paper_controller-basis-two-inputs", lambda: anc.paper_controller(
        basis=TensorProductBasis(HatBasis(0, 1, 3), HatBasis(0, 1, 3))), VE,
         r"^basis: expected a basis of one input .*received one of 2 inputs", "basis"),
    case("paper_controller-wrong-plant", lambda: anc.paper_controller(plant=plant1()), TE,
         r"^plant: expected the paper's plant .*received ControlAffinePlant with 1 states",
         "plant"),
    case("paper_example-T-0", lambda: anc.paper_example(T=0), VE,
         r"^T: expected a final time > 0; received 0", "T"),
    case("paper_example-T-string", lambda: anc.paper_example(T="60"), TE,
         r"^T: expected a finite number > 0; received '60'", "T"),
    case("paper_example-dt-above-T", lambda: anc.paper_example(T=1.0, dt=2.0), VE,
         r"^dt: expected 0 < dt <= T; received 2\.0", "dt"),
    case("paper_example-dt-negative", lambda: anc.paper_example(T=1.0, dt=-0.1), VE,
         r"^dt: expected 0 < dt <= T; received -0\.1", "dt"),
    case("paper_example-x0-length", lambda: anc.paper_example(T=1.0, x0=(0.5,)), VE,
         r"^x0: expected the initial plant state \(x, z\), shape \(2,\); received shape \(1,\)",
         "x0"),
    case("paper_example-x0-nan", lambda: anc.paper_example(T=1.0, x0=(np.nan, 0.0)), VE,
         r"^x0: expected finite values; received \[nan, 0\.0\]", "x0"),
    case("paper_example-eps-negative", lambda: anc.paper_example(T=1.0, eps=-1), VE,
         r"^params\['nsmc_eps'\]: expected values > 0\.0; received -1", "eps"),
    case("paper_reference-string", lambda: anc.paper_reference("a"), TE,
         r"^t: expected a time or a 1-D array of times; received 'a'", "t"),
    case("paper_reference-2d", lambda: anc.paper_reference(np.zeros((2, 2))), VE,
         r"^t: expected a time or a 1-D array of times; received shape \(2, 2\)", "t"),

    # -- demo plants ----------------------------------------------------------------------
    case("short_period_plant-stall_width", lambda: anc.short_period_plant(stall_width=0), VE,
         r"^stall_width: expected a number > 0; received 0", "stall_width"),
    case("short_period_plant-Z_coeffs", lambda: anc.short_period_plant(Z_coeffs=(1, 2)), VE,
         r"^Z_coeffs: expected 3 finite numbers; received \(1, 2\)", "Z_coeffs"),
    case("short_period_plant-name", lambda: anc.short_period_plant(name=3), TE,
         r"^name: expected a non-empty string; received 3", "name"),
    case("short_period_bounds-domain", lambda: anc.short_period_bounds(
        domain=((0, 0), (-1, 1))), VE, r"^domain: expected finite lower < upper", "domain"),
    case("rigid_body_plant-J-shape", lambda: anc.rigid_body_plant(J=np.eye(2)), VE,
         r"^J: expected a finite 3 x 3 matrix; received shape \(2, 2\)", "J"),
    case("rigid_body_bounds-margin", lambda: anc.rigid_body_bounds(margin=1.0), VE,
         r"^margin: expected 0 <= margin < 1; received 1\.0", "margin"),

    # -- references -----------------------------------------------------------------------
    case("command_filter-n-0", lambda: anc.command_filter(0), VE,
         r"^n: expected an integer >= 1; received 0", "n"),
    case("command_filter-omega-0", lambda: anc.command_filter(1, omega=0), VE,
         r"^omega: expected values > 0; received 0", "omega"),
    case("command_filter-omega-wrong-length", lambda: anc.command_filter(2, omega=[1, 2, 3]), VE,
         r"^omega: expected a positive number or an array of 2 positive numbers \(shape \(\) or "
         r"\(2,\)\); received shape \(3,\)", "omega"),
    case("command_filter-zeta-nan", lambda: anc.command_filter(1, zeta=np.nan), VE,
         r"^zeta: expected finite values; received nan", "zeta"),
    case("command_filter_initial_state-wrong-length",
         lambda: anc.command_filter_initial_state(2, xd0=[1, 2, 3]), VE,
         r"^xd0: expected a number or shape \(2,\); received shape \(3,\)", "xd0"),
    case("sample_reference-wrong-number-of-references",
         lambda: anc.sample_reference([np.sin], T3, [np.cos], n=2), VE,
         r"^funcs: expected 2 reference channels; received 1", "funcs"),
    case("sample_reference-derivs-wrong-length",
         lambda: anc.sample_reference([np.sin, np.sin], T3, [np.cos]), VE,
         r"^derivs: expected 2 reference channels; received 1", "derivs"),
    case("sample_reference-timepts-decreasing", lambda: anc.sample_reference(np.sin, [1, 0],
                                                                            np.cos), VE,
         r"^timepts: expected strictly increasing time points", "timepts"),
    case("sample_reference-non-finite",
         lambda: anc.sample_reference(lambda t: np.array([np.inf]), T3, numeric=True), VE,
         r"^funcs: returned a non-finite value in channel 0", "funcs"),
    case("sinusoid-shapes", lambda: anc.sinusoid([1, 2], [1, 2, 3]), VE,
         r"^amplitude, omega, phase, offset: expected shapes that broadcast to \(n,\)",
         "amplitude"),
    case("sinusoid-nan", lambda: anc.sinusoid(np.nan, 1.0), VE,
         r"^amplitude: expected finite values; received nan", "amplitude"),

    # -- baselines ------------------------------------------------------------------------
    case("model_feedforward-model", lambda: anc.model_feedforward(3), TE,
         r"^model: expected a ControlAffinePlant", "model"),
    case("lqr_baseline-Q-shape", lambda: anc.lqr_baseline(anc.paper_plant(), Q=np.ones((3, 3))),
         VE, r"^Q: expected 2 diagonal weights or a finite \(2, 2\) matrix; received shape "
         r"\(3, 3\)", "Q"),
    case("lqr_baseline-R-negative", lambda: anc.lqr_baseline(anc.paper_plant(), R=-1.0), VE,
         r"^R: expected a positive definite weight; received eigenvalues \[-1\.0, -1\.0\]", "R"),
    case("lqr_baseline-Q-negative", lambda: anc.lqr_baseline(anc.paper_plant(), Q=-1.0), VE,
         r"^Q: expected a positive semidefinite weight", "Q"),
    case("lqr_baseline-Qi-nan", lambda: anc.lqr_baseline(anc.paper_plant(), Qi=np.nan), VE,
         r"^Qi: expected 2 diagonal weights or a finite \(2, 2\) matrix; received non-finite",
         "Qi"),
    case("lqr_baseline-Q-string", lambda: anc.lqr_baseline(anc.paper_plant(), Q="a"), TE,
         r"^Q: expected 2 diagonal weights .*received 'a'", "Q"),
    case("lqr_baseline-x_op-shape", lambda: anc.lqr_baseline(anc.paper_plant(), x_op=[0, 0, 0]),
         VE, r"^x_op: expected shape \(2,\) \(a state of the model\); received shape \(3,\)",
         "x_op"),
    case("lqr_baseline-x_op-nan", lambda: anc.lqr_baseline(anc.paper_plant(), x_op=[0, np.nan]),
         VE, r"^x_op: expected finite values; received \[0\.0, nan\]", "x_op"),
    case("lqr_baseline-x_op-singular-G", lambda: anc.lqr_baseline(anc.control_affine_plant(
        lambda x: -x, lambda x: np.diag([1.0, x[0]]), n=2, x_probe=[1.0, 0.0])), VE,
         r"^x_op: the model's G\(x\) is singular at x = \[0\.0, 0\.0\]", "x_op"),
    case("lqr_baseline-name", lambda: anc.lqr_baseline(anc.paper_plant(), name=3), TE,
         r"^name: expected a non-empty string; received 3", "name"),
    case("gainsched_lqr_baseline-one-point",
         lambda: anc.gainsched_lqr_baseline(anc.paper_plant(), [0.0]), VE,
         r"^points: expected shape \(N >= 2, 1\) for the scheduled states \['x'\]; received "
         r"shape \(1, 1\)", "points"),
    case("gainsched_lqr_baseline-points-nan",
         lambda: anc.gainsched_lqr_baseline(anc.paper_plant(), [0.0, np.nan]), VE,
         r"^points: expected finite scheduling points", "points"),
    case("gainsched_lqr_baseline-duplicate-points",
         lambda: anc.gainsched_lqr_baseline(anc.paper_plant(), [1.0, 0.0, 1.0]), VE,
         r"^points: expected distinct scheduling points", "points"),
    case("gainsched_lqr_baseline-sched-label",
         lambda: anc.gainsched_lqr_baseline(anc.paper_plant(), [0.0, 1.0], ("q",)), VE,
         r"^sched_states: 'q' is not a state of the model; states are \['x', 'z'\]",
         "sched_states"),
    case("gainsched_lqr_baseline-sched-index",
         lambda: anc.gainsched_lqr_baseline(anc.paper_plant(), [0.0, 1.0], (5,)), VE,
         r"^sched_states: state index 5 out of range 0\.\.1", "sched_states"),
    case("gainsched_lqr_baseline-other_states",
         lambda: anc.gainsched_lqr_baseline(anc.paper_plant(), [0.0, 1.0],
                                            other_states=[0, 0, 0]), VE,
         r"^other_states: expected shape \(2,\)", "other_states"),
    case("fixed_smc_baseline-neural", lambda: anc.fixed_smc_baseline(3, 0.1), TE,
         r"^neural: expected a NeuralSMCController; received int", "neural"),
    case("fixed_smc_baseline-psi-negative", lambda: anc.fixed_smc_baseline(ctrl1(), -0.1), VE,
         r"^psi: expected bounds >= 0; received min -0\.1", "psi"),
    case("fixed_smc_baseline-psi-shape", lambda: anc.fixed_smc_baseline(ctrl1(), np.ones(5)), VE,
         r"^psi: expected a number or shape \(1, 2\) \(row j, channel m\); received shape \(5,\)",
         "psi"),
    case("fixed_smc_baseline-psi-nan", lambda: anc.fixed_smc_baseline(ctrl1(), np.nan), VE,
         r"^psi: expected finite bounds", "psi"),
    case("neural_no_sliding_baseline-neural", lambda: anc.neural_no_sliding_baseline("x"), TE,
         r"^neural: expected a NeuralSMCController; received str", "neural"),
    case("equilibrium_input-x-shape",
         lambda: equilibrium_input(anc.paper_plant(), [0, 0, 0]), VE,
         r"^x: expected shape \(2,\) \(a state of the model\); received shape \(3,\)", "x"),

    # -- comparison runner ------------------------------------------------------------------
    case("with_effectiveness_loss-factor", lambda: plant_variants.with_effectiveness_loss(
        anc.paper_plant(), 1.0, -1), VE,
         r"^factor: expected a finite value > 0; received -1", "factor"),
    case("with_effectiveness_loss-t_loss-nan", lambda: plant_variants.with_effectiveness_loss(
        anc.paper_plant(), np.nan, 0.5), VE, r"^t_loss: expected a time", "t_loss"),
    case("with_effectiveness_loss-plant",
         lambda: plant_variants.with_effectiveness_loss(3, 1.0, 0.5),
         TE, r"^plant: expected a ControlAffinePlant", "plant"),
    case("scaled_model-G_scale-shape", lambda: plant_variants.scaled_model(
        anc.paper_plant(), G_scale=np.ones(3)), VE,
         r"^G_scale: expected a number or shape \(2, 2\); received shape \(3,\)", "G_scale"),
    case("scaled_model-f_scale-shape", lambda: plant_variants.scaled_model(
        anc.paper_plant(), f_scale=np.ones(3)), VE,
         r"^f_scale: expected a number or shape \(2,\); received shape \(3,\)", "f_scale"),
    case("scaled_model-A-shape",
         lambda: plant_variants.scaled_model(anc.paper_plant(), A=np.ones(3)),
         VE, r"^A: expected shape \(2, 2\); received shape \(3,\)", "A"),
    case("scaled_model-G_scale-nan", lambda: plant_variants.scaled_model(
        anc.paper_plant(), G_scale=np.nan), VE, r"^G_scale: expected finite values", "G_scale"),
    case("paper_scenarios-loss_factor", lambda: paper_setup.paper_scenarios(loss_factor=0), VE,
         r"^loss_factor: expected a finite value > 0; received 0", "loss_factor"),
    case("paper_controller_specs-bound_margin",
         lambda: paper_setup.paper_controller_specs(bound_margin=2), VE,
         r"^bound_margin: expected 0 <= margin < 1", "bound_margin"),
    case("paper_controller_specs-domain", lambda: paper_setup.paper_controller_specs(domain=3), VE,
         r"^domain: expected \(\(x_lo, z_lo\), \(x_hi, z_hi\)\) with lower < upper", "domain"),
    case("paper_controller_specs-sched_points",
         lambda: paper_setup.paper_controller_specs(sched_points=[1.0]), VE,
         r"^sched_points: expected at least 2 distinct values", "sched_points"),
    case("paper_controller_specs-lqr_weights",
         lambda: paper_setup.paper_controller_specs(lqr_weights=([1, 1], [1, 1])), VE,
         r"^lqr_weights: expected a triple \(Q, Qi, R\)", "lqr_weights"),
    case("Scenario-plant", lambda: anc.Scenario("a", 3, anc.paper_plant()), TE,
         r"^plant: expected a plant block \(a control\.NonlinearIOSystem", "plant"),
    case("Scenario-name", lambda: anc.Scenario(3, anc.paper_plant(), anc.paper_plant()), TE,
         r"^name: expected a non-empty string; received 3", "name"),
    case("Scenario-model-states", lambda: anc.Scenario("a", anc.paper_plant(), plant1()), VE,
         r"^model: expected 2 states like the plant; received 1", "model"),
    case("ControllerSpec-build", lambda: anc.ControllerSpec("a", 3), TE,
         r"^build: expected a callable build\(scenario\) -> block; received int", "build"),
    case("ControllerSpec-solver", lambda: anc.ControllerSpec("a", lambda sc: None, solver=3), TE,
         r"^solver: expected a dict of solve_ivp settings", "solver"),
    case("ControllerSpec-solver-method", lambda: anc.ControllerSpec(
        "a", lambda sc: None, solver={"method": "Euler"}), VE,
         r"^solver\['method'\]: expected one of \['RK45', .*received 'Euler'", "method"),
    case("ControllerSpec-solver-rtol", lambda: anc.ControllerSpec(
        "a", lambda sc: None, solver={"rtol": -1.0}), VE,
         r"^solver\['rtol'\]: expected a value > 0; received -1\.0", "rtol"),
    case("run_comparison-scenario-type", lambda: anc.run_comparison(
        [3], [], T3, np.zeros((4, 3)), [0, 0]), TE,
         r"^scenarios\[0\]: expected a Scenario; received int", "scenarios"),
    case("run_comparison-one-scenario", lambda: anc.run_comparison(
        scenario(), [], T3, np.zeros((4, 3)), [0, 0]), TE,
         r"^scenarios: expected a list of Scenario; received one Scenario \(wrap it in a list\)",
         "scenarios"),
    case("run_comparison-controller-type", lambda: anc.run_comparison(
        [scenario()], [3], T3, np.zeros((4, 3)), [0, 0]), TE,
         r"^controllers\[0\]: expected a ControllerSpec; received int", "controllers"),
    case("run_comparison-references-wrong-length", lambda: anc.run_comparison(
        [scenario()], [], T3, np.zeros((3, 3)), [0, 0]), VE,
         r"^inputs: expected shape \(4, 3\) \(\[xd; xd_dot\] of scenario 's', one column per "
         r"time point\); received shape \(3, 3\)", "inputs"),
    case("run_comparison-references-nan", lambda: anc.run_comparison(
        [scenario()], [], T3, np.full((4, 3), np.nan), [0, 0]), VE,
         r"^inputs: expected finite values", "inputs"),
    case("run_comparison-x0", lambda: anc.run_comparison(
        [scenario()], [], T3, np.zeros((4, 3)), [0, 0, 0]), VE,
         r"^x0: expected shape \(2,\) for scenario 's'; received shape \(3,\)", "x0"),
    case("run_comparison-timepts", lambda: anc.run_comparison(
        [scenario()], [], [1.0, 0.0, 2.0], np.zeros((4, 3)), [0, 0]), VE,
         r"^timepts: expected a strictly increasing 1-D array", "timepts"),
    case("run_comparison-progress", lambda: anc.run_comparison(
        [], [], T3, np.zeros((4, 3)), [0, 0], progress=3), TE,
         r"^progress: expected None or a callable", "progress"),
    case("verdict-metric", lambda: comparison_table.verdict(
        [{"scenario": "a", "controller": "neural", "success": True, "iae": 1.0}],
        metric="bogus"), VE, r"^metric: 'bogus' is not a metric of the table", "metric"),

    # -- metrics ----------------------------------------------------------------------------
    case("iae-t-decreasing", lambda: anc.iae([1.0, 0.0], [0.0, 0.0]), VE,
         r"^t: expected a strictly increasing 1-D array; received t\[0\] = 1 followed by "
         r"t\[1\] = 0", "t"),
    case("iae-e-length", lambda: anc.iae([0.0, 1.0], [0.0, 0.0, 0.0]), VE,
         r"^e: expected 2 samples to match t; received 3", "e"),
    case("ise-e-nan", lambda: anc.ise([0.0, 1.0], [0.0, np.nan]), VE,
         r"^e: expected finite values; received nan in row 0", "e"),
    case("rms_error-window", lambda: anc.rms_error([0, 1, 2], [0, 0, 0], window=(2, 1)), VE,
         r"^window: expected t0 < t1; received \(2\.0, 1\.0\)", "window"),
    case("settling_time-tol-0", lambda: anc.settling_time([0, 1, 2], [0, 0, 0], tol=0), VE,
         r"^tol: expected a finite positive number; received 0$", "tol"),
    case("settling_time-scale", lambda: anc.settling_time([0, 1, 2], [0, 0, 0], scale="x"), VE,
         r"^scale: expected None, a positive number, 'initial' or 'peak'; received 'x'", "scale"),
    case("tracking_metrics-u-length", lambda: anc.tracking_metrics([0, 1, 2], [0, 0, 0],
                                                                   u=[0, 0]), VE,
         r"^u: expected 3 samples to match t; received 2", "u"),
    case("response_metrics-resp", lambda: anc.response_metrics(3, [0.0], "y"), TE,
         r"^resp: expected a control\.TimeResponseData; received int", "resp"),

    # -- analysis ---------------------------------------------------------------------------
    case("uub_bound-ctrl", lambda: anc.uub_bound(3, None, None, [0.0], [1.0]), TE,
         r"^ctrl: expected a NeuralSMCController; received int", "ctrl"),
    case("uub_bound-sigma-0", lambda: anc.uub_bound(ctrl1(sigma=0), lambda x: -x,
                                                    lambda x: np.eye(1), [-1.0], [1.0]), VE,
         r"sigma and every network's sigma must be > 0", "sigma"),
    case("best_weights-lower-above-upper", lambda: anc.best_weights(
        ctrl1(), lambda x: -x, lambda x: np.eye(1), [1.0], [-1.0]), VE,
         r"^lower, upper: expected lower < upper in every state", "lower"),
    case("best_weights-domain-shape", lambda: anc.best_weights(
        ctrl1(), lambda x: -x, lambda x: np.eye(1), [0.0, 0.0], [1.0, 1.0]), VE,
         r"^lower: expected shape \(1,\) \(one bound per state\); received shape \(2,\)", "lower"),
    case("best_weights-f-shape", lambda: anc.best_weights(
        ctrl1(), lambda x: np.zeros(3), lambda x: np.eye(1), [0.0], [1.0]), VE,
         r"^f: expected shape \(1,\); received \(3,\) at x = \[0\.0\]", "f"),
    case("best_weights-G-not-callable", lambda: anc.best_weights(
        ctrl1(), lambda x: -x, 3, [0.0], [1.0]), TE,
         r"^G: expected a callable of the full state x; received int", "G"),
    case("best_weights-domain-nan", lambda: anc.best_weights(
        ctrl1(), lambda x: -x, lambda x: np.eye(1), [np.nan], [1.0]), VE,
         r"^lower: expected finite values; received \[nan\]", "lower"),
]


def _ids():
    return [p.id for p in CASES]


def test_the_table_is_large_and_distinct():
    ids = _ids()
    assert len(ids) >= 50
    assert len(set(ids)) == len(ids), sorted({i for i in ids if ids.count(i) > 1})


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- valid edge cases must keep working (validation changed no behaviour) ------------------

def test_valid_edge_inputs_are_still_accepted():
    ctrl = ctrl1(sigma=0.0, gamma_psi=0.0, psi0=0.0, eps=1e-6)          # >= 0 where allowed
    assert ctrl.law.parse_params({"nsmc_sigma": 0.0})["sigma"] == 0.0
    anc.Network(HatBasis(-1, 1, 3), rate=0.0, theta0=np.int64(1))      # rate 0 freezes
    anc.Network(HatBasis(-1, 1, 3), inputs=np.int64(0))
    p = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1, states="x")
    assert p.state_labels == ["x"]                                      # one label as a string
    assert GaussianRBF.grid(0, 1, np.int64(3), width_factor=np.float64(0.5)).n_features == 3
    assert GaussianRBF.grid([0, 0], [1, 2], [2, 3]).n_features == 6
    assert MultiResolutionRBF(width_factor=1).n_features == 32
    assert np.isfinite(anc.fit_weights(HatBasis(0, 1, 3), 2, points=[[0.0], [0.5], [1.0]])).all()
    assert anc.comparison_matrix([[0.5, -0.2], [0.1, -3.0]], [[1.0, 0.1], [0.3, -2.0]],
                                 (1, 0)) is None
    assert anc.m_matrix_margin(np.array([[2.0]])) == 0.0
    L, U = anc.paper_bounds((0.35, 0.2))
    assert L.shape == (2, 2)
    assert anc.paper_reference(1.0)[0].shape == (2,)
    plant = anc.paper_plant()
    hurt = plant_variants.with_effectiveness_loss(plant, np.inf, 0.5)          # never loses
    np.testing.assert_allclose(hurt.G(100.0, np.zeros(2), {}), plant.G(0.0, np.zeros(2), {}))
    assert anc.Scenario("neural-only", plant, None).model is None
    anc.ControllerSpec("x", lambda sc: None, {"method": "BDF", "rtol": 1e-3, "atol": 1e-6})
    np.testing.assert_allclose(anc.sliding_control(np.zeros(1), np.ones(2), np.ones((1, 2)), 0.1,
                                                   np.eye(1), np.array([0]), np.ones(1)), [0.0])
