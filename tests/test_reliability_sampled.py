"""An outsider's pass over issue 12's API: the sampled-data loop, the switch, the modifications.

Each row or test below is an input the first version took without a clear
word, or a result it got wrong:

- a sampled plant's solver that cannot integrate one period (a first step
  longer than the period, tolerances of the wrong shape, events, a
  vectorized right-hand side) was accepted, and failed at the first sample
  from inside scipy;
- ``t_eval`` of a sampled-data loop: one sample or a 2-D array failed deep
  inside python-control or numba, and the two engines disagreed; a
  ``t_eval`` past ``timepts`` ran on linearly extrapolated references, and
  one starting after ``timepts[0]`` silently started the run there (X0 at
  another time);
- a controller's ``adapt`` input left unconnected in the user's own
  ``ct.interconnect`` froze the learning for the whole run, silently;
- periods that differ in round-off (0.1 and 0.3 / 3) were refused with a
  message that printed both as 0.1;
- ``uub_bound`` gave the continuous law's envelope for a sampled-data
  controller, which it does not bound;
- ``paper_example(adapt_input=True)`` returned inputs without the
  ``adapt`` row, so its own loop could not be simulated;
- ``with_weights`` rebuilt the controller from the caller's G bound arrays
  as they were later, not as they were given.

Every simulation is a few samples long or has a budget (``max_evaluations``).
"""

import warnings

import control as ct
import numpy as np
import pytest

import adaptive_nn_control as anc
from conftest import bad_input_tests, case

TS = 0.05


def linear_plant():
    return anc.control_affine_plant(lambda x: -0.7 * x, lambda x: np.array([[1.3]]), n=1,
                                    name="lin")


def sampled_loop(adapt_input=False, **kw):
    """A 1-state sampled-data loop, 0.5 s (11 samples): ``(ctrl, loop, t, U, X0)``."""
    sp = anc.sampled_plant(linear_plant(), TS)
    hat = anc.HatBasis(-2.0, 2.0, 5)
    ctrl = anc.NeuralSMCController(sp, [anc.Network(hat, 0, rate=2.0)], None, [[1.0]],
                                   [[1.6]], dt=TS, adapt_input=adapt_input, **kw)
    loop = anc.closed_loop(sp, ctrl)
    t = np.arange(0.0, 0.5 + TS / 2, TS)
    rows = [0.5 * np.sin(t), 0.5 * np.cos(t)] + ([np.ones_like(t)] if adapt_input else [])
    return ctrl, loop, t, np.vstack(rows), anc.closed_loop_initial_state(loop, [0.2])


def run_with_t_eval(t_eval):
    _, loop, t, U, X0 = sampled_loop()
    return anc.simulate(loop, t, U, X0, t_eval=t_eval, max_evaluations=50)


def sampled_plant_with(solver):
    return anc.sampled_plant(anc.paper_plant(), 0.1, solver=solver)


def unconnected_switch():
    """The user's own interconnect of a controller with ``adapt``, the switch left out."""
    ctrl, _, t, U, _ = sampled_loop(adapt_input=True)
    refs = ctrl.ref_labels + ctrl.ref_dot_labels
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # python-control's 'Unused input(s)'
        loop = ct.interconnect([ctrl.plant, ctrl], inplist=refs, inputs=refs,
                               outlist=list(ctrl.plant.output_labels),
                               outputs=list(ctrl.plant.output_labels), name="mine")
    X0 = anc.closed_loop_initial_state(loop, [0.2])
    return anc.simulate(loop, t, U[:2], X0, max_evaluations=50)


def uub_of_sampled():
    ctrl = sampled_loop()[0]
    return anc.uub_bound(ctrl, lambda x: -0.7 * x, lambda x: np.array([[1.3]]), [-2.0],
                         [2.0])


VE, TE = ValueError, TypeError

