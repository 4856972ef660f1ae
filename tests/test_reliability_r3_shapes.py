"""Reliability, third round (issue 25), class 4: a shape that changes during a run.

A user's function (a plant's ``f`` or ``G``, an input transform's ``T``,
``dynamics(x, u)``, a controller's nominal model ``f0``/``G0``) is checked
at its probe points when the block is built; here it returns another shape
only once the state is inside a band (0.2 < x[0] < 0.3, which the probe
point and the compiled engine's seeded check points miss). Without a check
at every evaluation, numpy broadcasts (a scalar f, a 1-d G) or the compiled
plant reads a corner of the value (a longer f, a larger G), and the run ends
with a wrong answer. Both engines must stop with a :class:`SimulationError`
naming the block, the function, a time near the crossing of the band and
both shapes; and a correct plant's results must not change.
"""

import re

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.bases import HatBasis

BUDGET = 20_000
ENGINES = ["python-control", "compiled"]
NAME = "shaky"


# -- first-order plants (n = 1): f, G, T, dynamics that change shape in the band ----------

def f_ok(x):
    return -x


def G_ok(x):
    return np.eye(1)


def f_longer(x):
    return np.append(-x, 0.0) if 0.2 < x[0] < 0.3 else -x


def f_scalar(x):
    return -x[0] if 0.2 < x[0] < 0.3 else -x


def G_larger(x):
    return np.eye(2) if 0.2 < x[0] < 0.3 else np.eye(1)


def G_vector(x):
    return np.ones(1) if 0.2 < x[0] < 0.3 else np.eye(1)


def T_larger(x):
    return np.eye(2) if 0.2 < x[0] < 0.3 else np.eye(1)


def dynamics_longer(x, u):
    return np.append(-x + u, 0.0) if 0.2 < x[0] < 0.3 else -x + u


# -- mechanical plants (n = 1 position, x = (q, qdot)) -------------------------------------

def fm_ok(x):
    return -x[:1] - x[1:]


def fm_longer(x):
    return np.append(-x[:1] - x[1:], 0.0) if 0.2 < x[0] < 0.3 else -x[:1] - x[1:]


def fm_scalar(x):
    return -x[0] - x[1] if 0.2 < x[0] < 0.3 else -x[:1] - x[1:]


def Gm_larger(x):
    return np.eye(2) if 0.2 < x[0] < 0.3 else np.eye(1)


def _controller(plant, **kw):
    net = anc.Network(HatBasis(-1.0, 1.0, 5), inputs=0, rate=1.0)
    return anc.NeuralSMCController(plant, [net], None, [[0.5]], [[2.0]], name="nsmc", **kw)


def _run(plant, engine, T=1.0, t_eval=None, **ctrl_kw):
    """The loop of ``plant`` tracking a step to 0.5 (x[0] crosses the band near t = 0.12 s)."""
    cl = anc.closed_loop(plant, _controller(plant, **ctrl_kw))
    t = np.linspace(0.0, T, 11)
    nref = cl.ninputs
    U = np.zeros((nref, t.size))
    U[0] = 0.5                                   # x_d (or q_d); its derivatives 0
    X0 = anc.closed_loop_initial_state(cl, np.zeros(plant.nstates))
    return anc.simulate(cl, t, U, X0, engine=engine, max_evaluations=BUDGET, t_eval=t_eval)


def _crossing(plant, level=0.2, **ctrl_kw):
    """When a correct plant's x[0] first exceeds ``level`` (python-control, a fine grid)."""
    t = np.linspace(0.0, 1.0, 1001)
    resp, _ = _run(plant, "python-control", t_eval=t, **ctrl_kw)
    return float(t[np.argmax(resp.states[0] > level)])


@pytest.fixture(scope="module")
def crossing():
    return {"affine": _crossing(anc.control_affine_plant(f_ok, G_ok, n=1)),
            "mechanical": _crossing(anc.mechanical_plant(fm_ok, G_ok, 1))}


def _assert_shape_error(exc, function, expected, received, t_cross, block=NAME):
    msg = str(exc)
    assert f"block {block!r}" in msg, msg
    assert f"{function}: expected shape {expected}" in msg, msg
    assert f"received shape {received}" in msg, msg
    t = float(re.search(r"at t = ([-+.\deE]+) s", msg).group(1))
    assert abs(t - t_cross) < 0.02, (t, t_cross, msg)
    assert "Traceback" not in msg and "gufunc" not in msg and "broadcast" not in msg


