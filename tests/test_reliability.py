"""Reliability, second round (issue 10): collisions, the plant contract, state accessors,
numbers that are not numbers, faults at run time, the domain check, initial states and
defaults, long runs.

Rows as in ``test_validation.py``: ``case(id, fn, exc, regex, arg)``; ``fn()`` must
raise ``exc`` with a message matching ``regex`` that names ``arg``, and from inside the
package, never from deep inside numpy, scipy or python-control. Behaviour tests follow.
"""

import math

import control as ct
import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.bases import HatBasis

from conftest import bad_input_tests, case

VE, TE = ValueError, TypeError
BUDGET = 20_000


def plant1(**kw):
    return anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1, **kw)


def ctrl1(plant=None, **kw):
    net = anc.Network(HatBasis(-1.0, 1.0, 5), inputs=0, rate=1.0)
    return anc.NeuralSMCController(plant or plant1(), [net], None, [[0.5]], [[2.0]], **kw)


def loop1(**kw):
    ctrl = ctrl1(**kw)
    return ctrl, anc.closed_loop(ctrl.plant, ctrl)


def sim1(sys=None, X0=None, T=1.0, **kw):
    if sys is None:
        _, sys = loop1()
    t = np.linspace(0.0, T, 11)
    X = anc.closed_loop_initial_state(sys, [0.0]) if X0 is None else X0
    return anc.simulate(sys, t, np.zeros((2, t.size)), X, max_evaluations=BUDGET, **kw)


def _assign(mapping, key, value):
    mapping[key] = value


def _with_psi(value):
    ctrl, cl = loop1()
    X = anc.closed_loop_initial_state(cl, [0.0])
    X[-1] = value
    return cl, X


