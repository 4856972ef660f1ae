"""Reliability of the sampled-data loop (issue 12): an adversarial pass.

Rows as in ``test_validation.py``: ``case(id, fn, exc, regex, arg)``; ``fn()`` must
raise ``exc`` with a message matching ``regex`` that names ``arg``, and from inside the
package, never from deep inside numpy, scipy or python-control. Behaviour tests
follow: a period's integration has a budget on both engines, the wall-time budget
reaches a sampled loop's periods, a rebuilt controller keeps its own bounds, the
output times of a sampled loop may still be its first samples, and a loop that
diverges fails on both engines with the same message, naming the signal.

Every simulation has a budget (``max_evaluations``, in periods for a sampled loop,
and ``max_period_evaluations`` for each period), so a regression fails in seconds.
"""

import copy
import re
import pickle
import time

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.sim.sampled_plant import PERIOD_EVALUATIONS

from conftest import bad_input_tests, case

VE, TE = ValueError, TypeError
TS = 0.1


# -- small blocks, built at module level so that they pickle -----------------------------

def _f(x):
    return -x


def _G(x):
    return np.eye(1)


PLANT = anc.control_affine_plant(_f, _G, n=1, name="lin")


def _stiff_f(x):
    return -1e4 * x


STIFF = anc.control_affine_plant(_stiff_f, _G, n=1, name="stiff")


def sampled(solver=None, Ts=TS, plant=PLANT, **kw):
    return anc.sampled_plant(plant, Ts, solver=solver, **kw)


def loop(Ts=TS, plant=None, adapt_input=False, **kw):
    sp = plant if plant is not None else sampled(Ts=Ts)
    ctrl, cl = anc.create_neural_smc_iosystem(sp, G_lower=[[0.5]], G_upper=[[2.0]], dt=Ts,
                                              adapt_input=adapt_input, **kw)
    return ctrl, cl


def samples(N=11, Ts=TS, t0=0.0):
    return t0 + Ts * np.arange(N)


def run(t_eval=None, timepts=None, U=None, Ts=TS, engine="python-control", adapt=False,
        **kw):
    """A short sampled-data run (every bad argument is refused before it starts)."""
    _, cl = loop(Ts=Ts, adapt_input=adapt)
    t = samples(Ts=Ts) if timepts is None else timepts
    if U is None:
        U = np.vstack([0.3 * np.ones_like(t), np.zeros_like(t)]
                      + ([np.ones_like(t)] if adapt else []))
    X0 = anc.closed_loop_initial_state(cl, [0.0])
    return anc.simulate(cl, t, U, X0, engine=engine, t_eval=t_eval, max_evaluations=50, **kw)


def continuous_run(t_eval=None, solver=None):
    ctrl, cl = anc.create_neural_smc_iosystem(PLANT, G_lower=[[0.5]], G_upper=[[2.0]])
    t = np.linspace(0.0, 1.0, 11)
    X0 = anc.closed_loop_initial_state(cl, [0.0])
    return anc.simulate(cl, t, np.zeros((2, t.size)), X0, engine="python-control",
                        t_eval=t_eval, solver=solver, max_evaluations=10_000)


def nan_in_adapt():
    U = np.vstack([0.3 * np.ones(11), np.zeros(11), np.ones(11)])
    U[2, 1] = np.nan
    return run(U=U, adapt=True)


def uub_of_sampled():
    hat = anc.HatBasis(-2.0, 2.0, 5)
    ctrl = anc.NeuralSMCController(sampled(), [anc.Network(hat, 0)], None, [[0.5]], [[2.0]],
                                   dt=TS)
    return anc.uub_bound(ctrl, _f, _G, [-2.0], [2.0])