AFFINE = [  # (id, f, G, function, expected, received, compiles)
    ("f-longer", f_longer, G_ok, "f", (1,), (2,), True),
    ("f-scalar", f_scalar, G_ok, "f", (1,), (), False),
    ("G-larger", f_ok, G_larger, "G", (1, 1), (2, 2), True),
    ("G-vector", f_ok, G_vector, "G", (1, 1), (1,), False),
]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("f, G, function, expected, received, compiles",
                         [c[1:] for c in AFFINE], ids=[c[0] for c in AFFINE])
def test_control_affine_plant_shape_change_mid_run(f, G, function, expected, received,
                                                    compiles, engine, crossing):
    plant = anc.control_affine_plant(f, G, n=1, name=NAME)
    _assert_shape_change_fails(plant, engine, compiles, function, expected, received,
                               crossing["affine"])


def _assert_shape_change_fails(plant, engine, compiles, function, expected, received, at):
    """The run of ``plant`` fails with the shape error, on ``engine``, or on 'auto' where the
    compiled engine refuses a plant that numba cannot compile."""
    if engine == "compiled" and not compiles:
        # numba types a function statically: one returning an array here and a number
        # there (or a 2-d and a 1-d array) does not compile, so the compiled engine
        # refuses the plant, and 'auto' runs it on python-control, which checks it
        with pytest.raises(ValueError, match=r"cannot run .*numba could not compile"):
            _run(plant, "compiled")
        engine = "auto"
    with pytest.raises(anc.SimulationError) as info:
        _run(plant, engine)
    _assert_shape_error(info.value, function, expected, received, at)
    return info.value


MECHANICAL = [
    ("f-longer", fm_longer, G_ok, "f", (1,), (2,), True),
    ("f-scalar", fm_scalar, G_ok, "f", (1,), (), False),
    ("G-larger", fm_ok, Gm_larger, "G", (1, 1), (2, 2), True),
]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("f, G, function, expected, received, compiles",
                         [c[1:] for c in MECHANICAL], ids=[c[0] for c in MECHANICAL])
def test_mechanical_plant_shape_change_mid_run(f, G, function, expected, received, compiles,
                                               engine, crossing):
    plant = anc.mechanical_plant(f, G, 1, name=NAME)
    error = _assert_shape_change_fails(plant, engine, compiles, function, expected, received,
                                       crossing["mechanical"])
    assert "positions" in str(error)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("kind", ["affine", "mechanical"])
def test_input_transform_shape_change_mid_run(kind, engine, crossing):
    base = (anc.control_affine_plant(f_ok, G_ok, n=1) if kind == "affine"
            else anc.mechanical_plant(fm_ok, G_ok, 1))
    plant = anc.input_transform(base, T_larger, name=NAME)
    with pytest.raises(anc.SimulationError) as info:
        _run(plant, engine)
    _assert_shape_error(info.value, "T", (1, 1), (2, 2), crossing[kind])


@pytest.mark.parametrize("engine", ENGINES)
def test_dynamics_shape_change_mid_run(engine, crossing):
    plant = anc.control_affine_plant(f_ok, G_ok, n=1, dynamics=dynamics_longer, name=NAME)
    with pytest.raises(anc.SimulationError) as info:
        _run(plant, engine)
    _assert_shape_error(info.value, "dynamics", (1,), (2,), crossing["affine"])


@pytest.mark.parametrize("which", ["f0", "G0"])
def test_controller_nominal_model_shape_change_mid_run(which, crossing):
    plant = anc.control_affine_plant(f_ok, G_ok, n=1, name=NAME)
    kw = {"f0": f_longer} if which == "f0" else {"G0": G_larger}
    with pytest.raises(anc.SimulationError) as info:
        _run(plant, "auto", **kw)                # f0/G0 run on python-control
    expected, received = ((1,), (2,)) if which == "f0" else ((1, 1), (2, 2))
    # the nominal model changes the loop: the crossing of the loop with a correct one
    t_cross = _crossing(plant, **({"f0": f_ok} if which == "f0" else {"G0": G_ok}))
    _assert_shape_error(info.value, which, expected, received, t_cross, block="nsmc")


