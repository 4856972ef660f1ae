"""Reliability, third round (issue 25): the baselines' design steps.

What the numerical libraries raise while a baseline is designed (scipy's
``LinAlgError`` on a tiny R, an ``OverflowError`` from the model at a far
operating point, python-control's errors), and a design whose result is not
finite (the model's f or G, the linearization, the gains), become one
``ValueError`` that names the argument that failed the design (Q, R, Qi,
x_op, points[k], the model, omega, ...) and carries the library's reason, in
the message and as ``__cause__`` (``baselines/_design.py``, ``design_step``).

Rows as in ``test_validation.py``: ``case(id, fn, exc, regex, arg)``; ``fn()`` must
raise ``exc`` with a message matching ``regex`` that names ``arg``, and from inside the
package, never from deep inside numpy, scipy or python-control. Behaviour tests follow:
the cause is the library's exception, and good designs are unchanged.
"""

import warnings

import control as ct
import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.baselines._model import equilibrium_input

from conftest import bad_input_tests, case

# scipy warns (LinAlgWarning: the QZ iteration failed) on the way to a design that the
# package then refuses with its ValueError; the rows test that error
pytestmark = pytest.mark.filterwarnings("ignore::scipy.linalg.LinAlgWarning")

VE = ValueError
W = dict(Q=[400.0, 400.0], Qi=[400.0, 400.0], R=[1 / 900, 1 / 900])


def paper():
    return anc.paper_plant()


def arm():
    return anc.two_link_arm()


def _model(f, G, name="model"):
    return anc.control_affine_plant(f, G, 2, name=name)


def _eye(x):
    return np.eye(2)


def nan_f_off_origin():
    """f is NaN for |x[0]| >= 0.5 (fine at 0, where the plant is checked)."""
    return _model(lambda x: -x if abs(x[0]) < 0.5 else np.full(2, np.nan), _eye, "nan_f")


def nan_G_off_origin():
    """G is NaN anywhere but at x[0] = 0: the linearization's differences are NaN."""
    def G(x):
        g = np.eye(2)
        if x[0] != 0.0:
            g[0, 0] = np.nan
        return g
    return _model(lambda x: -x, G, "nan_G")


def raising_off_origin():
    def f(x):
        if x[0] != 0.0:
            raise ZeroDivisionError("boom")
        return -x
    return _model(f, _eye, "raising")


def scaled(f_scale=1.0, G_scale=1.0, name="scaled"):
    return _model(lambda x: -f_scale * x, lambda x: G_scale * np.eye(2), name)


def singular_at_one():
    """G = diag(1 - x[0], 1): singular at x[0] = 1."""
    return _model(lambda x: -x, lambda x: np.array([[1.0 - x[0], 0.0], [0.0, 1.0]]), "sing1")


def raising_G_off_origin(exc):
    """G raises ``exc`` for x[0] > 0.5 (a KeyError, a TypeError, ...: not a library error)."""
    def G(x):
        if x[0] > 0.5:
            raise exc
        return np.eye(2)
    return _model(lambda x: -x, G, "raisesG")


def odd_G_off_origin(value):
    """G is ``value`` (complex, a wrong shape) for x[0] > 0.5, the identity elsewhere."""
    return _model(lambda x: -x, lambda x: value if x[0] > 0.5 else np.eye(2), "oddG")


MODEL_RAISES = [KeyError("k"), IndexError("i"), TypeError("t"), RuntimeError("r"),
                AttributeError("a"), AssertionError("s"), NotImplementedError("n"),
                StopIteration("st")]


LQR_FAILED = r"the LQR design on the model 'plant' at x = \[0\.0, 0\.0\]"

