"""Command filters and sampled references: properties, not recorded numbers."""

import math
import warnings

import control as ct
import numpy as np
import pytest

from adaptive_nn_control.signals import (
    command_filter,
    command_filter_initial_state,
    sample_reference,
    sinusoid,
)
from adaptive_nn_control.signals.sampled import NUMERIC_STEP

TIGHT = dict(solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-11))


def simulate(sys, T, U, X0=0.0, params=None):
    return ct.input_output_response(sys, T, U, X0, params=params, squeeze=False, **TIGHT)


def settling_time(t, y, target, band=0.02):
    """Last time |y - target| leaves a band of `band` times the step size."""
    err = np.abs(y - target)
    size = abs(target - y[0])
    outside = np.nonzero(err > band * size)[0]
    return t[0] if outside.size == 0 else t[min(outside[-1] + 1, t.size - 1)]


def tracker(n, name="trk", k=3.0):
    """Downstream block with inputs xd[i], xd_dot[i]: x' = xd_dot + k (xd - x)."""
    def updfcn(t, x, u, params):
        return u[n:] + k * (u[:n] - x)

    return ct.nlsys(updfcn, None, inputs=[f"xd[{i}]" for i in range(n)]
                    + [f"xd_dot[{i}]" for i in range(n)],
                    states=[f"x[{i}]" for i in range(n)], outputs=[f"x[{i}]" for i in range(n)],
                    name=name, dt=0)


# -- command filter: structure -----------------------------------------------------

@pytest.mark.parametrize("n", [1, 3])
def test_signal_names_and_params(n):
    filt = command_filter(n, omega=2.0, zeta=0.7)
    assert filt.input_labels == [f"r[{i}]" for i in range(n)]
    assert filt.output_labels == [f"xd[{i}]" for i in range(n)] + [f"xd_dot[{i}]" for i in range(n)]
    assert filt.state_labels == [f"xd_f[{i}]" for i in range(n)] + [f"xd_dot_f[{i}]" for i in range(n)]
    assert set(filt.params) == {"cmdfilt_omega", "cmdfilt_zeta"}
    assert filt.name == "cmdfilt" and filt.isctime()


def test_custom_names_prefix_params_and_labels():
    filt = command_filter(2, name="pitch", ref="yd", cmd="c")
    assert filt.input_labels == ["c[0]", "c[1]"]
    assert filt.output_labels == ["yd[0]", "yd[1]", "yd_dot[0]", "yd_dot[1]"]
    assert set(filt.params) == {"pitch_omega", "pitch_zeta"}


def test_outputs_are_the_states():
    rng = np.random.default_rng(1)
    filt = command_filter(3, omega=rng.uniform(0.5, 4, 3), zeta=rng.uniform(0.3, 2, 3))
    for _ in range(5):
        x, u = rng.normal(size=6), rng.normal(size=3)
        np.testing.assert_array_equal(filt.output(0.0, x, u), x)
        # the first half of the state derivative is the second half of the state
        np.testing.assert_array_equal(filt.dynamics(0.0, x, u)[:3], x[3:])


# -- command filter: dynamics ------------------------------------------------------

def test_step_response_settles_to_the_command():
    rng = np.random.default_rng(2)
    n = 3
    omega = rng.uniform(1.0, 3.0, n)
    zeta = rng.uniform(0.4, 1.5, n)
    r = rng.normal(scale=5.0, size=n)
    filt = command_filter(n, omega=omega, zeta=zeta)
    T = np.linspace(0, 40 / (zeta * omega).min(), 801)   # many time constants
    resp = simulate(filt, T, np.outer(r, np.ones_like(T)))
    xd = resp.outputs[:n]
    xd_dot = resp.outputs[n:]
    np.testing.assert_allclose(xd[:, -1], r, rtol=1e-6, atol=1e-8)      # DC gain 1
    np.testing.assert_allclose(xd_dot[:, -1], 0.0, atol=1e-6)