CASES = [
    # -- a sampled plant's solver must be able to integrate one period ------------------
    case("sampled_plant-first_step-over-the-period",
         lambda: sampled_plant_with({"first_step": 0.5}), VE,
         r"^solver\['first_step'\]: expected 0 < first_step <= dt = 0\.1 s \(within one "
         r"period\); received 0\.5", "first_step"),
    case("sampled_plant-min_step-over-the-period",
         lambda: sampled_plant_with({"method": "LSODA", "min_step": 1.0}), VE,
         r"^solver\['min_step'\]: expected 0 < min_step <= dt = 0\.1 s", "min_step"),
    case("sampled_plant-atol-shape", lambda: sampled_plant_with({"atol": [1e-6] * 3}), VE,
         r"^solver\['atol'\]: expected a number or shape \(2,\) \(one per state of the "
         r"plant\); received shape \(3,\)", "atol"),
    case("sampled_plant-rtol-shape", lambda: sampled_plant_with({"rtol": [[1e-6]]}), VE,
         r"^solver\['rtol'\]: expected a number or shape \(2,\)", "rtol"),
    case("sampled_plant-events", lambda: sampled_plant_with({"events": lambda t, y: y[0]}),
         VE, r"^solver: expected options for one sample period .*received \['events'\]",
         "events"),
    case("sampled_plant-vectorized", lambda: sampled_plant_with({"vectorized": True}), VE,
         r"^solver: expected options for one sample period .*received \['vectorized'\]",
         "vectorized"),
    # -- t_eval of a sampled-data loop: samples of the run, from timepts[0] -------------
    case("t_eval-one-sample", lambda: run_with_t_eval([0.0]), VE,
         r"^t_eval: '.*' is a sampled-data loop that starts from X0 at its first time: "
         r"expected the samples from timepts\[0\] = 0 s on, at least two; received 1 time",
         "t_eval"),
    case("t_eval-2d", lambda: run_with_t_eval(np.arange(0.0, 0.51, TS)[None, :]), VE,
         r"^t_eval: expected strictly increasing finite times in a 1-D array; received "
         r"shape \(1, 11\)", "t_eval"),
    case("t_eval-past-timepts", lambda: run_with_t_eval(np.arange(0.0, 1.0 + TS / 2, TS)),
         VE, r"^t_eval: expected times within the time points \[0, 0\.5\] s, where the "
             r"inputs are given; received 0 to 1 s", "t_eval"),
    case("t_eval-starts-late", lambda: run_with_t_eval(np.arange(0.2, 0.5 + TS / 2, TS)),
         VE, r"^t_eval: '.*' is a sampled-data loop that starts from X0 at its first time: "
             r"expected the samples from timepts\[0\] = 0 s on, .*from 0\.2 s", "t_eval"),
    case("t_eval-half-a-period-off", lambda: run_with_t_eval(np.arange(0.025, 0.5, TS)), VE,
         r"^t_eval: '.*' is a sampled-data loop .*from 0\.025 s", "t_eval"),
    case("t_eval-nan", lambda: run_with_t_eval([0.0, np.nan]), VE,
         r"^t_eval: expected strictly increasing finite times in a 1-D array", "t_eval"),
    # -- the switch must be driven ------------------------------------------------------
    case("adapt-input-connected-to-nothing", unconnected_switch, VE,
         r"^sys: expected the input 'adapt' of controller 'nsmc' driven by a loop input or "
         r"a block; received 'mine', where it is connected to nothing", "sys"),
    # -- periods in full, when they differ only in round-off ----------------------------
    case("controller-period-off-by-round-off",
         lambda: anc.paper_controller(anc.sampled_plant(anc.paper_plant(), 0.1), dt=0.3 / 3),
         VE, r"^dt: the controller is sampled at dt = 0\.09999999999999999 s, but plant "
             r"'plant' is sampled at dt = 0\.1 s", "dt"),
    # -- the envelope (30) is the continuous law's --------------------------------------
    case("uub_bound-sampled-controller", uub_of_sampled, VE,
         r"^ctrl: expected a continuous-time controller \(dt = 0\); received 'nsmc' sampled "
         r"at dt = 0\.05 s", "ctrl"),
]