def _features(Z):
    """Five features; six for a point in (0.31, 0.34), which the basis's sample points miss."""
    k = 6 if np.any((Z[:, 0] > 0.31) & (Z[:, 0] < 0.34)) else 5
    return np.hstack([Z ** i for i in range(k)])


def test_function_basis_shape_change_mid_run():
    # a FunctionBasis checks its features' shape at every evaluation (issue 10); here the
    # run says so with the controller's name and the time
    plant = anc.control_affine_plant(f_ok, G_ok, n=1, name=NAME)
    net = anc.Network(anc.FunctionBasis(_features, -1.0, 1.0), inputs=0, rate=1.0)
    ctrl = anc.NeuralSMCController(plant, [net], None, [[0.5]], [[2.0]], name="nsmc")
    cl = anc.closed_loop(plant, ctrl)
    t = np.linspace(0.0, 1.0, 11)
    U = np.vstack([np.full(t.size, 0.5), np.zeros(t.size)])
    X0 = anc.closed_loop_initial_state(cl, [0.0])
    with pytest.raises(anc.SimulationError) as info:
        anc.simulate(cl, t, U, X0, max_evaluations=BUDGET)
    msg = str(info.value)
    assert "block 'nsmc'" in msg and "func: expected features of shape (1, 5)" in msg, msg
    assert "received shape (1, 6)" in msg, msg
    t_err = float(re.search(r"at t = ([-+.\deE]+) s", msg).group(1))
    t_cross = _crossing(anc.control_affine_plant(f_ok, G_ok, n=1), level=0.31)
    assert abs(t_err - t_cross) < 0.02, (t_err, t_cross, msg)


def test_the_error_outside_simulate_names_block_function_time_and_shapes():
    plant = anc.control_affine_plant(f_longer, G_ok, n=1, name=NAME)
    with pytest.raises(ValueError, match=r"block 'shaky', at t = 0\.5 s: f: expected shape "
                                         r"\(1,\) for n = 1; received shape \(2,\)"):
        plant.dynamics(0.5, np.array([0.25]), np.array([0.0]))


@pytest.mark.parametrize("make", [
    lambda: anc.control_affine_plant(f_ok, G_ok, n=1),
    lambda: anc.control_affine_plant(lambda x: [-x[0]], lambda x: [[1.0]], n=1),  # lists
    lambda: anc.mechanical_plant(fm_ok, G_ok, 1),
    lambda: anc.input_transform(anc.control_affine_plant(f_ok, G_ok, n=1),
                                lambda x: np.eye(1)),
], ids=["affine", "lists", "mechanical", "transform"])
def test_a_correct_plant_is_unchanged(make):
    plant = make()
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, u = rng.normal(size=plant.nstates), rng.normal(size=plant.ninputs)
        n = plant.ninputs
        want = -x[:n] - x[n:] + u if plant.nstates == 2 * n else -x + u
        if plant.nstates == 2 * n:
            want = np.concatenate([x[n:], want])
        np.testing.assert_array_equal(plant.dynamics(0.3, x, u), want)
    results = {}
    for engine in ["python-control", "auto"]:
        resp, info = _run(plant, engine)
        assert resp.success
        results[info["engine"]] = resp.states
    if "compiled" in results:
        np.testing.assert_allclose(results["compiled"], results["python-control"],
                                   rtol=1e-6, atol=1e-8)


# -- the baselines' designer's model (issue 25): its f and G are checked at every call -------
# Feedforward (the LQR baselines) and computed torque call the model at every evaluation
# (python-control: these blocks do not run compiled); a model whose f changes shape in the
# band stops the run naming the controller's block, the model's function and both shapes.

def _ramp_ref(cl, T=0.6):
    """A reference that ramps into the band and stays there (x_d = min(t, 0.25)): the
    solver's steps, long on a loop that tracks well, cannot step over it."""
    t = np.linspace(0.0, T, 7)
    U = np.zeros((cl.ninputs, t.size))
    U[0] = np.minimum(t, 0.25)                   # x_d (or q_d); its derivatives 0
    return t, U