@pytest.mark.parametrize("zeta", [1.0, 1.5, 3.0])
def test_no_overshoot_when_critically_or_over_damped(zeta):
    filt = command_filter(2, omega=[1.0, 4.0], zeta=zeta)
    T = np.linspace(0, 30, 1501)
    r = np.array([[2.0], [-1.0]]) * np.ones_like(T)
    resp = simulate(filt, T, r)
    xd = resp.outputs[:2]
    assert np.all(xd[0] <= 2.0 + 1e-9) and np.all(xd[1] >= -1.0 - 1e-9)
    # monotone: xd_dot never changes sign
    assert np.all(resp.outputs[2] >= -1e-9) and np.all(resp.outputs[3] <= 1e-9)


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.8])
def test_underdamped_overshoot_matches_second_order_formula(zeta):
    omega = 2.0
    filt = command_filter(1, omega=omega, zeta=zeta)
    tp = math.pi / (omega * math.sqrt(1 - zeta**2))       # analytic peak time
    T = np.linspace(0, 2 * tp, 801)                        # T[400] == tp
    resp = simulate(filt, T, np.ones_like(T))
    xd, xd_dot = resp.outputs
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert xd[400] - 1.0 == pytest.approx(expected, rel=1e-6)
    assert xd.max() == pytest.approx(xd[400], abs=1e-9)
    assert abs(xd_dot[400]) < 1e-7


def test_xd_dot_is_the_derivative_of_xd():
    rng = np.random.default_rng(3)
    n = 2
    omega, zeta = np.array([1.5, 3.0]), np.array([0.6, 1.0])
    filt = command_filter(n, omega=omega, zeta=zeta)
    T = np.linspace(0, 6, 3001)
    dt = T[1] - T[0]
    r = rng.normal(size=n)
    X0 = command_filter_initial_state(n, rng.normal(size=n), rng.normal(size=n))
    resp = simulate(filt, T, np.outer(r, np.ones_like(T)), X0=X0)
    xd, xd_dot = resp.outputs[:n], resp.outputs[n:]
    # third derivative from the filter's ODE bounds the finite-difference errors
    w, zw = omega[:, None], (zeta * omega)[:, None]
    xdd = w**2 * (r[:, None] - xd) - 2 * zw * xd_dot
    xddd = -(w**2) * xd_dot - 2 * zw * xdd
    bound = np.abs(xddd).max()
    # centred differences: error about dt^2 |xd'''| / 6
    num = np.gradient(xd, dt, axis=1)
    np.testing.assert_allclose(num[:, 1:-1], xd_dot[:, 1:-1], rtol=0,
                               atol=dt**2 / 6 * bound * 2 + 1e-7)
    # xd is the integral of xd_dot: trapezoid error about t dt^2 |xd'''| / 12
    steps = 0.5 * (xd_dot[:, 1:] + xd_dot[:, :-1]) * dt
    integ = xd[:, :1] + np.concatenate([np.zeros((n, 1)), np.cumsum(steps, axis=1)], axis=1)
    np.testing.assert_allclose(integ, xd, rtol=0, atol=T[-1] * dt**2 * bound / 6 + 1e-7)