CASES = [
    # sampled_plant: its period solver, checked against the period and the plant when
    # it is built (before, scipy failed deep inside at the first sample, or a terminal
    # event cut the period short)
    case("period-solver-events", lambda: sampled({"events": lambda t, y: y[0]}), VE,
         r"^solver: expected options for one sample period .*received \['events'\]",
         "solver"),
    case("period-solver-vectorized", lambda: sampled({"vectorized": True}), VE,
         r"^solver: expected options for one sample period .*received \['vectorized'\]",
         "solver"),
    case("period-solver-dense-output", lambda: sampled({"dense_output": True}), VE,
         r"^solver: expected options for one sample period .*\['dense_output'\]", "solver"),
    case("period-solver-first-step-beyond-the-period", lambda: sampled({"first_step": 1.0}),
         VE, r"^solver\['first_step'\]: expected 0 < first_step <= dt = 0\.1 s \(within one "
         r"period\); received 1\.0", "first_step"),
    case("period-solver-atol-shape", lambda: sampled({"atol": [1e-6] * 5}), VE,
         r"^solver\['atol'\]: expected a number or shape \(1,\) \(one per state of the "
         r"plant\); received shape \(5,\)", "atol"),
    case("period-solver-rtol-shape", lambda: sampled({"rtol": [1e-6, 1e-6]}), VE,
         r"^solver\['rtol'\]: expected a number or shape \(1,\)", "rtol"),
    case("period-solver-jac-string", lambda: sampled({"method": "BDF", "jac": "x"}), TE,
         r"^solver\['jac'\]: expected None, a callable jac\(t, y\) or a matrix of numbers; "
         r"received 'x'", "jac"),
    case("simulate-solver-jac-strings", lambda: continuous_run(
        solver={"method": "BDF", "jac": [["a"] * 4] * 4}), TE,
         r"^solver\['jac'\]: expected None, a callable", "jac"),
    case("period-budget-zero", lambda: sampled(max_period_evaluations=0), VE,
         r"^max_period_evaluations: expected an integer >= 1 .*received 0",
         "max_period_evaluations"),
    case("period-budget-float", lambda: sampled(max_period_evaluations=1e5), TE,
         r"^max_period_evaluations: expected an integer >= 1", "max_period_evaluations"),
    case("period-budget-bool", lambda: sampled(max_period_evaluations=True), TE,
         r"^max_period_evaluations: expected an integer .*\(a bool is not a number here\)",
         "max_period_evaluations"),
    # t_eval of a sampled loop: python-control runs the loop at those times from X0 at
    # t_eval[0]; off the samples, or from a later sample, X0 moved silently
    case("t_eval-half-a-sample-off", lambda: run(t_eval=samples()[:-1] + TS / 2), VE,
         r"^t_eval: 'nsmc_loop' is a sampled-data loop that starts from X0 at its first "
         r"time: expected the samples from timepts\[0\] = 0 s on, at least two; received 10 "
         r"time\(s\) from 0\.05 s", "t_eval"),
    case("t_eval-from-a-later-sample", lambda: run(t_eval=samples()[3:]), VE,
         r"^t_eval: 'nsmc_loop' is a sampled-data loop .*received 8 time\(s\) from 0\.3 s",
         "t_eval"),
    case("t_eval-one-sample", lambda: run(t_eval=samples()[:1]), VE,
         r"^t_eval: 'nsmc_loop' is a sampled-data loop .*at least two; received 1 time",
         "t_eval"),
    case("t_eval-one-sample-compiled", lambda: run(t_eval=samples()[:1], engine="compiled"),
         VE, r"^t_eval: 'nsmc_loop' is a sampled-data loop .*at least two", "t_eval"),
    case("t_eval-empty", lambda: run(t_eval=[]), VE,
         r"^t_eval: expected strictly increasing finite times in a 1-D array; received "
         r"shape \(0,\)", "t_eval"),
    case("t_eval-2d", lambda: run(t_eval=samples()[None, :], engine="compiled"), VE,
         r"^t_eval: expected strictly increasing finite times in a 1-D array; received "
         r"shape \(1, 11\)", "t_eval"),
    # beyond the time points, the inputs were extrapolated linearly (sampled loops), or
    # scipy refused deep inside (continuous loops on python-control)
    case("t_eval-beyond-the-time-points-sampled", lambda: run(t_eval=samples(N=21)), VE,
         r"^t_eval: expected times within the time points \[0, 1\] s, where the inputs are "
         r"given; received 0 to 2 s", "t_eval"),
    case("t_eval-beyond-the-time-points-continuous",
         lambda: continuous_run(np.linspace(0.0, 2.0, 5)), VE,
         r"^t_eval: expected times within the time points \[0, 1\] s", "t_eval"),
    # a period below 1e-12 s: any spacing below 1e-12 s passed as "one per sample"
    case("timepts-spaced-100-periods-apart", lambda: run(timepts=np.arange(5) * 1e-13,
                                                       Ts=1e-15), VE,
         r"^timepts: 'nsmc_loop' is sampled at dt = 1e-15 s, so the time points must be one "
         r"per sample", "timepts"),
    # two periods that differ in the last digits read the same with :g
    case("timebase-float32-period", lambda: anc.NeuralSMCController(
        sampled(Ts=np.float32(0.01)), None, None, [[0.5]], [[2.0]], dt=0.01), VE,
         r"^dt: the controller is sampled at dt = 0\.01 s, but plant 'lin' is sampled at "
         r"dt = 0\.009999999776482582 s", "dt"),
    # the adaptation switch is an input, not a reference: the message names it
    case("inputs-nan-in-adapt", nan_in_adapt, VE,
         r"^inputs: expected finite values; received nan in input 'adapt' at t = 0\.1 s",
         "inputs"),
    # the paper's example on a grid of a study's size at most (before, 1e8 samples were
    # allocated for Ts = 1e-8 s, and a denormal period overflowed int())
    case("paper_example-Ts-grid-too-large", lambda: anc.paper_example(T=1.0, Ts=4e-7), VE,
         r"^Ts: expected a grid of at most 1000000 points over T = 1 s; received Ts = 4e-07 "
         r"\(2\.5e\+06 points\)", "Ts"),
    case("paper_example-Ts-denormal", lambda: anc.paper_example(T=1.0, Ts=1e-320), VE,
         r"^Ts: expected a grid of at most 1000000 points .*\(inf points\)", "Ts"),
    case("paper_example-dt-grid-too-large", lambda: anc.paper_example(T=100.0, dt=4e-5), VE,
         r"^dt: expected a grid of at most 1000000 points over T = 100 s", "dt"),
    # the envelope (30) is the continuous law's
    case("uub_bound-of-a-sampled-controller", uub_of_sampled, VE,
         r"^ctrl: expected a continuous-time controller \(dt = 0\); received 'nsmc' sampled "
         r"at dt = 0\.1 s \(the envelope \(30\) is the continuous law's",
         "ctrl"),
]


