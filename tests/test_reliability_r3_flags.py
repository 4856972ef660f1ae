"""Reliability, third round (issue 25): switches, params keys and seeds.

Class 1, a switch takes any truthy object: every boolean argument of the package
(``diagnostics``, ``projection``, ``adapt_input``, ``freeze``, ``clip``, ``bias``,
``partition_of_unity``, ``numeric``, ``vectorized``, ``progress``, ``quick``, ``quiet``,
``fast``, ``keep_error``, ``uses_model``, ...) goes through one rule,
:func:`adaptive_nn_control._checks.flag`: True, False or a numpy bool, never ``'no'``
(truthy: it would turn the switch on), ``1`` or ``np.array([True])``.

Class 5, a params dict with a key that is not a string: a TypeError naming ``params``
and the key (:func:`adaptive_nn_control._checks.string_keys`, in the controller's params
parser and in ``simulate``'s check of its arguments), not an AttributeError from inside.

Class 6 (part): a seed that is not an integer (``paper_scenario``) gets the package's
message (:func:`adaptive_nn_control._checks.integer`), not numpy's.

Rows as in ``test_reliability.py``: ``case(id, fn, exc, regex, arg)``. Behaviour tests
follow: True, False and numpy bools are still accepted everywhere, with the same result.
"""

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control._checks import flag, string_keys
from adaptive_nn_control.bases import HatBasis
from adaptive_nn_control.bases.claims import check_basis
from adaptive_nn_control.commands.bench import run_benchmark
from adaptive_nn_control.commands.bench_scaling import solver_candidates
from adaptive_nn_control.commands.compare import compare_main
from adaptive_nn_control.commands.labs import check_lab_args
from adaptive_nn_control.commands.reproduce import reproduce
from adaptive_nn_control.evaluation.effort_matched import effort_run
from adaptive_nn_control.evaluation.specs import ControllerSpec
from adaptive_nn_control.law.build import NeuralSMCLaw
from adaptive_nn_control.studies.setups import (paper_study, rigid_body_study,
                                                short_period_study, two_link_arm_study)
from adaptive_nn_control.studies.sliding_share import Case, run_study

from conftest import bad_input_tests, case

VE, TE = ValueError, TypeError
BUDGET = 20_000


def plant1(**kw):
    return anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1, **kw)


#: One plant for every controller here: its compiled right-hand side is made once.
PLANT = plant1()


def net1():
    return anc.Network(HatBasis(-1.0, 1.0, 5), inputs=0, rate=1.0)


def ctrl1(plant=None, **kw):
    return anc.NeuralSMCController(plant or PLANT, [net1()], None, [[0.5]], [[2.0]], **kw)


def law1(**kw):
    return NeuralSMCLaw(1, ["x[0]"], [net1()], None, [[0.5]], [[2.0]], **kw)


def sim1(ctrl=None, sys=None, **kw):
    ctrl = ctrl or ctrl1()
    sys = sys or anc.closed_loop(ctrl.plant, ctrl)
    t = np.linspace(0.0, 1.0, 11)
    X = anc.closed_loop_initial_state(sys, [0.3])
    return anc.simulate(sys, t, np.zeros((2, t.size)), X, max_evaluations=BUDGET, **kw)


def sim_fused(**kw):
    ctrl = ctrl1()
    sys = anc.fused_closed_loop(ctrl.plant, ctrl)
    t = np.linspace(0.0, 1.0, 11)
    X = np.concatenate([[0.3], ctrl.initial_state()])
    return anc.simulate(sys, t, np.zeros((2, t.size)), X, max_evaluations=BUDGET, **kw)


def sim_lqr(**kw):
    sys = anc.closed_loop(PLANT, anc.lqr_baseline(PLANT))
    t = np.linspace(0.0, 1.0, 11)
    return anc.simulate(sys, t, np.zeros((sys.ninputs, t.size)), np.zeros(sys.nstates),
                        max_evaluations=BUDGET, **kw)


def sim_after_params_update():
    ctrl = ctrl1()
    ctrl.params[1] = 2.0
    return sim1(ctrl)


def sim_after_params_update_on(engine):
    """A non-string key put in ``ctrl.params`` after construction: the same TypeError up
    front on every engine (``simulate``'s check reads the blocks' own params)."""
    def run():
        ctrl = ctrl1()
        ctrl.params[1] = 2.0
        return sim1(ctrl, engine=engine)
    return run