def _assert_model_shape_error(exc, block, function, expected, received):
    msg = str(exc)
    assert f"block {block!r}" in msg and re.search(r"at t = [-+.\deE]+ s", msg), msg
    assert f"the model 'model''s {function}: expected shape {expected}" in msg, msg
    assert f"received shape {received}" in msg, msg
    assert "broadcast" not in msg and "singular" not in msg, msg


@pytest.mark.parametrize("f, received", [(f_scalar, ()), (f_longer, (2,))],
                         ids=["f-scalar", "f-longer"])
def test_lqr_baseline_model_shape_change_mid_run(f, received):
    plant = anc.control_affine_plant(f_ok, G_ok, n=1, name="plant")
    model = anc.control_affine_plant(f, G_ok, n=1, name="model")
    ctrl = anc.lqr_baseline(model, Q=1.0, Qi=1.0, R=1.0, name="lqr")
    cl = anc.closed_loop(plant, ctrl)
    t, U = _ramp_ref(cl)
    X0 = anc.closed_loop_initial_state(cl, np.zeros(1))
    with pytest.raises(anc.SimulationError) as info:
        anc.simulate(cl, t, U, X0, engine="python-control", max_evaluations=BUDGET)
    _assert_model_shape_error(info.value, "lqr", "f", (1,), received)


@pytest.mark.parametrize("f, received", [(fm_scalar, ()), (fm_longer, (2,))],
                         ids=["f-scalar", "f-longer"])
def test_computed_torque_model_shape_change_mid_run(f, received):
    plant = anc.mechanical_plant(fm_ok, G_ok, 1, name="plant")
    model = anc.mechanical_plant(f, G_ok, 1, name="model")
    ctrl = anc.computed_torque_baseline(model, omega=10.0, name="ct")
    cl = anc.closed_loop(plant, ctrl)
    t, U = _ramp_ref(cl, T=1.0)          # the law calls f at the measured state: it follows
    X0 = anc.closed_loop_initial_state(cl, np.zeros(2))
    with pytest.raises(anc.SimulationError) as info:
        anc.simulate(cl, t, U, X0, engine="python-control", max_evaluations=BUDGET)
    _assert_model_shape_error(info.value, "ct", "f", (1,), received)


# -- values that are not real numbers (issue 25): complex or bool, mid-run ------------------

def f_complex(x):
    return -x + 0.1j if 0.2 < x[0] < 0.3 else -x


def G_bool(x):
    return np.ones((1, 1), dtype=bool) if 0.2 < x[0] < 0.3 else np.eye(1)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("f, G, function, dtype", [(f_complex, G_ok, "f", "complex128"),
                                                   (f_ok, G_bool, "G", "bool")],
                         ids=["f-complex", "G-bool"])
def test_a_value_that_is_not_real_stops_the_run(f, G, function, dtype, engine):
    plant = anc.control_affine_plant(f, G, n=1, name=NAME)
    if engine == "compiled":
        # numba types the function statically: a complex (bool) here and a float there
        # does not compile, so the compiled engine refuses the plant; 'auto' checks it
        with pytest.raises(ValueError, match=r"cannot run .*numba could not compile"):
            _run(plant, "compiled")
        engine = "auto"
    with _no_complex_warning():
        with pytest.raises(anc.SimulationError) as info:
            _run(plant, engine)
    msg = str(info.value)
    assert f"block {NAME!r}" in msg, msg
    assert f"{function}: expected real numbers of shape" in msg and f"received {dtype}" in msg


def _no_complex_warning():
    import contextlib
    import warnings

    @contextlib.contextmanager
    def quiet():
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            yield
    return quiet()


def test_shaped_refuses_complex_and_bool_and_keeps_the_fast_path():
    from adaptive_nn_control._checks import NotRealError, ShapeError, shaped
    v = np.zeros(2)
    assert shaped(v, (2,), "f") is v
    assert shaped(np.arange(2), (2,), "f").dtype.kind == "i"
    np.testing.assert_array_equal(shaped([1, 2], (2,), "f"), [1.0, 2.0])
    for bad, dtype in [(np.zeros(2, complex), "complex128"), ([True, False], "bool")]:
        with pytest.raises(NotRealError, match=rf"^block 'b', at t = 0\.5 s: f: expected "
                                               rf"real numbers of shape \(2,\); received "
                                               rf"{dtype}$") as info:
            shaped(bad, (2,), "f", "b", 0.5)
        assert isinstance(info.value, ShapeError)
