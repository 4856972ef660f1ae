"""Properties of the tracking metrics that follow from their definitions.

No number here is copied from a run: each expected value is a closed form
(integrals of constants, sines, exponentials, square waves) or an identity
(grid refinement, time shift, rotation of the error, agreement of the two
entry points).
"""

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from adaptive_nn_control.evaluation.metrics import (
    TrackingMetrics,
    chattering_index,
    control_energy,
    iae,
    ise,
    itae,
    peak_error,
    response_metrics,
    rms_error,
    settling_time,
    tracking_metrics,
)


def random_grid(rng, t0, t1, n):
    """A strictly increasing nonuniform grid from t0 to t1 with n samples."""
    inner = np.sort(rng.uniform(t0, t1, size=n - 2))
    return np.concatenate([[t0], inner, [t1]])


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


# -- closed forms ----------------------------------------------------------

@pytest.mark.parametrize("c", [-2.5, 0.0, 0.7])
def test_constant_error_closed_forms(rng, c):
    T = 3.0
    t = random_grid(rng, 0.0, T, 37)
    e = np.full_like(t, c)
    # integrands are constant or linear: the trapezoid rule is exact
    assert iae(t, e) == pytest.approx(abs(c) * T, rel=1e-12, abs=1e-14)
    assert ise(t, e) == pytest.approx(c * c * T, rel=1e-12, abs=1e-14)
    assert itae(t, e) == pytest.approx(abs(c) * T ** 2 / 2, rel=1e-12, abs=1e-14)
    assert rms_error(t, e) == pytest.approx(abs(c), rel=1e-12, abs=1e-14)
    assert peak_error(t, e) == pytest.approx(abs(c), rel=1e-15, abs=0)


def test_itae_measures_time_from_the_start_of_the_run(rng):
    c, T, t0 = 1.5, 2.0, 7.0
    t = random_grid(rng, t0, t0 + T, 21)
    assert itae(t, np.full_like(t, c)) == pytest.approx(c * T ** 2 / 2, rel=1e-12)


@pytest.mark.parametrize("periods", [1, 3])
def test_ise_of_a_sine_over_whole_periods(periods):
    a, w = 1.7, 2.0 * np.pi / 0.8
    T = periods * 2 * np.pi / w
    # uniform grid over whole periods: the trapezoid rule is spectrally accurate
    t = np.linspace(0.0, T, 40 * periods + 1)
    e = a * np.sin(w * t)
    assert ise(t, e) == pytest.approx(a * a * T / 2, rel=1e-12)
    assert rms_error(t, e) == pytest.approx(a / np.sqrt(2), rel=1e-12)
    # |sin| has mean 2/pi; its kinks make the rule only second order
    t_fine = np.linspace(0.0, T, 4000 * periods + 1)
    assert iae(t_fine, a * np.sin(w * t_fine)) == pytest.approx(2 * a * T / np.pi, rel=1e-5)


def test_ise_of_a_sine_on_a_nonuniform_grid_to_trapezoid_accuracy(rng):
    a, w, T = 0.9, 3.0, 2 * np.pi
    t = random_grid(rng, 0.0, T, 3001)
    h = np.max(np.diff(t))
    # trapezoid error <= T h^2 max|f''| / 12 with f = a^2 sin^2(wt), |f''| <= 2 a^2 w^2
    bound = T * h ** 2 * 2 * a * a * w * w / 12
    assert abs(ise(t, a * np.sin(w * t)) - a * a * T / 2) <= bound


def test_rms_and_peak_over_a_window_see_only_the_window(rng):
    t = random_grid(rng, 0.0, 9.0, 200)
    t = np.union1d(t, [3.0, 6.0])           # put samples on the window edges
    c = -0.4
    e = np.where((t >= 3.0) & (t <= 6.0), c, 50.0 * rng.standard_normal(t.size))
    assert rms_error(t, e, window=(3.0, 6.0)) == pytest.approx(abs(c), rel=1e-12)
    assert peak_error(t, e, window=(3.0, 6.0)) == pytest.approx(abs(c), rel=1e-15)
    assert peak_error(t, e) == pytest.approx(np.max(np.abs(e)), rel=1e-15)