def test_poles_are_roots_of_the_characteristic_polynomial():
    rng = np.random.default_rng(4)
    n = 3
    omega = rng.uniform(0.5, 5.0, n)
    zeta = np.array([0.3, 1.0, 2.5])
    filt = command_filter(n, omega=omega, zeta=zeta)
    x0 = rng.normal(size=2 * n)
    lin = ct.linearize(filt, x0, rng.normal(size=n))   # linear: any operating point
    A = lin.A
    for i, (w, z) in enumerate(zip(omega, zeta)):
        idx = [i, n + i]
        np.testing.assert_allclose(np.poly(A[np.ix_(idx, idx)]), [1.0, 2 * z * w, w**2],
                                   rtol=1e-6, atol=1e-6)
        others = [j for j in range(2 * n) if j not in idx]
        np.testing.assert_allclose(A[np.ix_(idx, others)], 0.0, atol=1e-6)   # decoupled
    expected = np.concatenate([np.roots([1.0, 2 * z * w, w**2]) for w, z in zip(omega, zeta)])
    got = lin.poles()
    for p in expected:        # a double root (zeta = 1) is only sqrt-accurate
        assert np.min(np.abs(got - p)) < 1e-3 * max(1.0, abs(p))
    # unit DC gain from r to xd, zero to xd_dot
    dc = ct.dcgain(lin)
    np.testing.assert_allclose(dc[:n], np.eye(n), atol=1e-6)
    np.testing.assert_allclose(dc[n:], 0.0, atol=1e-6)


def test_linearize_honours_params_override():
    filt = command_filter(1, omega=1.0, zeta=1.0)
    lin = ct.linearize(filt, [0, 0], [0], params={"cmdfilt_omega": 3.0, "cmdfilt_zeta": 0.5})
    np.testing.assert_allclose(np.sort_complex(lin.poles()),
                               np.sort_complex(np.roots([1.0, 3.0, 9.0])), atol=1e-5)


# -- command filter: params ------------------------------------------------------------

def test_larger_omega_override_settles_faster():
    filt = command_filter(1, omega=1.0)
    T = np.linspace(0, 30, 1501)
    U = np.ones_like(T)
    times = []
    for w in (0.5, 1.0, 2.0, 4.0):
        resp = simulate(filt, T, U, params={"cmdfilt_omega": w})
        times.append(settling_time(T, resp.outputs[0], 1.0))
    assert all(a > b for a, b in zip(times, times[1:]))
    # critically damped: settling time scales as 1/omega
    assert times[0] / times[-1] == pytest.approx(8.0, rel=0.03)


def test_override_equals_a_rebuilt_filter_and_does_not_mutate():
    T = np.linspace(0, 10, 201)
    U = np.vstack([np.ones_like(T), -0.5 * np.ones_like(T)])
    X0 = [0.0, 0.3, 0.2, 0.0]
    filt = command_filter(2, omega=1.0, zeta=1.0)
    over = simulate(filt, T, U, X0, params={"cmdfilt_omega": [2.0, 0.5], "cmdfilt_zeta": 0.7})
    fresh = simulate(command_filter(2, omega=[2.0, 0.5], zeta=0.7), T, U, X0)
    np.testing.assert_allclose(over.outputs, fresh.outputs, rtol=1e-8, atol=1e-10)
    assert filt.params == {"cmdfilt_omega": 1.0, "cmdfilt_zeta": 1.0}
    again = simulate(filt, T, U, X0)                  # defaults are back
    default = simulate(command_filter(2), T, U, X0)
    np.testing.assert_allclose(again.outputs, default.outputs, rtol=1e-10, atol=1e-12)
    assert not np.allclose(again.outputs, over.outputs, atol=1e-3)


def test_bad_params_override_is_named():
    filt = command_filter(2)
    with pytest.raises(ValueError, match="cmdfilt_omega"):
        filt.dynamics(0.0, np.zeros(4), np.zeros(2), params={"cmdfilt_omega": [1.0, 2.0, 3.0]})


def test_per_channel_arrays_are_independent():
    T = np.linspace(0, 10, 201)
    U = np.ones((2, T.size))
    both = simulate(command_filter(2, omega=[1.0, 3.0], zeta=[1.0, 0.5]), T, U)
    one = simulate(command_filter(1, omega=3.0, zeta=0.5), T, U[:1])
    np.testing.assert_allclose(both.outputs[[1, 3]], one.outputs, rtol=1e-8, atol=1e-10)


# -- command filter: interconnection -----------------------------------------------------