CASES = [
    # -- lqr_baseline: the weights ----------------------------------------------------------
    case("lqr-R-tiny", lambda: anc.lqr_baseline(paper(), R=1e-300), VE,
         r"^R: " + LQR_FAILED + r" failed \(it succeeds with R = I: R is out of scale with "
         r"the other weights\): LinAlgError: The associated Hamiltonian pencil", "R"),
    case("lqr-R-1e-20-eye", lambda: anc.lqr_baseline(paper(), R=1e-20 * np.eye(2)), VE,
         r"^R: " + LQR_FAILED + r" failed \(it succeeds with R = I.*LinAlgError", "R"),
    case("lqr-Q-huge", lambda: anc.lqr_baseline(paper(), Q=1e300), VE,
         r"^Q: " + LQR_FAILED + r" failed \(it succeeds with Q = I.*LinAlgError: Failed to "
         r"find a finite solution", "Q"),
    case("lqr-Qi-huge", lambda: anc.lqr_baseline(paper(), Qi=1e300), VE,
         r"^Qi: " + LQR_FAILED + r" failed \(it succeeds with Qi = I.*LinAlgError", "Qi"),
    case("lqr-Q-eigenvalues-overflow", lambda: anc.lqr_baseline(
        paper(), Q=np.full((2, 2), 1e308)), VE,
         r"^Q: computing the weight's eigenvalues gave a non-finite eigenvalue = \[",
         "Q"),
    # -- lqr_baseline: the operating point and the model ------------------------------------
    case("lqr-x_op-overflow", lambda: anc.lqr_baseline(paper(), x_op=[1e200, 0.0]), VE,
         r"^x_op: evaluating the model 'plant' at x = \[1e\+200, 0\.0\] failed: "
         r"OverflowError", "x_op"),
    case("lqr-f-nan-at-x_op", lambda: anc.lqr_baseline(nan_f_off_origin(), x_op=[1.0, 0.0]),
         VE, r"^x_op: evaluating the model 'nan_f' at x = \[1\.0, 0\.0\] gave a non-finite "
         r"f\(x\) = \[nan nan\]", "x_op"),
    case("lqr-linearization-nan", lambda: anc.lqr_baseline(nan_G_off_origin()), VE,
         r"^x_op: linearizing the model 'nan_G' at x = \[0\.0, 0\.0\] gave a non-finite A = "
         r"\[\[nan", "x_op"),
    case("lqr-model-raises", lambda: anc.lqr_baseline(raising_off_origin()), VE,
         r"^x_op: linearizing the model 'raising' at x = \[0\.0, 0\.0\] failed: "
         r"ZeroDivisionError: boom", "x_op"),
    case("lqr-model-out-of-range", lambda: anc.lqr_baseline(scaled(f_scale=-1e200)), VE,
         r"^model: the LQR design on the model 'scaled' at x = \[0\.0, 0\.0\] failed \(it "
         r"fails with Q = R = Qi = I too: the model linearized at x_op \(\|A\| <= 1e\+200 and "
         r"\|B\| <= 1\) is out of the design's numerical range or not stabilizable\): "
         r"LinAlgError", "model"),
    # -- lqr_baseline on a mechanical model -------------------------------------------------
    case("lqr-mechanical-R-tiny", lambda: anc.lqr_baseline(arm(), R=1e-300), VE,
         r"^R: the LQR design on the model 'arm' at x = \[0\.0, 0\.0, 0\.0, 0\.0\] failed "
         r"\(it succeeds with R = I", "R"),
    case("lqr-mechanical-x_op-velocity-huge",
         lambda: anc.lqr_baseline(arm(), x_op=[0.0, 0.0, 1e200, 0.0]), VE,
         r"^x_op: linearizing the model 'arm' at x = \[0\.0, 0\.0, 1e\+200, 0\.0\] gave a "
         r"non-finite A", "x_op"),
    # -- gainsched_lqr_baseline: per scheduling point ---------------------------------------
    case("gainsched-R-tiny", lambda: anc.gainsched_lqr_baseline(paper(), [0.0, 1.0], R=1e-300),
         VE, r"^R: the LQR design on the model 'plant' at x = \[0\.0, 0\.0\] \(points\[0\] = "
         r"\[0\.0\]\) failed \(it succeeds with R = I", "points[0]"),
    case("gainsched-Qi-huge", lambda: anc.gainsched_lqr_baseline(paper(), [0.0, 1.0], Qi=1e300),
         VE, r"^Qi: the LQR design on the model 'plant' at x = \[0\.0, 0\.0\] \(points\[0\] = "
         r"\[0\.0\]\) failed \(it succeeds with Qi = I", "Qi"),
    case("gainsched-point-overflow",
         lambda: anc.gainsched_lqr_baseline(paper(), [0.0, 1e200]), VE,
         r"^points\[1\]: evaluating the model 'plant' at x = \[1e\+200, 0\.0\] failed: "
         r"OverflowError", "points[1]"),
    case("gainsched-f-nan-at-point",
         lambda: anc.gainsched_lqr_baseline(nan_f_off_origin(), [0.0, 0.25, 1.0]), VE,
         r"^points\[2\]: evaluating the model 'nan_f' at x = \[1\.0, 0\.0\] gave a non-finite "
         r"f\(x\)", "points[2]"),
    case("gainsched-linearization-nan",
         lambda: anc.gainsched_lqr_baseline(nan_G_off_origin(), [1.0, 0.0]), VE,
         r"^points\[0\]: evaluating the model 'nan_G' at x = \[1\.0, 0\.0\] gave a non-finite "
         r"G\(x\)", "points[0]"),
    case("gainsched-singular-G-at-point",
         lambda: anc.gainsched_lqr_baseline(singular_at_one(), [0.0, 1.0, 2.0]), VE,
         r"^points\[1\]: the model's G\(x\) is singular at x = \[1\.0, 0\.0\], so no input "
         r"holds the state at rest", "points[1]"),
    case("gainsched-model-out-of-range",
         lambda: anc.gainsched_lqr_baseline(scaled(G_scale=1e-300), [0.0, 1.0]), VE,
         r"^model: the LQR design on the model 'scaled' at x = \[0\.0, 0\.0\] \(points\[0\] = "
         r"\[0\.0\]\) failed \(it fails with Q = R = Qi = I too: the model linearized at "
         r"points\[0\]", "points[0]"),
    case("gainsched-points-differences-overflow", lambda: anc.gainsched_lqr_baseline(
        paper(), [[-1e308, 0.0], [1e308, 0.0], [0.0, 1.0]], ("x", "z")), VE,
         r"^points: computing the rank of the points' differences gave a non-finite "
         r"difference = \[\[ ?inf", "points"),
    # -- equilibrium_input (the input that holds a state at rest) ---------------------------
    case("equilibrium_input-overflow", lambda: equilibrium_input(paper(), [1e200, 0.0]), VE,
         r"^x: evaluating the model 'plant' at x = \[1e\+200, 0\.0\] failed: OverflowError",
         "x"),
    case("equilibrium_input-f-nan", lambda: equilibrium_input(nan_f_off_origin(), [1.0, 0.0]),
         VE, r"^x: evaluating the model 'nan_f' at x = \[1\.0, 0\.0\] gave a non-finite "
         r"f\(x\) = \[nan nan\]", "x"),
    case("equilibrium_input-G-nan", lambda: equilibrium_input(nan_G_off_origin(), [1.0, 0.0]),
         VE, r"^x: evaluating the model 'nan_G' at x = \[1\.0, 0\.0\] gave a non-finite G\(x\)",
         "x"),
    case("equilibrium_input-u-overflow",
         lambda: equilibrium_input(scaled(G_scale=1e-300), [1e10, 0.0], argname="x_op"), VE,
         r"^x_op: solving for the input that holds the model 'scaled' at x = \[10000000000\.0, "
         r"0\.0\] at rest gave a non-finite u = \[inf", "x_op"),
    # -- the model raises anything (not only a library's error), or returns a complex G or a
    #    G of a wrong shape, at the operating point
    *[case(f"lqr-model-raises-{type(e).__name__}",
           lambda e=e: anc.lqr_baseline(raising_G_off_origin(e), x_op=[1.0, 0.0]), VE,
           rf"^x_op: evaluating the model 'raisesG' at x = \[1\.0, 0\.0\] failed: "
           rf"{type(e).__name__}", "x_op") for e in MODEL_RAISES],
    case("gainsched-model-raises-KeyError", lambda: anc.gainsched_lqr_baseline(
        raising_G_off_origin(KeyError("k")), [0.0, 1.0]), VE,
         r"^points\[1\]: evaluating the model 'raisesG' at x = \[1\.0, 0\.0\] failed: "
         r"KeyError", "points[1]"),
    case("equilibrium_input-model-raises-TypeError", lambda: equilibrium_input(
        raising_G_off_origin(TypeError("t")), [1.0, 0.0]), VE,
         r"^x: evaluating the model 'raisesG' at x = \[1\.0, 0\.0\] failed: TypeError", "x"),
    case("lqr-G-complex-at-x_op", lambda: anc.lqr_baseline(
        odd_G_off_origin((1 + 1j) * np.eye(2)), x_op=[1.0, 0.0]), VE,
         r"^x_op: evaluating the model 'oddG' at x = \[1\.0, 0\.0\]: G\(x\) is not real "
         r"\(received complex128\)", "x_op"),
    case("lqr-G-wrong-shape-at-x_op", lambda: anc.lqr_baseline(
        odd_G_off_origin(np.eye(3)), x_op=[1.0, 0.0]), VE,
         r"^x_op: evaluating the model 'oddG' at x = \[1\.0, 0\.0\]: G\(x\) has shape "
         r"\(3, 3\); expected \(2, 2\)", "x_op"),
    # -- computed_torque_baseline -----------------------------------------------------------
    case("computed_torque-omega-underflow",
         lambda: anc.computed_torque_baseline(arm(), omega=1e-200), VE,
         r"^omega: K_p = omega\^2 gave Kp = \[0\.0, 0\.0\], not > 0", "omega"),
    case("computed_torque-omega-overflow",
         lambda: anc.computed_torque_baseline(arm(), omega=1e200), VE,
         r"^omega: K_p = omega\^2 gave a non-finite Kp = \[inf inf\]", "omega"),
    case("computed_torque-zeta-overflow",
         lambda: anc.computed_torque_baseline(arm(), omega=2.0, zeta=1e308), VE,
         r"^omega, zeta: K_d = 2 zeta omega gave a non-finite Kd = \[inf inf\]", "zeta"),
]


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