def test_window_none_is_the_whole_run(rng):
    t = random_grid(rng, 0.0, 2.0, 50)
    e = rng.standard_normal((2, 50))
    assert rms_error(t, e, window=None) == rms_error(t, e, window=(t[0], t[-1]))
    assert peak_error(t, e) == peak_error(t, e, window=(-np.inf, np.inf))


def test_control_energy_of_constant_controls(rng):
    T = 4.0
    t = random_grid(rng, 1.0, 1.0 + T, 25)
    levels = np.array([1.5, -2.0, 0.5])
    u = levels[:, None] * np.ones_like(t)
    assert control_energy(t, u) == pytest.approx(np.sum(levels ** 2) * T, rel=1e-12)
    assert control_energy(t, u[0]) == pytest.approx(levels[0] ** 2 * T, rel=1e-12)


@pytest.mark.parametrize("A, switches", [(1.0, 1), (2.5, 7), (0.3, 40)])
def test_chattering_index_of_a_square_wave(rng, A, switches):
    t = random_grid(rng, 0.0, 5.0, 401)
    # switch sign at `switches` distinct sample indices
    at = np.sort(rng.choice(np.arange(1, t.size), size=switches, replace=False))
    sign = (-1.0) ** np.searchsorted(at, np.arange(t.size), side="right")
    u = A * sign
    D = t[-1] - t[0]
    assert chattering_index(t, u) == pytest.approx(2 * A * switches / D, rel=1e-12)
    # channels add; a constant channel adds nothing
    u2 = np.vstack([u, -u, np.full_like(t, 9.0)])
    assert chattering_index(t, u2) == pytest.approx(4 * A * switches / D, rel=1e-12)


# -- settling time -----------------------------------------------------------

@pytest.mark.parametrize("n", [51, 201, 1001])
def test_settling_time_of_a_decaying_exponential(n):
    t = np.linspace(0.0, 8.0, n)
    h = t[1] - t[0]
    ts = settling_time(t, np.exp(-t), tol=0.05)
    assert abs(ts - np.log(20.0)) <= h
    # linear interpolation of a convex curve: error O(h^2), and it overestimates
    assert np.log(20.0) <= ts <= np.log(20.0) + h * h


def test_settling_time_relative_tolerance():
    t = np.linspace(0.0, 8.0, 801)
    e = 4.0 * np.exp(-t)
    h = t[1] - t[0]
    assert abs(settling_time(t, e, tol=0.05, scale="initial") - np.log(20.0)) <= h
    assert abs(settling_time(t, e, tol=0.05, scale="peak") - np.log(20.0)) <= h
    assert abs(settling_time(t, e, tol=0.05, scale=4.0) - np.log(20.0)) <= h
    assert settling_time(t, e, tol=0.2) == settling_time(t, e, tol=0.05, scale=4.0)


def test_settling_time_of_an_excursion_is_after_the_last_exit():
    t = np.linspace(0.0, 10.0, 1001)
    e = np.exp(-t) + 0.5 * np.exp(-((t - 6.0) / 0.2) ** 2)    # a late bump
    ts = settling_time(t, e, tol=0.05)
    assert ts > 6.0
    assert np.all(np.abs(e[t > ts]) < 0.05)
    assert np.abs(e[t < ts][-1]) >= 0.05


def test_settling_time_limits():
    t = np.linspace(2.0, 5.0, 31)
    assert settling_time(t, np.full_like(t, 0.01), tol=0.05) == t[0]   # always inside
    assert settling_time(t, np.full_like(t, 1.0), tol=0.05) == math.inf  # never settles
    e = np.zeros_like(t)
    e[-1] = 1.0                                                     # leaves at the end
    assert settling_time(t, e, tol=0.05) == math.inf
    assert settling_time(t, np.zeros_like(t), tol=0.05, scale="initial") == t[0]


def test_settling_time_shifts_with_the_time_origin():
    t = np.linspace(0.0, 8.0, 401)
    e = np.exp(-t) * np.cos(3 * t)
    assert settling_time(t + 10.0, e, tol=0.05) == pytest.approx(
        settling_time(t, e, tol=0.05) + 10.0, rel=1e-12)


# -- identities ------------------------------------------------------------