def _equilibrium_input(*args, **kw):
    from adaptive_nn_control.baselines._model import equilibrium_input
    return equilibrium_input(*args, **kw)


def hat_claiming(pou):
    basis = HatBasis(-1.0, 1.0, 3)
    basis.partition_of_unity = pou
    return check_basis(basis)


def cube(s):
    return np.array([s ** 3])


def _square(x):
    return {"x2": x * x}


T11 = np.linspace(0.0, 1.0, 11)
FLAG = r"expected True or False; received "

CASES = [
    # 1. a switch takes True or False only: the controller and its law
    case("controller-diagnostics-string", lambda: ctrl1(diagnostics="no"), TE,
         r"^diagnostics: expected True or False; received 'no'", "diagnostics"),
    case("controller-diagnostics-int", lambda: ctrl1(diagnostics=0), TE,
         r"^diagnostics: " + FLAG + "0", "diagnostics"),
    case("controller-projection-int", lambda: ctrl1(projection=1), TE,
         r"^projection: " + FLAG + "1", "projection"),
    case("controller-adapt_input-array", lambda: ctrl1(adapt_input=np.array([True])), TE,
         r"^adapt_input: " + FLAG + r"array\(\[ True\]\)", "adapt_input"),
    case("law-freeze-string", lambda: law1(freeze="no"), TE, r"^freeze: " + FLAG + "'no'",
         "freeze"),
    case("law-projection-string", lambda: law1(projection="no"), TE,
         r"^projection: " + FLAG + "'no'", "projection"),
    case("law-diagnostics-int", lambda: law1(diagnostics=1), TE, r"^diagnostics: " + FLAG,
         "diagnostics"),
    case("law-adapt_input-string", lambda: law1(adapt_input="no"), TE,
         r"^adapt_input: " + FLAG, "adapt_input"),
    case("estimates-clip-string", lambda: ctrl1().estimates([0.1], clip="no"), TE,
         r"^clip: " + FLAG + "'no'", "clip"),
    # ... the bases
    case("mra-bias-int", lambda: anc.MultiResolutionRBF(levels=2, bias=1), TE,
         r"^bias: " + FLAG + "1", "bias"),
    case("function-basis-pou-string", lambda: anc.FunctionBasis(
        lambda Z: np.hstack([Z ** 0, Z]), -1.0, 1.0, partition_of_unity="no"), TE,
         r"^partition_of_unity: " + FLAG + "'no'", "partition_of_unity"),
    case("basis-claims-pou-int", lambda: hat_claiming(1), TE,
         r"^HatBasis: partition_of_unity: " + FLAG + "1", "partition_of_unity"),
    # ... references and simulation
    case("sample_reference-numeric-string", lambda: anc.sample_reference(
        cube, T11, numeric="no"), TE, r"^numeric: " + FLAG + "'no'", "numeric"),
    case("sample_reference-vectorized-int", lambda: anc.sample_reference(
        cube, T11, numeric=True, vectorized=1), TE,
         r"^vectorized: expected None, True or False; received 1", "vectorized"),
    case("sample_reference-vectorized-array", lambda: anc.sample_reference(
        cube, T11, numeric=True, vectorized=np.array([True])), TE,
         r"^vectorized: expected None, True or False; received array", "vectorized"),
    case("simulate-progress-int", lambda: sim1(progress=1), TE,
         r"^progress: expected None, True or False; received 1", "progress"),
    case("simulate-progress-array", lambda: sim1(progress=np.array([False])), TE,
         r"^progress: expected None, True or False; received array", "progress"),
    case("run_sweep-progress-int", lambda: anc.run_sweep(
        _square, [{"x": 1}], executor="serial", progress=1), TE,
         r"^progress: expected None, True, False or a callable", "progress"),
    # ... evaluation, studies and commands callable from Python
    case("effort_run-keep_error-string", lambda: effort_run(None, None, None, 1.0,
                                                            keep_error="no"), TE,
         r"^keep_error: " + FLAG + "'no'", "keep_error"),
    case("controller-spec-uses_model-int", lambda: ControllerSpec(
        "x", lambda sc: None, uses_model=1), TE, r"^uses_model: " + FLAG + "1", "uses_model"),
    case("sliding-share-case-frozen-int", lambda: Case("k", "w", frozen=1), TE,
         r"^frozen: " + FLAG + "1", "frozen"),
    case("sliding-share-case-psi0_learned-string", lambda: Case("k", "w", psi0_learned="no"),
         TE, r"^psi0_learned: " + FLAG + "'no'", "psi0_learned"),
    case("sliding-share-run_study-fast-int", lambda: run_study(fast=1), TE,
         r"^fast: " + FLAG + "1", "fast"),
    case("lab-fast-array", lambda: check_lab_args(np.array([True]), "out"), TE,
         r"^fast: " + FLAG + "array", "fast"),
    case("paper_study-quick-string", lambda: paper_study(quick="no"), TE,
         r"^quick: " + FLAG + "'no'", "quick"),
    case("short_period_study-quick-int", lambda: short_period_study(quick=1), TE,
         r"^quick: " + FLAG + "1", "quick"),
    case("rigid_body_study-quick-int", lambda: rigid_body_study(quick=1), TE,
         r"^quick: " + FLAG + "1", "quick"),
    case("two_link_arm_study-quick-array", lambda: two_link_arm_study(
        quick=np.array([True])), TE, r"^quick: " + FLAG + "array", "quick"),
    case("run_benchmark-quick-string", lambda: run_benchmark(quick="no"), TE,
         r"^quick: " + FLAG + "'no'", "quick"),
    case("run_benchmark-solvers-int", lambda: run_benchmark(solvers=0), TE,
         r"^solvers: " + FLAG + "0", "solvers"),
    case("run_benchmark-sweep-string", lambda: run_benchmark(sweep="no"), TE,
         r"^sweep: " + FLAG + "'no'", "sweep"),
    case("run_benchmark-startup-int", lambda: run_benchmark(startup=1), TE,
         r"^startup: " + FLAG + "1", "startup"),
    case("solver_candidates-quick-string", lambda: solver_candidates(quick="no"), TE,
         r"^quick: " + FLAG + "'no'", "quick"),
    case("compare_main-quick-int", lambda: compare_main(quick=1), TE,
         r"^quick: " + FLAG + "1", "quick"),
    case("compare_main-quiet-string", lambda: compare_main(quiet="no"), TE,
         r"^quiet: " + FLAG + "'no'", "quiet"),
    case("reproduce-quiet-string", lambda: reproduce(quiet="no"), TE,
         r"^quiet: " + FLAG + "'no'", "quiet"),
    # 5. a params dict's keys are parameter names
    case("simulate-params-int-key", lambda: sim1(params={1: 2.0}), TE,
         r"^params: expected string keys \(parameter names\); received the key 1 \(int\)",
         "params"),
    case("simulate-params-mixed-keys", lambda: sim1(params={"nsmc_eps": 1.0, (1, 2): 2.0}),
         TE, r"^params: expected string keys .*; received the key \(1, 2\) \(tuple\)",
         "params"),
    case("simulate-fused-params-int-key", lambda: sim_fused(params={1: 2.0}), TE,
         r"^params: expected string keys", "params"),
    case("simulate-lqr-params-int-key", lambda: sim_lqr(params={1: 2.0, "x": 1.0}), TE,
         r"^params: expected string keys .*; received the key 1 \(int\)", "params"),
    case("ctrl-params-updated-with-int-key", sim_after_params_update, TE,
         r"^params: expected string keys .*; received the key 1 \(int\)", "params"),
    case("ctrl-params-updated-with-int-key-python-control",
         sim_after_params_update_on("python-control"), TE,
         r"^params: expected string keys \(parameter names\) in the params of block 'nsmc'; "
         r"received the key 1 \(int\)", "params"),
    case("ctrl-params-updated-with-int-key-auto", sim_after_params_update_on("auto"), TE,
         r"^params: expected string keys \(parameter names\) in the params of block 'nsmc'; "
         r"received the key 1 \(int\)", "params"),
    case("control_affine_plant-params-int-key", lambda: plant1(params={1: 2.0}), TE,
         r"^params: expected string keys \(parameter names\); received the key 1 \(int\)",
         "params"),
    case("mechanical_plant-params-int-key", lambda: anc.mechanical_plant(
        lambda x: -x[:1], lambda x: np.eye(1), 1, params={"a": 1.0, 1: 2}), TE,
         r"^params: expected string keys .*; received the key 1 \(int\)", "params"),
    case("equilibrium_input-params-int-key", lambda: _equilibrium_input(
        PLANT, [0.0], params={1: 2}), TE,
         r"^params: expected string keys .*; received the key 1 \(int\)", "params"),
    case("closed_loop_initial_state-params-int-key", lambda: anc.closed_loop_initial_state(
        anc.closed_loop(PLANT, anc.lqr_baseline(PLANT)), [0.0], {1: 2.0}), TE,
         r"^params: expected string keys .*; received the key 1 \(int\)", "params"),
    case("initial_state-params-int-key", lambda: ctrl1().initial_state({1: 2.0}), TE,
         r"^params: expected string keys", "params"),
    case("parse_params-int-key", lambda: ctrl1().law.parse_params({None: 2.0}), TE,
         r"^params: expected string keys .*; received the key None \(NoneType\)", "params"),
    case("run_sweep-param-set-int-key", lambda: anc.run_sweep(
        _square, [{"x": 1}, {1: 2.0}], executor="serial"), TE,
         r"^param_sets\[1\]: expected string keys \(they become keyword arguments\); "
         r"received the key 1 \(int\)", "param_sets"),
    # 6. a seed is an integer
    case("paper_scenario-seed-float", lambda: anc.paper_scenario(T=0.1, seed=1.5), TE,
         r"^seed: expected an integer >= 0 .*; received 1.5", "seed"),
    case("paper_scenario-seed-string", lambda: anc.paper_scenario(T=0.1, seed="3"), TE,
         r"^seed: expected an integer .*; received '3' \(a string is not converted\)", "seed"),
    case("paper_scenario-seed-bool", lambda: anc.paper_scenario(T=0.1, seed=True), TE,
         r"^seed: expected an integer .*; received True", "seed"),
    case("paper_scenario-seed-none", lambda: anc.paper_scenario(T=0.1, seed=None), TE,
         r"^seed: expected an integer .*; received None", "seed"),
    case("paper_scenario-seed-negative", lambda: anc.paper_scenario(T=0.1, seed=-1), VE,
         r"^seed: expected an integer >= 0 .*; received -1", "seed"),
]