CASES = [
    # 1. signal and name collisions
    case("plant-input-named-s0", lambda: ctrl1(anc.control_affine_plant(
        lambda x: -x, lambda x: np.eye(1), n=1, inputs=["s[0]"])), VE,
         r"controller 'nsmc' output 's\[0\]' clashes with plant 'plant' input 's\[0\]'",
         "signals"),
    case("ref-named-like-plant-input", lambda: ctrl1(ref="u"), VE,
         r"controller 'nsmc' reference input 'u\[0\]' clashes with plant 'plant' input",
         "signals"),
    case("plant-state-named-u_ce", lambda: ctrl1(plant1(states=["u_ce[0]"])), VE,
         r"controller 'nsmc' output 'u_ce\[0\]' clashes with plant 'plant' state 'u_ce\[0\]'",
         "signals"),
    case("plant-state-named-like-reference", lambda: ctrl1(plant1(states=["xd[0]"])), VE,
         r"reference input 'xd\[0\]' clashes with plant 'plant' state 'xd\[0\]'", "signals"),
    case("plant-and-controller-same-name", lambda: ctrl1(plant1(name="nsmc")), VE,
         r"^name: the controller and the plant are both named 'nsmc'", "name"),
    case("plant-state-named-domain_excess", lambda: ctrl1(plant1(states=["domain_excess"])),
         VE, r"output 'domain_excess' clashes with plant 'plant' state", "signals"),
    case("baseline-same-name-as-plant", lambda: anc.closed_loop(
        plant1(name="lqr"), anc.lqr_baseline(plant1(), name="lqr")), VE,
         r"^name: the controller and the plant are both named 'lqr'", "name"),
    # 2. the plant contract
    case("plant-outputs-not-states", lambda: ctrl1(ct.nlsys(
        lambda t, x, u, p: -x + u, lambda t, x, u, p: 2 * x, states=1, inputs=1, outputs=1,
        name="p")), VE, r"^plant: expected a plant whose outputs are its states.*output "
                        r"function", "plant"),
    case("fused-outputs-not-states", lambda: anc.fused_closed_loop(ct.nlsys(
        lambda t, x, u, p: -x + u, lambda t, x, u, p: 2 * x, states=1, inputs=1, outputs=1,
        name="p"), ctrl1()), VE, r"^plant: expected a plant whose outputs are its states",
         "plant"),
    # 3. state accessors
    case("weights-closed-loop-state", lambda: ctrl1().weights(
        "f0", np.zeros(ctrl1().nstates + 1)), VE,
         r"^xc: expected the controller's state, shape \(8,\).*received shape \(9,\).*"
         r"controller_state", "xc"),
    case("psi-too-short", lambda: ctrl1().psi(np.zeros(3)), VE,
         r"^xc: expected the controller's state, shape \(8,\)", "xc"),
    case("psi-3d", lambda: ctrl1().psi(np.zeros((8, 2, 2))), VE,
         r"^xc: expected the controller's state.*received shape \(8, 2, 2\)", "xc"),
    case("weights-string", lambda: ctrl1().weights("f0", "abc"), TE,
         r"^xc: expected the controller's state \(numbers\); received 'abc'", "xc"),
    case("estimates-wrong-x", lambda: ctrl1().estimates([0.0, 1.0]), VE,
         r"^x: expected shape \(1,\)", "x"),
    case("controller_state-no-sys", lambda: ctrl1().controller_state(np.zeros(9)), TE,
         r"^sys: expected the system whose state X is", "sys"),
    case("controller_state-wrong-length", lambda: (lambda c, cl: c.controller_state(
        np.zeros(3), cl))(*loop1()), VE, r"^X: expected shape \(9,\) or \(9, T\)", "X"),
    case("controller_state-other-loop", lambda: ctrl1(name="other").controller_state(
        np.zeros(9), loop1()[1]), VE, r"^X: no states of controller 'other'", "X"),
    # 4. numbers that are not numbers
    case("eps-bool", lambda: ctrl1(eps=True), TE,
         r"^params\['nsmc_eps'\]: expected a number.*received True \(a bool", "eps"),
    case("eps-complex", lambda: ctrl1(eps=0.1 + 1j), TE,
         r"^params\['nsmc_eps'\]: expected a number.*complex numbers are not accepted",
         "eps"),
    case("u_max-string", lambda: ctrl1(u_max="10"), TE,
         r"^u_max: expected None, a number or an array of 1 numbers; received '10' \(a string",
         "u_max"),
    case("c-bool-array", lambda: ctrl1(c=np.array([True])), TE,
         r"^params\['nsmc_c'\]: expected a number or an array of numbers.*a bool", "c"),
    case("pairing-floats", lambda: anc.comparison_matrix(np.eye(2), 2 * np.eye(2), [0.0, 1.0]),
         TE,
         r"^pairing\[0\]: expected an input index \(an int\); received 0\.0", "pairing"),
    case("pairing-bools", lambda: anc.comparison_matrix(np.eye(2), 2 * np.eye(2), [False, True]),
         TE, r"^pairing\[0\]: expected an input index \(an int\); received False", "pairing"),
    case("complex-f", lambda: anc.control_affine_plant(lambda x: -x + 1j, lambda x: np.eye(1),
                                                       n=1), TE,
         r"^f: expected real numbers; received complex numbers at x = ", "f"),
    case("complex-error-in-metrics", lambda: anc.iae([0.0, 1.0], [1j, 2j]), TE,
         r"^e: expected a real array.*complex numbers are not accepted", "e"),
    case("rate-complex", lambda: anc.Network(HatBasis(-1.0, 1.0, 5), rate=1j), TE,
         r"^rate: expected a finite number >= 0; received 1j", "rate"),
    case("max_evaluations-float", lambda: anc.simulate(
        loop1()[1], [0.0, 1.0], np.zeros((2, 2)), np.zeros(9), max_evaluations=10.0), TE,
         r"^max_evaluations: expected None or an integer >= 1; received 10\.0", "max_evaluations"),
    # 8. initial states and defaults
    case("X0-negative-psi", lambda: sim1(*_with_psi(-0.5)), VE,
         r"^X0: psi of controller 'nsmc' must be >= 0.*received -0\.5 for 'psi\[0,1\]'", "X0"),
    case("check_in_domain-nan", lambda: anc.check_in_domain(ctrl1(), [np.nan]), VE,
         r"^x0: expected finite values", "x0"),
    case("solver-string", lambda: sim1(solver="RK45"), TE,
         r"^solver: expected a dict of solve_ivp options.*received 'RK45'", "solver"),
    case("solver-method-None", lambda: sim1(solver={"method": None}), TE,
         r"^solver\['method'\]: expected one of .* or a scipy OdeSolver class; received None",
         "solver"),
    case("solver-rtol-0", lambda: sim1(solver={"method": "RK45", "rtol": 0.0}), VE,
         r"^solver\['rtol'\]: expected values > 0; received 0\.0", "rtol"),
    case("solver-rtol-negative", lambda: sim1(solver={"rtol": -1e-3}), VE,
         r"^solver\['rtol'\]: expected values > 0", "rtol"),
    case("solver-atol-string", lambda: sim1(solver={"atol": "1e-6"}), TE,
         r"^solver\['atol'\]: expected a number >= 0; received '1e-6'", "atol"),
    case("solver-unknown-option", lambda: sim1(solver={"rtoll": 1e-3}), VE,
         r"^solver: unknown option\(s\) \['rtoll'\]", "solver"),
    case("solver-max_step-0", lambda: sim1(solver={"max_step": 0}), VE,
         r"^solver\['max_step'\]: expected a finite number > 0; received 0", "max_step"),
    case("DEFAULT_SOLVER-read-only", lambda: _assign(anc.DEFAULT_SOLVER, "rtol", 1.0), TE,
         r"'mappingproxy' object does not support item assignment", "mappingproxy"),
    # 12. long runs
    case("max_wall_s-negative", lambda: sim1(max_wall_s=-1.0), VE,
         r"^max_wall_s: expected None or a number of seconds > 0; received -1\.0", "max_wall_s"),
    case("max_wall_s-string", lambda: sim1(max_wall_s="5"), TE,
         r"^max_wall_s: expected None or a number of seconds > 0; received '5'", "max_wall_s"),
    case("progress-string", lambda: sim1(progress="yes"), TE,
         r"^progress: expected None, True or False; received 'yes'", "progress"),
]