def test_metrics_are_invariant_to_grid_refinement():
    T = 6.0

    def signals(t):
        e = np.vstack([np.exp(-t) * np.cos(2 * t), 0.3 * np.exp(-0.5 * t) + 0.1])
        return e, np.vstack([np.sin(t), np.cos(3 * t)])

    coarse = np.linspace(0.0, T, 601)
    fine = np.linspace(0.0, T, 4 * 600 + 1)
    mc = tracking_metrics(coarse, *signals(coarse), settle_tol=0.15)
    mf = tracking_metrics(fine, *signals(fine), settle_tol=0.15)
    h = coarse[1] - coarse[0]
    for name in ("iae", "ise", "itae", "rms_error", "rms_error_last_third",
                 "control_energy", "settling_time"):
        a, b = getattr(mc, name), getattr(mf, name)
        assert abs(a - b) <= 10 * h * h * max(1.0, abs(b)), name
    assert math.isfinite(mf.settling_time)
    # the peak and the total variation are sampled, converging as O(h^2) and O(h)
    assert abs(mc.peak_error - mf.peak_error) <= 10 * h * h
    assert abs(mc.chattering_index - mf.chattering_index) <= 10 * h * mf.chattering_index


def test_vector_error_uses_the_euclidean_norm(rng):
    t = random_grid(rng, 0.0, 3.0, 300)
    s = np.sin(2 * t) + 0.2
    e = np.vstack([3.0 * s, 4.0 * s])                     # |e| = 5 |s|
    for f in (iae, ise, itae, rms_error, peak_error):
        assert f(t, e) == pytest.approx(f(t, 5.0 * s), rel=1e-12), f.__name__
    # invariant under a rotation (and reflection) of the error vector
    e3 = rng.standard_normal((3, t.size))
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    for f in (iae, ise, itae, rms_error, peak_error):
        assert f(t, q @ e3) == pytest.approx(f(t, e3), rel=1e-12), f.__name__
    np.testing.assert_allclose(
        settling_time(t, q @ e3, tol=1.0), settling_time(t, e3, tol=1.0), rtol=1e-12)


def test_homogeneity_in_the_error(rng):
    t = random_grid(rng, 0.0, 2.0, 100)
    e = rng.standard_normal((2, 100))
    k = -3.0
    assert iae(t, k * e) == pytest.approx(abs(k) * iae(t, e), rel=1e-12)
    assert itae(t, k * e) == pytest.approx(abs(k) * itae(t, e), rel=1e-12)
    assert ise(t, k * e) == pytest.approx(k * k * ise(t, e), rel=1e-12)
    assert rms_error(t, k * e) ** 2 * (t[-1] - t[0]) == pytest.approx(ise(t, k * e), rel=1e-12)
    assert control_energy(t, e) == pytest.approx(ise(t, e), rel=1e-12)


def test_tracking_metrics_agrees_with_the_functions(rng):
    t = random_grid(rng, 0.0, 6.0, 300)
    e = np.vstack([np.exp(-t), 0.5 * np.exp(-2 * t) * np.sin(5 * t)])
    u = rng.standard_normal((2, t.size))
    m = tracking_metrics(t, e, u, settle_tol=0.02)
    assert isinstance(m, TrackingMetrics)
    assert m.iae == iae(t, e) and m.ise == ise(t, e) and m.itae == itae(t, e)
    assert m.rms_error == rms_error(t, e)
    assert m.last_third == pytest.approx((4.0, 6.0))
    assert m.rms_error_last_third == rms_error(t, e, window=m.last_third)
    assert m.peak_error == peak_error(t, e)
    assert m.control_energy == control_energy(t, u)
    assert m.chattering_index == chattering_index(t, u)
    assert m.settling_time == settling_time(t, e, tol=0.02)
    assert m.settle_band == 0.02 and m.duration == 6.0
    m2 = tracking_metrics(t, e, u, settle_tol=0.02, settle_scale="initial")
    assert m2.settle_band == pytest.approx(0.02 * np.hypot(*e[:, 0]))
    assert m2.settling_time == settling_time(t, e, tol=0.02, scale="initial")