def test_interconnect_by_signal_names_tracks_the_filtered_command():
    n = 2
    filt = command_filter(n, omega=[2.0, 1.0])
    trk = tracker(n)
    sys = ct.interconnect([filt, trk], inplist=filt.input_labels, inputs=filt.input_labels,
                          outlist=trk.output_labels + filt.output_labels[:n],
                          outputs=["x[0]", "x[1]", "xd[0]", "xd[1]"])
    assert sys.input_labels == ["r[0]", "r[1]"]
    T = np.linspace(0, 10, 1001)
    U = np.vstack([np.ones_like(T), -2 * np.ones_like(T)])
    resp = simulate(sys, T, U)
    # x' - xd' = -k (x - xd) and x(0) = xd(0): perfect tracking of the filter
    np.testing.assert_allclose(resp.outputs[:n], resp.outputs[n:], atol=1e-7)
    np.testing.assert_allclose(resp.outputs[:n, -1], [1.0, -2.0], atol=1e-3)


def test_two_filters_in_one_interconnect_keep_their_own_params():
    fa = command_filter(1, omega=1.0, name="fa", ref="ya", cmd="ra")
    fb = command_filter(1, omega=1.0, name="fb", ref="yb", cmd="rb")
    sys = ct.interconnect([fa, fb], inplist=["ra[0]", "rb[0]"], inputs=["ra", "rb"],
                          outlist=["fa.ya[0]", "fb.yb[0]"], outputs=["ya", "yb"],
                          ignore_outputs=["ya_dot[0]", "yb_dot[0]"])
    assert {"fa_omega", "fb_omega", "fa_zeta", "fb_zeta"} <= set(sys.params)
    T = np.linspace(0, 10, 1001)
    resp = simulate(sys, T, np.ones((2, T.size)), params={"fb_omega": 4.0})
    ya, yb = resp.outputs
    assert settling_time(T, yb, 1.0) < settling_time(T, ya, 1.0)
    ref = simulate(command_filter(1, omega=4.0), T, np.ones_like(T))
    np.testing.assert_allclose(yb, ref.outputs[0], atol=1e-8)


def test_feeds_the_neural_controller_by_name():
    import adaptive_nn_control as anc
    plant = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1)
    _, clsys = anc.create_neural_smc_iosystem(plant, G_lower=[[0.5]], G_upper=[[2.0]])
    filt = command_filter(1, omega=2.0)
    outs = list(plant.output_labels) + ["xd[0]"]
    unused = [y for y in clsys.output_labels if y not in outs]
    with warnings.catch_warnings():
        warnings.simplefilter("error")        # every controller input must be wired
        sys = ct.interconnect([filt, clsys], inplist=["r[0]"], inputs=["r[0]"],
                              outlist=outs, outputs=outs, ignore_outputs=unused)
    assert sys.input_labels == ["r[0]"]
    assert sys.nstates == filt.nstates + clsys.nstates


def test_initial_state_at_the_command_is_an_equilibrium():
    rng = np.random.default_rng(5)
    r = rng.normal(size=3)
    filt = command_filter(3, omega=rng.uniform(1, 3, 3), zeta=rng.uniform(0.2, 2, 3))
    x0 = command_filter_initial_state(3, xd0=r)
    np.testing.assert_array_equal(x0, np.concatenate([r, np.zeros(3)]))
    np.testing.assert_allclose(filt.dynamics(0.0, x0, r), 0.0, atol=1e-14)
    T = np.linspace(0, 5, 51)
    resp = simulate(filt, T, np.outer(r, np.ones_like(T)), X0=x0)
    np.testing.assert_allclose(resp.outputs[:3], np.outer(r, np.ones_like(T)), atol=1e-12)


# -- command filter: validation ------------------------------------------------------------

@pytest.mark.parametrize("n, exc", [(0, ValueError), (-2, ValueError), (1.5, TypeError),
                                    (True, TypeError), ("2", TypeError), (None, TypeError)])