test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- the rules themselves -------------------------------------------------------------------

@pytest.mark.parametrize("value, expected", [
    (True, True), (False, False), (np.bool_(True), True), (np.bool_(False), False),
    (np.array(True), True), (np.array(False), False)])
def test_flag_takes_bools_and_returns_a_python_bool(value, expected):
    out = flag(value, "x")
    assert out is expected


@pytest.mark.parametrize("value", ["no", "", 1, 0, 1.0, None, np.array([True]), [True],
                                   np.int64(1), object()])
def test_flag_refuses_everything_else(value):
    with pytest.raises(TypeError, match=r"^x: expected True or False; received "):
        flag(value, "x")


def test_flag_takes_none_only_where_asked():
    assert flag(None, "x", none=True) is None
    assert flag(np.bool_(True), "x", none=True) is True
    with pytest.raises(TypeError, match=r"^x: expected None, True or False; received 'no'"):
        flag("no", "x", none=True)


def test_string_keys_returns_the_dict_itself():
    d = {"a": 1, "b": 2}
    assert string_keys(d) is d
    assert string_keys({}) == {}


# -- True, False and numpy bools still accepted, with the same result -----------------------

@pytest.mark.parametrize("value", [False, np.bool_(False)])
def test_diagnostics_off_builds_the_same_controller(value):
    ctrl = ctrl1(diagnostics=value)
    assert ctrl.diagnostics is False
    assert ctrl.output_labels == ["u[0]"]
    assert ctrl._construction["diagnostics"] is False
    resp, _ = sim1(ctrl)
    ref, _ = sim1(ctrl1(diagnostics=False))
    np.testing.assert_array_equal(resp.outputs, ref.outputs)