def test_tracking_metrics_without_control_and_dataclass_behaviour():
    t = np.linspace(0.0, 1.0, 11)
    m = tracking_metrics(t, np.ones(11))
    assert math.isnan(m.control_energy) and math.isnan(m.chattering_index)
    assert m.settling_time == math.inf
    d = m.as_dict()
    assert list(d) == [f.name for f in dataclasses.fields(TrackingMetrics)]
    assert d["iae"] == m.iae
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.iae = 0.0


def test_last_third_of_a_two_sample_run():
    m = tracking_metrics([0.0, 1.0], [2.0, 2.0])
    assert m.last_third == (0.0, 1.0)
    assert m.rms_error_last_third == pytest.approx(2.0)


# -- from a python-control response -------------------------------------------

def first_order_lag_ss():
    return ct.ss([[-2.0]], [[2.0]], [[1.0]], [[0.0]], inputs=["u"], outputs=["y"],
                 states=["x"], name="lag")


def first_order_lag_nlsys():
    return ct.nlsys(lambda t, x, u, params: -2.0 * x + 2.0 * u, None,
                    inputs=["u"], outputs=["x"], states=["x"], name="lag")


@pytest.mark.parametrize("make", [first_order_lag_ss, first_order_lag_nlsys])
def test_response_metrics_matches_tracking_metrics_on_the_same_arrays(make):
    sys = make()
    t = np.linspace(0.0, 5.0, 251)
    u = np.where(t < 2.5, 1.0, -0.5)
    resp = ct.input_output_response(sys, t, u)
    ref = np.where(t < 2.5, 1.0, -0.5)
    y = np.asarray(resp.y).reshape(1, -1)
    expected = tracking_metrics(t, y - ref, u[None, :], settle_tol=0.05)
    out = sys.output_labels[0]
    assert response_metrics(resp, ref, [out], ["u"]) == expected
    assert response_metrics(resp, ref[None, :], out, "u") == expected
    assert response_metrics(resp, ref, [0], ["u"]).iae == expected.iae
    # the lag tracks a step with rate 2: e = exp(-2t) from t = 0, so ts = ln(20)/2
    # measured on the first half only
    first = t <= 2.4
    ts = settling_time(t[first], (y - ref)[0, first], tol=0.05)
    assert abs(ts - np.log(20.0) / 2) < 0.02


def test_response_metrics_on_a_mimo_closed_loop():
    # two decoupled lags under proportional control, outputs y and u exposed
    A = np.diag([-1.0, -3.0])
    K = np.diag([2.0, 1.0])
    closed = ct.ss(A - K, K, np.vstack([np.eye(2), -K]), np.vstack([np.zeros((2, 2)), K]),
                   inputs=["r0", "r1"], outputs=["y0", "y1", "u0", "u1"])
    t = np.linspace(0.0, 4.0, 201)
    r = np.vstack([np.ones_like(t), 0.5 * np.sin(t)])
    resp = ct.input_output_response(closed, t, r, X0=[0.3, -0.2])
    y = resp.outputs
    expected = tracking_metrics(t, y[:2] - r, y[2:])
    assert response_metrics(resp, r, ["y0", "y1"], ["u0", "u1"]) == expected
    assert response_metrics(resp, r, [0, 1], [2, 3]) == expected
    # names can also refer to inputs: the references themselves give zero error
    assert response_metrics(resp, r, ["r0", "r1"]).iae == 0.0


# -- validation ------------------------------------------------------------

T10 = np.linspace(0.0, 1.0, 10)