def test_bad_n(n, exc):
    with pytest.raises(exc, match=r"^n: expected an integer >= 1; received"):
        command_filter(n)


@pytest.mark.parametrize("arg", ["omega", "zeta"])
@pytest.mark.parametrize("value, exc, pattern", [
    (0.0, ValueError, "values > 0"),
    (-1.0, ValueError, "values > 0"),
    (np.inf, ValueError, "finite"),
    (np.nan, ValueError, "finite"),
    ([1.0, -1.0], ValueError, "values > 0"),
    ([1.0, 2.0, 3.0], ValueError, r"shape \(\) or \(2,\)\); received shape \(3,\)"),
    ([[1.0, 2.0]], ValueError, r"received shape \(1, 2\)"),
    ("fast", TypeError, "positive number"),
    (None, TypeError, "positive number"),
    (True, TypeError, "positive number"),
])
def test_bad_omega_zeta(arg, value, exc, pattern):
    with pytest.raises(exc, match=rf"^{arg}: expected .*{pattern}"):
        command_filter(2, **{arg: value})


@pytest.mark.parametrize("kw", [dict(name=""), dict(name=3), dict(ref=3), dict(ref=""),
                                dict(cmd=["r"])])
def test_bad_labels(kw):
    (arg,) = kw
    with pytest.raises(TypeError, match=rf"^{arg}: expected a non-empty string; received"):
        command_filter(1, **kw)


def test_ref_equal_to_cmd_is_rejected():
    with pytest.raises(ValueError, match="ref, cmd: expected different"):
        command_filter(1, ref="x", cmd="x")


def test_bad_initial_state():
    with pytest.raises(ValueError, match=r"^xd0: expected a number or shape \(2,\); "
                                         r"received shape \(3,\)"):
        command_filter_initial_state(2, xd0=[1, 2, 3])
    with pytest.raises(ValueError, match="^xd_dot0: expected finite"):
        command_filter_initial_state(1, xd_dot0=np.nan)


# -- sample_reference ------------------------------------------------------------------------

def _poly(t):
    t = np.asarray(t, dtype=float)
    return np.array([t**2 - 1.0, 0.5 * t**3])


def _dpoly(t):
    t = np.asarray(t, dtype=float)
    return np.array([2.0 * t, 1.5 * t**2])


def test_vectorized_callable():
    T = np.linspace(-1, 3, 41)
    U = sample_reference(_poly, T, _dpoly)
    assert U.shape == (4, T.size)
    np.testing.assert_array_equal(U, np.vstack([_poly(T), _dpoly(T)]))


def test_scalar_only_callables_are_called_point_by_point():
    calls = []

    def r(t):
        calls.append(t)
        return [math.sin(t), math.cos(2 * t)]          # fails on arrays

    def dr(t):
        return [math.cos(t), -2 * math.sin(2 * t)]

    T = np.linspace(0, 2, 21)
    U = sample_reference(r, T, dr)
    np.testing.assert_allclose(U, np.vstack([np.sin(T), np.cos(2 * T),
                                             np.cos(T), -2 * np.sin(2 * T)]), rtol=1e-15)
    # probe, one failed vectorized try, then one float call per point
    assert [float(t) for t in calls[-T.size:]] == T.tolist()
    assert all(isinstance(t, float) for t in calls[-T.size:])


def test_list_of_scalar_callables_and_constants():
    T = np.linspace(0, 1, 11)
    U = sample_reference([np.exp, math.sin, lambda t: 2.0], T,
                         [np.exp, math.cos, lambda t: 0.0])
    np.testing.assert_allclose(U[:3], np.vstack([np.exp(T), np.sin(T), 2 * np.ones_like(T)]))
    np.testing.assert_allclose(U[3:], np.vstack([np.exp(T), np.cos(T), np.zeros_like(T)]))