def test_the_table_is_distinct():
    ids = [p.id for p in CASES]
    assert len(set(ids)) == len(ids) == 15


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# ---------------------------------------------------------------------------
# what stays accepted, and what now works
# ---------------------------------------------------------------------------
def test_harmless_period_solvers_are_still_accepted():
    x, u = np.array([0.3, -0.2]), np.array([1.0, -2.0])
    ref = sampled_plant_with({"method": "RK45", "rtol": 1e-8, "atol": 1e-10})
    for solver in ({"method": "RK45", "rtol": 1e-8, "atol": [1e-10, 1e-10],
                    "vectorized": False, "events": None},
                   {"method": "RK45", "rtol": 1e-8, "atol": 1e-10, "first_step": 0.1}):
        sp = sampled_plant_with(solver)
        got = sp.updfcn(0.0, x, u, {})
        assert np.allclose(got, ref.updfcn(0.0, x, u, {}), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("engine", ["compiled", "python-control"])
def test_a_t_eval_that_stops_early_is_the_head_of_the_run(engine):
    ctrl, loop, t, U, X0 = sampled_loop()
    full, _ = anc.simulate(loop, t, U, X0, engine=engine, max_evaluations=50)
    head, _ = anc.simulate(loop, t, U, X0, engine=engine, t_eval=t[:6], max_evaluations=50)
    assert np.array_equal(head.time, t[:6])
    assert np.array_equal(head.states, full.states[:, :6])


def test_a_driven_switch_in_the_users_own_loop_is_accepted():
    ctrl, _, t, U, _ = sampled_loop(adapt_input=True)
    refs = ctrl.external_labels
    loop = ct.interconnect([ctrl.plant, ctrl], inplist=refs, inputs=refs,
                           outlist=list(ctrl.output_labels), outputs=list(ctrl.output_labels),
                           name="mine")
    X0 = anc.closed_loop_initial_state(loop, [0.2])
    U[2] = 0.0                                   # frozen on purpose: the switch says so
    resp, _ = anc.simulate(loop, t, U, X0, max_evaluations=50)
    theta = ctrl.controller_state(resp)[ctrl.law.sl_theta]
    assert np.array_equal(theta, np.repeat(ctrl.law.theta0[:, None], t.size, axis=1))


@pytest.mark.parametrize("Ts", [None, 0.01])
def test_paper_example_with_the_switch_runs_as_the_paper(Ts):
    """adapt = 1 throughout: the same run as the paper's controller without the input."""
    on = anc.paper_example(T=0.2, Ts=Ts, adapt_input=True)
    plain = anc.paper_example(T=0.2, Ts=Ts)
    assert on.inputs.shape == (5, on.timepts.size) and np.all(on.inputs[4] == 1.0)
    assert np.array_equal(on.inputs[:4], plain.inputs)
    budget = 3000 if Ts is None else on.timepts.size
    a, _ = anc.simulate(on.clsys, on.timepts, on.inputs, on.X0, solver=on.solver,
                        max_evaluations=budget)
    b, _ = anc.simulate(plain.clsys, plain.timepts, plain.inputs, plain.X0,
                        solver=plain.solver, max_evaluations=budget)
    assert np.array_equal(a.states, b.states)


def test_with_weights_keeps_the_bounds_it_was_given():
    lower, upper = np.array([[1.0]]), np.array([[1.6]])
    hat = anc.HatBasis(-2.0, 2.0, 5)
    ctrl = anc.NeuralSMCController(anc.sampled_plant(linear_plant(), TS),
                                   [anc.Network(hat, 0, rate=2.0)], None, lower, upper,
                                   dt=TS, modification="e")
    lower[0, 0], upper[0, 0] = -5.0, 9.0          # the caller reuses its arrays
    again = ctrl.with_weights(ctrl.export_weights(ctrl.initial_state()))
    assert np.array_equal(again.law.G_lower, [[1.0]])
    assert np.array_equal(again.law.G_upper, [[1.6]])
    assert again.dt == TS and again.law.modification == "e"