@pytest.mark.parametrize("call, err, match", [
    (lambda: iae(np.ones((3, 2)), np.ones(3)), ValueError,
     r"t: expected a strictly increasing 1-D array; received shape \(3, 2\)"),
    (lambda: iae([0.0, 1.0, 1.0], [1, 2, 3]), ValueError,
     r"t: expected a strictly increasing 1-D array; received t\[1\] = 1"),
    (lambda: iae([0.0], [1.0]), ValueError, "t: expected at least 2 samples; received 1"),
    (lambda: iae([0.0, np.nan], [1.0, 1.0]), ValueError, "t: expected finite times"),
    (lambda: iae("abc", [1.0]), TypeError, "t: expected a strictly increasing 1-D array"),
    (lambda: iae(T10, np.ones(9)), ValueError, "e: expected 10 samples to match t; received 9"),
    (lambda: ise(T10, np.ones((2, 3, 10))), ValueError, r"e: .*received shape \(2, 3, 10\)"),
    (lambda: itae(T10, np.r_[np.ones(9), np.inf]), ValueError, "e: expected finite values"),
    (lambda: rms_error(T10, np.ones(10), window=(0.5, 0.2)), ValueError,
     r"window: expected t0 < t1; received \(0.5, 0.2\)"),
    (lambda: rms_error(T10, np.ones(10), window=(0.01, 0.1)), ValueError,
     "window: expected at least 2 samples"),
    (lambda: peak_error(T10, np.ones(10), window=3.0), TypeError,
     "window: expected None or a pair"),
    (lambda: control_energy(T10, np.ones((2, 11))), ValueError,
     "u: expected 10 samples to match t; received 11"),
    (lambda: chattering_index(T10, np.full(10, np.nan)), ValueError, "u: expected finite values"),
    (lambda: settling_time(T10, np.ones(10), tol=0.0), ValueError,
     "tol: expected a finite positive number; received 0.0"),
    (lambda: settling_time(T10, np.ones(10), tol="0.1"), TypeError, "tol: expected a finite positive number; received .0.1. \\(a string"),
    (lambda: settling_time(T10, np.ones(10), scale="final"), ValueError,
     "scale: expected None, a positive number, 'initial' or 'peak'; received 'final'"),
    (lambda: settling_time(T10, np.ones(10), scale=-1.0), ValueError, "scale: expected a finite"),
    (lambda: tracking_metrics(T10, np.ones(10), settle_tol=-1), ValueError, "settle_tol"),
    (lambda: tracking_metrics(T10, np.ones(10), settle_scale="x"), ValueError, "settle_scale"),
    (lambda: tracking_metrics(T10, np.ones(10), np.ones(3)), ValueError,
     "u: expected 10 samples to match t; received 3"),
])
def test_bad_inputs_raise_naming_the_argument(call, err, match):
    with pytest.raises(err, match=match):
        call()


@pytest.fixture(scope="module")
def lag_response():
    t = np.linspace(0.0, 1.0, 21)
    return ct.input_output_response(first_order_lag_ss(), t, np.ones_like(t))


@pytest.mark.parametrize("kwargs, err, match", [
    ({"refs": np.ones(20), "outputs": "y"}, ValueError, r"refs: expected shape \(1, 21\)"),
    ({"refs": np.ones((2, 21)), "outputs": "y"}, ValueError, r"received shape \(2, 21\)"),
    ({"refs": np.r_[np.ones(20), np.nan], "outputs": "y"}, ValueError, "refs: expected finite"),
    ({"refs": np.ones(21), "outputs": "z"}, ValueError, "outputs: signal 'z' not found"),
    ({"refs": np.ones(21), "outputs": [3]}, ValueError, "outputs: output index 3 out of range"),
    ({"refs": np.ones(21), "outputs": []}, ValueError, "outputs: expected at least one signal"),
    ({"refs": np.ones(21), "outputs": [1.5]}, TypeError, "outputs: expected signal names"),
    ({"refs": np.ones(21), "outputs": "y", "controls": ["v"]}, ValueError,
     "controls: signal 'v' not found"),
])
def test_bad_response_arguments_raise_naming_the_argument(lag_response, kwargs, err, match):
    with pytest.raises(err, match=match):
        response_metrics(lag_response, **kwargs)


def test_wrong_entry_point_is_a_type_error(lag_response):
    with pytest.raises(TypeError, match="t: expected an array of times; received a TimeResponseData"):
        tracking_metrics(lag_response, np.ones(21))
    with pytest.raises(TypeError, match="resp: expected a control.TimeResponseData"):
        response_metrics(np.ones(21), np.ones(21), "y")


def test_multi_trace_response_is_rejected():
    sys = ct.ss(-np.eye(2), np.eye(2), np.eye(2), 0)
    resp = ct.step_response(sys, np.linspace(0.0, 1.0, 11))
    with pytest.raises(ValueError, match="resp: expected a single-trace response; received 2"):
        response_metrics(resp, np.ones((1, 11)), [0])