def test_vectorized_flag():
    T = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match="funcs: failed when called with the time vector"):
        sample_reference(lambda t: [math.sin(t)], T, lambda t: [math.cos(t)], vectorized=True)
    seen = []
    sample_reference(lambda t: seen.append(np.ndim(t)) or np.array([t]), T,
                     lambda t: np.ones(1), vectorized=False)
    assert set(seen) == {0}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sinusoid_matches_analytic_values_and_derivatives(seed):
    rng = np.random.default_rng(seed)
    n = 3
    A, w, p, c = rng.normal(size=n), rng.uniform(0.1, 3, n), rng.uniform(-3, 3, n), rng.normal(size=n)
    r, dr = sinusoid(A, w, phase=p, offset=c)
    T = np.sort(rng.uniform(0, 20, 50))
    U = sample_reference(r, T, dr, n=n)
    np.testing.assert_allclose(U[:n], c[:, None] + A[:, None] * np.sin(np.outer(w, T) + p[:, None]))
    np.testing.assert_allclose(U[n:], (A * w)[:, None] * np.cos(np.outer(w, T) + p[:, None]))
    # scalar t gives shape (n,) and agrees with the columns
    np.testing.assert_allclose(r(T[7]), U[:n, 7])
    np.testing.assert_allclose(dr(T[7]), U[n:, 7])


def test_sinusoid_derivative_is_consistent_with_numeric():
    r, dr = sinusoid([3.0, 2.0], [0.5, 0.3], phase=[0.0, 0.5])
    T = np.linspace(0, 60, 301)
    exact = sample_reference(r, T, dr)
    num = sample_reference(r, T, numeric=True)
    np.testing.assert_allclose(num, exact, rtol=0, atol=1e-9)


def test_sinusoid_broadcasts_scalars():
    r, dr = sinusoid(1.0, [1.0, 2.0, 3.0])
    assert r(0.5).shape == (3,) and dr(np.zeros(4)).shape == (3, 4)
    np.testing.assert_allclose(dr(0.0), [1.0, 2.0, 3.0])


def test_numeric_derivative_of_polynomials_is_accurate():
    T = np.linspace(-2, 5, 71)
    U = sample_reference(_poly, T, numeric=True)
    np.testing.assert_allclose(U[2:], _dpoly(T), rtol=1e-10, atol=1e-10)
    # custom step, coarser but still fourth order: exact for cubics up to round-off
    U2 = sample_reference(_poly, T, numeric=True, step=1e-2)
    np.testing.assert_allclose(U2[2:], _dpoly(T), rtol=1e-9, atol=1e-9)
    assert 1e-4 < NUMERIC_STEP < 1e-2


def test_sampled_reference_drives_a_block_by_name():
    n = 2
    r, dr = sinusoid([1.0, 0.5], [1.0, 2.0])
    T = np.linspace(0, 5, 2001)
    U = sample_reference(r, T, dr)
    trk = tracker(n, k=2.0)
    resp = simulate(trk, T, U, X0=r(0.0))
    # starts on the reference and x' - xd' = -k (x - xd): stays on it, up to the
    # linear interpolation of U (O(dt^2))
    np.testing.assert_allclose(resp.outputs, U[:n], atol=1e-5)


def test_single_time_point():
    U = sample_reference([np.sin], [0.3], [np.cos])
    np.testing.assert_allclose(U, [[math.sin(0.3)], [math.cos(0.3)]])


# -- sample_reference: validation ------------------------------------------------------------

def test_channel_count_mismatch_is_named():
    T = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match=r"^funcs: expected 2 reference channels; received 3$"):
        sample_reference([np.sin, np.cos, np.exp], T, [np.cos, np.sin, np.exp], n=2)
    with pytest.raises(ValueError, match=r"^derivs: expected 2 reference channels; received 1$"):
        sample_reference([np.sin, np.cos], T, [np.cos])
    with pytest.raises(ValueError, match=r"^derivs: expected 2 reference channels; received 3$"):
        sample_reference(_poly, T, lambda t: np.zeros(3))