def _failure(make):
    with pytest.raises(ValueError) as info:
        make()
    return info.value


@pytest.mark.parametrize("make, cause", [
    (lambda: anc.lqr_baseline(paper(), R=1e-300), np.linalg.LinAlgError),
    (lambda: anc.lqr_baseline(paper(), Qi=1e300), np.linalg.LinAlgError),
    (lambda: anc.lqr_baseline(paper(), x_op=[1e200, 0.0]), OverflowError),
    (lambda: anc.gainsched_lqr_baseline(paper(), [0.0, 1e200]), OverflowError),
    (lambda: equilibrium_input(paper(), [1e200, 0.0]), OverflowError),
    (lambda: anc.lqr_baseline(raising_off_origin()), ZeroDivisionError),
    (lambda: anc.lqr_baseline(scaled(f_scale=-1e200)), np.linalg.LinAlgError),
], ids=["R-tiny", "Qi-huge", "x_op-overflow", "point-overflow", "equilibrium-overflow",
        "model-raises", "model-out-of-range"])
def test_the_cause_is_the_librarys_exception(make, cause):
    err = _failure(make)
    assert type(err) is ValueError
    assert isinstance(err.__cause__, cause), repr(err.__cause__)
    assert f"{type(err.__cause__).__name__}: {err.__cause__}" in str(err)