def test_diagnostics_on_by_a_numpy_bool_gives_the_diagnostic_outputs():
    assert ctrl1(diagnostics=np.bool_(True)).output_labels == ctrl1().output_labels
    assert "s[0]" in ctrl1(diagnostics=True).output_labels


@pytest.mark.parametrize("value", [True, False])
def test_projection_and_adapt_input_take_numpy_bools(value):
    a, b = ctrl1(projection=value), ctrl1(projection=np.bool_(value))
    assert (a.law.proj_lo is None) == (b.law.proj_lo is None)
    assert b._construction["projection"] is value
    c = ctrl1(adapt_input=np.bool_(value))
    assert c.law.adapt_input is value
    assert c.input_labels == ctrl1(adapt_input=value).input_labels


def test_law_freeze_takes_a_numpy_bool():
    assert law1(freeze=np.bool_(False)).spec.freeze is False
    assert law1(freeze=True).spec.freeze is True


@pytest.mark.parametrize("clip", [True, False])
def test_estimates_clip_takes_a_numpy_bool(clip):
    ctrl = ctrl1()
    a, b = ctrl.estimates([0.4], clip=clip), ctrl.estimates([0.4], clip=np.bool_(clip))
    for u, v in zip(a, b):
        np.testing.assert_array_equal(u, v)