def test_derivs_required_unless_numeric():
    with pytest.raises(ValueError, match=r"^derivs: expected .*numeric=True.*received None"):
        sample_reference(_poly, np.linspace(0, 1, 5))
    with pytest.raises(ValueError, match="^numeric: expected False when derivs is given"):
        sample_reference(_poly, np.linspace(0, 1, 5), _dpoly, numeric=True)


@pytest.mark.parametrize("funcs, exc, pattern", [
    (3.0, TypeError, r"^funcs: expected a callable r\(t\) or a list of callables; received float"),
    ([np.sin, 2.0], TypeError, r"^funcs\[1\]: expected a callable"),
    ([], ValueError, r"^funcs: expected a callable or a non-empty list"),
    (lambda t: np.eye(2), ValueError,
     r"^funcs: expected shape \(n,\) for a scalar t; received shape \(2, 2\)"),
    (lambda t: 1 / 0, ValueError, r"^funcs: failed when called at t = 0.0"),
    (lambda t: np.array([1.0, np.nan]), ValueError,
     r"^funcs: returned a non-finite value in channel 1 at t = 0.0"),
    (lambda t: ["a"], ValueError, r"^funcs: expected real numbers"),
])
def test_bad_funcs(funcs, exc, pattern):
    with pytest.raises(exc, match=pattern):
        sample_reference(funcs, np.linspace(0, 1, 5), numeric=True)


def test_inconsistent_point_shape_is_named():
    def r(t):
        if np.ndim(t):
            raise TypeError("scalar only")
        return np.zeros(2) if t < 0.5 else np.zeros(3)

    with pytest.raises(ValueError, match=r"^funcs: expected shape \(2,\) at t = 0.5; "
                                         r"received shape \(3,\)"):
        sample_reference(r, np.linspace(0, 1, 5), r)


@pytest.mark.parametrize("timepts, pattern", [
    ([], r"a non-empty 1-D array; received shape \(0,\)"),
    (np.zeros((2, 3)), r"a non-empty 1-D array; received shape \(2, 3\)"),
    ([0.0, np.inf], "finite time points"),
    ([0.0, 1.0, 1.0], "strictly increasing"),
    ([1.0, 0.0], "strictly increasing"),
])
def test_bad_timepts(timepts, pattern):
    with pytest.raises(ValueError, match=rf"^timepts: expected {pattern}"):
        sample_reference(_poly, timepts, _dpoly)


def test_bad_timepts_type_and_step():
    with pytest.raises(TypeError, match="^timepts: expected a 1-D array"):
        sample_reference(_poly, ["a", "b"], _dpoly)
    with pytest.raises(ValueError, match="^step: expected values > 0"):
        sample_reference(_poly, [0.0, 1.0], numeric=True, step=-1e-3)
    with pytest.raises(TypeError, match="^vectorized: expected None, True or False"):
        sample_reference(_poly, [0.0, 1.0], _dpoly, vectorized="yes")


@pytest.mark.parametrize("kw, exc, pattern", [
    (dict(amplitude=[1.0, 2.0], omega=[1.0, 2.0, 3.0]), ValueError,
     r"^amplitude, omega, phase, offset: expected shapes that broadcast"),
    (dict(amplitude=np.ones((2, 2)), omega=1.0), ValueError,
     r"^amplitude: expected a number or a 1-D array; received shape \(2, 2\)"),
    (dict(amplitude=1.0, omega=np.nan), ValueError, r"^omega: expected finite"),
    (dict(amplitude=1.0, omega=1.0, phase="x"), TypeError, r"^phase: expected a number"),
])
def test_bad_sinusoid(kw, exc, pattern):
    with pytest.raises(exc, match=pattern):
        sinusoid(**kw)