@pytest.mark.parametrize("make", [
    lambda: anc.lqr_baseline(nan_f_off_origin(), x_op=[1.0, 0.0]),
    lambda: anc.lqr_baseline(nan_G_off_origin()),
    lambda: anc.computed_torque_baseline(arm(), omega=1e200),
], ids=["f-nan", "linearization-nan", "omega-overflow"])
def test_a_non_finite_result_has_no_library_cause(make):
    err = _failure(make)
    assert err.__cause__ is None and err.__suppress_context__
    assert "gave a non-finite" in str(err)


def test_an_error_of_python_control_is_named_and_kept(monkeypatch):
    """ct.lqr raising (an uncontrollable linearization, say): the model is named, with the
    operating point, and python-control's exception is the cause."""
    def refuses(*args, **kwargs):
        raise ct.ControlArgument("system is not stabilizable")
    monkeypatch.setattr(ct, "lqr", refuses)
    err = _failure(lambda: anc.lqr_baseline(paper()))
    assert str(err).startswith("model: the LQR design on the model 'plant' at x = [0.0, 0.0] "
                               "failed (it fails with Q = R = Qi = I too: the model "
                               "linearized at x_op")
    assert str(err).endswith("ControlArgument: system is not stabilizable")
    assert isinstance(err.__cause__, ct.ControlArgument)
    err = _failure(lambda: anc.gainsched_lqr_baseline(paper(), [0.0, 1.0]))
    assert "linearized at points[0]" in str(err)