def test_bases_take_numpy_bools():
    a, b = anc.MultiResolutionRBF(levels=2, bias=False), \
        anc.MultiResolutionRBF(levels=2, bias=np.bool_(False))
    assert a.n_features == b.n_features == 3 and b.bias is False

    def lin(Z):
        return np.hstack([Z ** 0, Z])

    fb = anc.FunctionBasis(lin, -1.0, 1.0, partition_of_unity=np.bool_(False))
    assert fb.partition_of_unity is False


def test_sample_reference_takes_numpy_bools():
    a = anc.sample_reference(cube, T11, numeric=True, vectorized=False)
    b = anc.sample_reference(cube, T11, numeric=np.bool_(True), vectorized=np.bool_(False))
    np.testing.assert_array_equal(a, b)
    c = anc.sample_reference(cube, T11, numeric=True, vectorized=None)
    np.testing.assert_array_equal(a, c)


def test_simulate_and_run_sweep_take_a_numpy_bool_progress():
    a, _ = sim1(progress=False)
    b, _ = sim1(progress=np.bool_(False))
    np.testing.assert_array_equal(a.states, b.states)
    table = anc.run_sweep(_square, [{"x": 3}], executor="serial", progress=np.bool_(False))
    assert table.rows == [{"x": 3, "x2": 9}]


def test_studies_specs_and_labs_take_numpy_bools():
    assert paper_study(quick=np.bool_(True)).controllers[0].sweep_levels == \
        paper_study(quick=True).controllers[0].sweep_levels
    assert two_link_arm_study(quick=np.bool_(False)).T == two_link_arm_study(quick=False).T
    assert ControllerSpec("x", lambda sc: None, uses_model=np.bool_(False)).uses_model is False
    assert Case("k", "w", frozen=np.bool_(True)).frozen
    fast, out = check_lab_args(np.bool_(True), "out")
    assert fast is True and out == "out"
    assert solver_candidates(quick=np.bool_(True)) == solver_candidates(quick=True)


def test_params_with_string_keys_still_reach_the_controller():
    ctrl = ctrl1()
    a, _ = sim1(ctrl, params={"nsmc_eps": 0.5})
    b, _ = sim1(ctrl)
    assert not np.array_equal(a.outputs, b.outputs)
    np.testing.assert_array_equal(ctrl.initial_state({"nsmc_psi0": 0.0}),
                                  ctrl.initial_state())


def test_paper_scenario_takes_a_numpy_integer_seed():
    a = anc.paper_scenario(T=0.2, seed=3, plant_spread=0.1, max_evaluations=BUDGET)
    b = anc.paper_scenario(T=0.2, seed=np.int64(3), plant_spread=0.1,
                           max_evaluations=BUDGET)
    assert a == b


def test_a_sampled_plants_name_follows_the_one_rule_for_names():
    """``sampled_plant(name=...)`` refused an empty name with ValueError, every other builder
    with TypeError; one rule now (``_checks.name_string``)."""
    plant = anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1)
    for bad in ("", 3, None.__class__):
        with pytest.raises(TypeError, match=r"^name: expected a non-empty string; received"):
            anc.sampled_plant(plant, 0.1, name=bad)
    assert anc.sampled_plant(plant, 0.1, name="held").name == "held"
    assert anc.sampled_plant(plant, 0.1).name == plant.name