def test_the_table_is_large_and_distinct():
    ids = [p.id for p in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 35


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- behaviour -----------------------------------------------------------------------

def test_the_accessors_take_a_closed_loop_state_through_controller_state():
    ctrl, cl = loop1()
    X = anc.closed_loop_initial_state(cl, [0.0])
    X[1:] = np.arange(1.0, cl.nstates)              # distinct values: a shift would show
    xc = ctrl.controller_state(X, cl)
    np.testing.assert_array_equal(xc, X[1:])
    np.testing.assert_array_equal(ctrl.weights("f0", xc), X[1:][ctrl.law.sl_theta])
    resp, _ = sim1(cl)
    np.testing.assert_array_equal(ctrl.psi(resp), ctrl.psi(resp.states[1:]))


def test_domain_is_checked_without_the_diagnostics_outputs():
    for diagnostics in (True, False):
        ctrl, cl = loop1(diagnostics=diagnostics)
        t = np.linspace(0.0, 2.0, 21)
        U = np.vstack([np.full(t.size, 3.0), np.zeros(t.size)])    # far outside [-1, 1]
        X0 = anc.closed_loop_initial_state(cl, [0.0])
        with pytest.warns(anc.DomainWarning, match="left the networks' domain"):
            anc.simulate(cl, t, U, X0, max_evaluations=BUDGET)
        with pytest.raises(anc.SimulationError, match="left the networks' domain"):
            anc.simulate(cl, t, U, X0, domain="raise", max_evaluations=BUDGET)


def _raising_f(x):
    if x[0] > 0.2:
        raise ZeroDivisionError("boom")
    return -x


def _nan_f(x):
    return -x if x[0] < 0.2 else x * np.nan


@pytest.mark.parametrize("f, pattern", [(_raising_f, r"raised ZeroDivisionError: boom"),
                                         (_nan_f, r"'x\[0\]' is non-finite")])
@pytest.mark.parametrize("engine", ["python-control", "compiled"])
def test_a_fault_mid_run_names_time_block_and_signal(f, pattern, engine):
    plant = anc.control_affine_plant(f, lambda x: np.eye(1), n=1)
    ctrl = ctrl1(plant)
    cl = anc.closed_loop(plant, ctrl)
    t = np.linspace(0.0, 2.0, 21)
    U = np.vstack([np.full(t.size, 0.5), np.zeros(t.size)])
    X0 = anc.closed_loop_initial_state(cl, [0.0])
    if engine == "compiled" and f is _raising_f:
        # compiled code cannot raise a Python exception: the engine refuses such a plant
        # (its f raised at the check point), and 'auto' runs it on python-control
        with pytest.raises(ValueError, match=r"f\(x\) \+ G\(x\) u raised ZeroDivisionError"):
            anc.simulate(cl, t, U, X0, engine="compiled", max_evaluations=BUDGET)
        engine = "auto"
    with pytest.raises(anc.SimulationError, match=r"block 'plant'.*at t = \d.*" + pattern) \
            as info:
        anc.simulate(cl, t, U, X0, engine=engine, max_evaluations=BUDGET)
    if f is _raising_f:
        assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_a_wall_time_budget_stops_a_long_run_on_both_engines():
    ex = anc.paper_example(T=1.0)
    t = np.linspace(0.0, 1e5, 1001)
    U = np.repeat(ex.inputs[:, :1], t.size, axis=1)
    for engine in ("compiled", "python-control"):
        with pytest.raises(anc.SimulationError, match=r"wall-time budget \(max_wall_s\)"):
            anc.simulate(ex.clsys, t, U, ex.X0, engine=engine, max_wall_s=0.5,
                         max_evaluations=5_000_000)


def test_progress_on_does_not_change_the_result(capsys):
    ex = anc.paper_example(T=2.0)
    a, _ = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, progress=True)
    b, _ = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, progress=False)
    np.testing.assert_array_equal(a.states, b.states)


def test_default_solver_cannot_be_changed_by_a_caller():
    before = dict(anc.DEFAULT_SOLVER)
    with pytest.raises(TypeError):
        anc.DEFAULT_SOLVER["rtol"] = 1.0
    assert dict(anc.DEFAULT_SOLVER) == before
    solver = {"method": "RK23", "rtol": 1e-3, "atol": 1e-6}
    sim1(solver=solver)
    assert solver == {"method": "RK23", "rtol": 1e-3, "atol": 1e-6}   # not mutated


def test_valid_numbers_of_every_kind_are_still_accepted():
    for eps in (0.1, np.float32(0.1), np.array(0.1), 1):
        ctrl1(eps=eps)
    ctrl1(u_max=np.int64(10))
    assert anc.comparison_matrix(np.eye(2), 2 * np.eye(2), [np.int64(0), 1]).shape == (2, 2)
    assert math.isfinite(anc.iae([0.0, 1.0], [1.0, 2.0]))