def test_warnings_as_errors_still_give_the_design_error():
    """Where warnings are errors, scipy's LinAlgWarning (a RuntimeWarning) is a failure
    of the step like any other."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        err = _failure(lambda: anc.lqr_baseline(scaled(G_scale=1e-300)))
    assert str(err).startswith("model: the LQR design on the model 'scaled'")
    assert err.__cause__ is not None


def test_a_good_lqr_design_is_python_controls():
    model = paper()
    x_op = np.array([1.0, 0.5])
    u_op = -np.linalg.solve(model.G(0.0, x_op, {}), model.f(0.0, x_op, {}))
    lin = ct.linearize(model, x_op, u_op)
    K, _, _ = ct.lqr(lin, np.diag([400.0] * 4), np.diag([1 / 900] * 2),
                     integral_action=np.eye(2))
    np.testing.assert_allclose(anc.lqr_baseline(model, x_op=x_op, **W).K, K, rtol=1e-12)
    np.testing.assert_allclose(equilibrium_input(model, x_op), u_op, rtol=1e-12)


def test_a_good_gain_schedule_is_python_controls_at_each_point():
    model = paper()
    pts = [-2.0, 0.0, 3.0]
    gs = anc.gainsched_lqr_baseline(model, pts, ("x",), **W)
    for p, gain in zip(pts, gs.gains):
        x = np.array([p, 0.0])
        u = -np.linalg.solve(model.G(0.0, x, {}), model.f(0.0, x, {}))
        K, _, _ = ct.lqr(ct.linearize(model, x, u), np.diag([400.0] * 4),
                         np.diag([1 / 900] * 2), integral_action=np.eye(2))
        np.testing.assert_allclose(gain, K, rtol=1e-12)


def test_a_good_mechanical_design_and_computed_torque_are_unchanged():
    model = arm()
    lin = ct.linearize(model, np.zeros(4), equilibrium_input(model, np.zeros(4)))
    K, _, _ = ct.lqr(lin, np.eye(6), np.eye(2), integral_action=np.eye(2, 4))
    np.testing.assert_allclose(anc.lqr_baseline(model).K, K, rtol=1e-12)
    ctrl = anc.computed_torque_baseline(model, omega=[3.0, 4.0], zeta=0.5)
    assert ctrl.Kp.tolist() == [9.0, 16.0] and ctrl.Kd.tolist() == [3.0, 4.0]


def test_no_numpy_warning_escapes_a_failed_design():
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        err = _failure(lambda: anc.lqr_baseline(arm(), x_op=[0.0, 0.0, 1e200, 0.0]))
    assert str(err).startswith("x_op: linearizing the model 'arm'")