def test_the_table_is_large_and_its_ids_unique():
    ids = [p.id for p in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 20


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- behaviour -----------------------------------------------------------------------

@pytest.mark.parametrize("engine", ["compiled", "python-control"])
def test_a_period_that_crawls_stops_at_its_budget_on_both_engines(engine):
    """A stiff plant under RK45 over a long period needs some 18 000 evaluations per
    period; no budget of simulate reached inside a period (it counts periods), so a
    period far too long, or a tiny max_step, integrated for hours."""
    sp = sampled(plant=STIFF, Ts=1.0, max_period_evaluations=2000)
    assert sp.max_period_evaluations == 2000
    for clone in (pickle.loads(pickle.dumps(sp)), copy.deepcopy(sp)):
        assert clone.max_period_evaluations == 2000
    _, cl = loop(Ts=1.0, plant=sp)
    t = samples(N=4, Ts=1.0)
    X0 = anc.closed_loop_initial_state(cl, [0.1])
    t0 = time.perf_counter()
    with pytest.raises(anc.SimulationError,
                       match=r"sampled plant 'stiff': the integration over the period "
                             r"\[0, 1\] s failed \(it needed more than 2000 evaluations of "
                             r"the plant's right-hand side \(max_period_evaluations\)"):
        anc.simulate(cl, t, np.zeros((2, t.size)), X0, engine=engine, max_evaluations=10)
    assert time.perf_counter() - t0 < 30.0
    assert sampled().max_period_evaluations == PERIOD_EVALUATIONS


def _slow_f(x):
    time.sleep(0.002)              # a plant that costs: about 25 ms a period
    return -x


def test_the_wall_time_budget_reaches_a_sampled_loops_periods():
    """python-control's run looked at the clock every 256 evaluations: for a sampled
    loop, 256 periods of the plant's integration (here 6 s, past the run's 100) before
    max_wall_s was seen."""
    slow = anc.control_affine_plant(_slow_f, _G, n=1, name="slow")
    _, cl = loop(plant=sampled(plant=slow))
    t = samples(N=100)
    X0 = anc.closed_loop_initial_state(cl, [0.0])
    t0 = time.perf_counter()
    with pytest.raises(anc.SimulationError,
                       match=r"wall-time budget \(max_wall_s\) was spent"):
        anc.simulate(cl, t, np.zeros((2, t.size)), X0, engine="python-control",
                     max_wall_s=0.2, max_evaluations=200)
    assert time.perf_counter() - t0 < 1.5


def test_with_weights_keeps_the_bounds_the_controller_was_built_with():
    """The controller kept the caller's arrays G_lower, G_upper to rebuild itself from: a
    caller who reused them changed what with_weights built."""
    lower, upper = np.array([[0.5]]), np.array([[2.0]])
    hat = anc.HatBasis(-2.0, 2.0, 5)
    ctrl = anc.NeuralSMCController(sampled(), [anc.Network(hat, 0, name="f")], None, lower,
                                   upper, dt=TS, adapt_input=True, modification="e")
    lower[:], upper[:] = 5.0, 7.0                          # the caller's next experiment
    new = ctrl.with_weights(ctrl.export_weights(ctrl.initial_state()))
    assert new.law.G_lower.tolist() == [[0.5]] and new.law.G_upper.tolist() == [[2.0]]
    assert (new.dt, new.law.adapt_input, new.law.modification) == (TS, True, "e")


@pytest.mark.parametrize("engine", ["compiled", "python-control"])
def test_a_sampled_runs_output_times_are_its_first_samples(engine):
    """What t_eval may still be for a sampled loop: the first samples, which give the
    first columns of the full run (X0 at timepts[0], the inputs at the samples)."""
    t = samples(N=11)
    full, _ = run(timepts=t, engine=engine)
    head, _ = run(timepts=t, t_eval=t[:6] + 1e-15, engine=engine)   # round-off is fine
    assert np.array_equal(head.states, full.states[:, :6])


def _unstable_f(x):
    return x


UNSTABLE = anc.control_affine_plant(_unstable_f, _G, n=1, name="unst")


def _failure(cl, t, U, X0, engine):
    with pytest.raises(anc.SimulationError) as info:
        anc.simulate(cl, t, U, X0, engine=engine, domain="ignore", max_evaluations=t.size)
    return str(info.value)


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # the NaN itself
def test_a_diverging_sampled_loop_names_the_signal_on_both_engines():
    """A period too long for the loop: the signals reach inf, and python-control's
    resolution of the loop's static signals never settles on a NaN. The diagnosis
    raised its "algebraic loop detected" (a RuntimeError out of the compiled engine, "the
    solver failed: algebraic loop detected" on python-control); it names the signal."""
    hat = anc.HatBasis(-2.0, 2.0, 5)
    ctrl, cl = anc.create_neural_smc_iosystem(
        sampled(plant=UNSTABLE, Ts=0.5), [anc.Network(hat, 0, rate=1e3)], None, [[0.5]],
        [[2.0]], dt=0.5, k=3.0, c=2.0)
    t = samples(N=40, Ts=0.5)
    U = np.vstack([np.sin(t), np.cos(t)])
    X0 = anc.closed_loop_initial_state(cl, [0.1])
    got = {engine: _failure(cl, t, U, X0, engine) for engine in ("compiled", "python-control")}
    assert got["compiled"] == got["python-control"], got
    assert re.match(r"^block 'nsmc', its output function, at t = [0-9.]+ s: 'u\[0\]' is "
                    r"non-finite", got["compiled"]), got


def test_a_state_that_overflows_in_the_update_fails_at_that_sample_on_both_engines():
    """A finite derivative can still take the state past the largest float in one
    Euler step. python-control sees the next state at once; the compiled engine checked
    only the derivative, and failed one sample later, naming another fault."""
    hat = anc.HatBasis(-2.0, 2.0, 5)
    ctrl, cl = anc.create_neural_smc_iosystem(
        sampled(), None, [[anc.Network(hat, 0, theta0=1.0, name="g")]], [[0.5]], [[2.0]],
        dt=TS, projection=False, modification="none")
    xc = ctrl.initial_state()
    xc[ctrl.law.sl_theta] = -np.finfo(float).max           # one step from overflow
    x = np.array([1e150])
    dxc, _ = ctrl.law.step(xc, x, np.zeros(2), ctrl.params)
    assert np.all(np.isfinite(dxc))
    X0 = np.concatenate([x, xc])
    t = samples(N=3)
    got = {engine: _failure(cl, t, np.zeros((2, t.size)), X0, engine)
           for engine in ("compiled", "python-control")}
    assert got["compiled"] == got["python-control"], got
    assert re.match(r"^block 'nsmc', its update function \(the state at the next sample\), "
                    r"at t = 0 s: 'theta_g\[\d\]' is non-finite", got["compiled"]), got
