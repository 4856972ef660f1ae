"""Objects that travel (issue 10, class 10): every block and closed loop pickles.

A block or a closed loop goes to a process pool or a Dask worker by pickle,
so each public one must pickle and, in a fresh process, run bit-identically
to the original. Threads share one closed loop: four threads give four
identical results and leave it unchanged. A user's lambda cannot go through
the standard pickle: it goes by value with cloudpickle when installed, and
otherwise gets a clear error naming the block and the attribute (the table
at the end, in the style of ``tests/test_validation.py``).
"""

import copy
import os
import pickle
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import control as ct
import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.bases import (FunctionBasis, GaussianRBF, HatBasis, MultiResolutionRBF,
                                       NormalizedGaussianRBF)
from adaptive_nn_control.plants._portable import PicklingError
from adaptive_nn_control.plants import variants as plant_variants

from conftest import (check_raised_by_the_package, check_specific_message, raised,
                      rigid_body_controller, short_period_networks)

THIS_FILE = os.path.abspath(__file__)

#: Every run here: a short horizon and a budget, so a regression fails in seconds.
BUDGET = 20000
T = np.linspace(0.0, 1.0, 21)


# -- module-level model functions (the standard pickle finds them by name) ---------------

def f_one(x):
    return np.array([-x[0] + 0.5 * np.sin(2.0 * x[0])])


def G_one(x):
    return np.array([[1.0 + 0.3 * np.cos(x[0])]])


def dynamics_one(x, u):
    return np.array([-x[0] + 0.5 * np.sin(2.0 * x[0]) + (1.0 + 0.3 * np.cos(x[0])) * u[0]])


def f_one_params(x, params):
    return np.array([-params["a"] * x[0]])


def features(Z):
    return np.hstack([np.ones_like(Z), Z, Z ** 2])


# -- the blocks and closed loops ----------------------------------------------------------

def _one_state_controller(plant, basis=None, **kw):
    net = anc.Network(basis or HatBasis(-2.0, 2.0, 7), inputs=0, rate=2.0)
    gnet = anc.Network(HatBasis(-2.0, 2.0, 3), inputs=0, theta0=1.0, rate=1e-3)
    return anc.create_neural_smc_iosystem(plant, [net], [[gnet]], [[0.6]], [[1.4]], eps=0.2,
                                          **kw)


def _reference(n, t=T):
    w = 0.5 + 0.2 * np.arange(n)
    return np.vstack([0.3 * np.sin(w[:, None] * t), 0.3 * w[:, None] * np.cos(w[:, None] * t)])


def _run(label, sys_, X0, engine, solver=None):
    """One job: (label, system, inputs, X0, engine, solver)."""
    n = sys_.ninputs // 2
    return (label, sys_, _reference(n), np.asarray(X0, dtype=float), engine, solver)


def _block_X0(clsys, x0):
    """Plant state, then every other block's initial state (priors, or zeros)."""
    parts = []
    for b in clsys.syslist:
        if isinstance(b, anc.NeuralSMCController):
            parts.append(b.initial_state())
        elif isinstance(b, anc.ControlAffinePlant):
            parts.append(np.asarray(x0, dtype=float))
        else:
            parts.append(np.zeros(b.nstates))
    return np.concatenate(parts)


def closed_loop_jobs():
    """Every kind of public closed loop, each with the engines that run it."""
    jobs = []
    both = ("compiled", "python-control")

    ex = anc.paper_example(T=1.0)                                   # closed_loop
    for e in both:
        jobs.append(_run(f"paper_example-{e}", ex.clsys, ex.X0, e))
    fused = anc.fused_closed_loop(ex.plant, ex.ctrl)                # fused
    for e in both:
        jobs.append(_run(f"fused-{e}", fused, ex.X0, e))
    outs = list(ex.ctrl.output_labels) + list(ex.plant.output_labels)
    mine = ct.interconnect([ex.ctrl, ex.plant], inplist=ex.clsys.input_labels,
                           inputs=ex.clsys.input_labels, outlist=outs, outputs=outs,
                           name="mine")
    X0_mine = np.concatenate([ex.ctrl.initial_state(), ex.X0[:2]])
    for e in both:                                                  # a user's interconnect
        jobs.append(_run(f"user_interconnect-{e}", mine, X0_mine, e))

    perturbed = anc.paper_plant(A=[[-1.0, 1.1], [-2.4, -1.5]], G_scale=0.7, name="perturbed")
    ctrl = anc.paper_controller(perturbed)
    cl = anc.closed_loop(perturbed, ctrl)
    for e in both:
        jobs.append(_run(f"paper_plant_perturbed-{e}", cl, anc.closed_loop_initial_state(
            cl, [0.5, -0.5]), e))

    sp = anc.short_period_plant()
    L, U = anc.short_period_bounds()
    f_nets, G_nets = short_period_networks(L, U)
    _, cl = anc.create_neural_smc_iosystem(sp, f_nets, G_nets, L, U, eps=0.05,
                                           gamma_psi=[[0.5, 1e-3, 1e-3]] * 2)
    for e in both:
        jobs.append(_run(f"short_period-{e}", cl, anc.closed_loop_initial_state(
            cl, [0.05, 0.0]), e))

    rb = anc.rigid_body_plant()
    L, U = anc.rigid_body_bounds(margin=0.3)
    _, cl = rigid_body_controller(rb, L, U)
    for e in both:
        jobs.append(_run(f"rigid_body-{e}", cl, anc.closed_loop_initial_state(
            cl, [0.2, -0.1, 0.1]), e))

    # control_affine_plant: f/G, dynamics, truth, f(x, params); every shipped basis
    fg = anc.control_affine_plant(f_one, G_one, 1, name="fg", truth={"f": f_one})
    dyn = anc.control_affine_plant(f_one, G_one, 1, name="dyn", dynamics=dynamics_one)
    par = anc.control_affine_plant(f_one_params, G_one, 1, name="par", params={"a": 1.5})
    bases = {"hat": HatBasis(-2.0, 2.0, 7), "gaussian": GaussianRBF(np.linspace(-2, 2, 7), 0.6),
             "normalized": NormalizedGaussianRBF(np.linspace(-2, 2, 7), 0.6),
             "mra": MultiResolutionRBF(-2.0, 2.0)}       # TensorProductBasis: rigid_body
    for label, basis in bases.items():
        _, cl = _one_state_controller(fg, basis)
        jobs.append(_run(f"fg-{label}-compiled", cl, anc.closed_loop_initial_state(cl, [0.2]),
                         "compiled"))
    _, cl = _one_state_controller(dyn)
    for e in both:
        jobs.append(_run(f"dynamics-{e}", cl, anc.closed_loop_initial_state(cl, [0.2]), e))
    _, cl = _one_state_controller(par)
    jobs.append(_run("f_params-python-control", cl, anc.closed_loop_initial_state(cl, [0.2]),
                     "python-control"))
    _, cl = _one_state_controller(fg, FunctionBasis(features, -2.0, 2.0))
    jobs.append(_run("function_basis-python-control", cl,
                     anc.closed_loop_initial_state(cl, [0.2]), "python-control"))

    # the studies' plants and the baselines, on python-control
    model = plant_variants.scaled_model(ex.plant, G_scale=0.8, A=[[-0.8, 1.0], [-2.5, -1.7]])
    lossy = plant_variants.with_effectiveness_loss(ex.plant, 0.5, 0.7)
    W = dict(Q=[400.0, 400.0], Qi=[400.0, 400.0], R=[1 / 900, 1 / 900])
    blocks = {"lossy_neural": (lossy, anc.paper_controller(lossy)),
              "scaled_model_neural": (model, anc.paper_controller()),
              "lqr": (ex.plant, anc.lqr_baseline(model, **W)),
              "gainsched_lqr": (ex.plant, anc.gainsched_lqr_baseline(
                  model, np.linspace(-6, 6, 5), ("x",), **W)),
              "fixed_smc": (ex.plant, anc.fixed_smc_baseline(ex.ctrl, 0.1,
                                                                   sliding="smooth")),
              "neural_no_sliding": (ex.plant, anc.neural_no_sliding_baseline(ex.ctrl))}
    solvers = {"lqr": {"method": "RK45", "rtol": 1e-6, "atol": 1e-8},      # as in compare.py
               "gainsched_lqr": {"method": "RK45", "rtol": 1e-6, "atol": 1e-8},
               "fixed_smc": {"method": "BDF", "rtol": 1e-3, "atol": 1e-6}}
    for label, (plant, block) in blocks.items():
        cl = anc.closed_loop(plant, block)
        jobs.append(_run(f"{label}-python-control", cl, _block_X0(cl, [0.5, -0.5]),
                         "python-control", solvers.get(label)))
    return jobs


def _simulate(job):
    label, sys_, U, X0, engine, solver = job
    resp, _ = anc.simulate(sys_, T, U, X0, engine=engine, solver=solver, domain="ignore",
                           max_evaluations=BUDGET)
    return {key: np.array(getattr(resp, key)) for key in ("time", "states", "outputs")}


_CHILD = """
import pickle, sys
import numpy as np
sys.path.insert(0, sys.argv[3])          # the module-level functions of this test file
import adaptive_nn_control as anc
with open(sys.argv[1], "rb") as fh:
    T, budget, jobs = pickle.load(fh)
out = {}
for label, sys_, U, X0, engine, solver in jobs:
    resp, _ = anc.simulate(sys_, T, U, X0, engine=engine, solver=solver, domain="ignore",
                           max_evaluations=budget)
    out[label] = {key: np.array(getattr(resp, key)) for key in ("time", "states", "outputs")}
with open(sys.argv[2], "wb") as fh:
    pickle.dump(out, fh)
"""


@pytest.fixture(scope="module")
def jobs():
    return closed_loop_jobs()


@pytest.mark.slow
def test_every_closed_loop_runs_bit_identically_after_a_trip_to_a_fresh_process(jobs, tmp_path):
    src, dst = tmp_path / "jobs.pkl", tmp_path / "results.pkl"
    src.write_bytes(pickle.dumps((T, BUDGET, jobs)))           # every object, in this process
    here = {job[0]: _simulate(job) for job in jobs}            # the originals, run here
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(src), str(dst),
                           os.path.dirname(THIS_FILE)],
                          capture_output=True, text=True, timeout=300, env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr[-3000:]
    there = pickle.loads(dst.read_bytes())
    assert sorted(there) == sorted(here)
    for label in here:
        for key in ("time", "states", "outputs"):
            np.testing.assert_array_equal(there[label][key], here[label][key],
                                          err_msg=f"{label}: {key}")


def test_every_closed_loop_runs_identically_after_a_round_trip_here(jobs):
    """Also in this process (compiled code dropped in the pickle, made again on use)."""
    for job in jobs[:6]:
        copy_ = pickle.loads(pickle.dumps(job))
        a, b = _simulate(job), _simulate(copy_)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{job[0]}: {key}")


def _every_block():
    """Every public block by itself: plants, controllers and baselines."""
    ex = anc.paper_example(T=1.0)
    model = plant_variants.scaled_model(ex.plant, G_scale=0.8)
    W = dict(Q=[400.0, 400.0], Qi=[400.0, 400.0], R=[1 / 900, 1 / 900])
    return {
        "paper_plant": ex.plant, "paper_plant_perturbed": anc.paper_plant(G_scale=0.7),
        "short_period_plant": anc.short_period_plant(), "rigid_body_plant": anc.rigid_body_plant(),
        "f_G_plant": anc.control_affine_plant(f_one, G_one, 1),
        "dynamics_plant": anc.control_affine_plant(f_one, G_one, 1, dynamics=dynamics_one),
        "effectiveness_loss": plant_variants.with_effectiveness_loss(ex.plant, 1.0, 0.7),
        "scaled_model": model,
        "paper_controller": anc.paper_controller(), "example_controller": ex.ctrl,
        "model_feedforward": anc.model_feedforward(model),
        "lqr": anc.lqr_baseline(model, **W),
        "gainsched_lqr": anc.gainsched_lqr_baseline(model, np.linspace(-6, 6, 5), ("x",),
                                                          **W),
        "fixed_smc": anc.fixed_smc_baseline(ex.ctrl, 0.1),
        "neural_no_sliding": anc.neural_no_sliding_baseline(ex.ctrl),
    }


def test_every_block_pickles_and_gives_the_same_outputs():
    rng = np.random.default_rng(10)
    for label, block in _every_block().items():
        back = pickle.loads(pickle.dumps(block))
        assert type(back) is type(block), label
        assert back.params.keys() == block.params.keys(), label
        x = rng.normal(0.0, 0.3, block.nstates)
        if isinstance(block, anc.NeuralSMCController):
            x = block.initial_state() + 0.0
        u = rng.normal(0.0, 0.3, block.ninputs)
        np.testing.assert_array_equal(back.output(0.0, x, u), block.output(0.0, x, u),
                                      err_msg=label)
        if block.nstates:
            np.testing.assert_array_equal(back.dynamics(0.0, x, u), block.dynamics(0.0, x, u),
                                          err_msg=label)
        copied = copy.deepcopy(block)                         # and deep copies work
        np.testing.assert_array_equal(copied.output(0.0, x, u), block.output(0.0, x, u),
                                      err_msg=label)


def test_a_pickled_controller_has_the_same_params_and_initial_state():
    ctrl = anc.paper_controller(sliding="smooth", u_max=50.0)
    back = pickle.loads(pickle.dumps(ctrl))
    assert back.params.keys() == ctrl.params.keys()
    for key, val in ctrl.params.items():
        np.testing.assert_array_equal(back.params[key], val, err_msg=key)
    np.testing.assert_array_equal(back.initial_state(), ctrl.initial_state())
    np.testing.assert_array_equal(back.initial_state({"nsmc_psi0": 0.1}),
                                  ctrl.initial_state({"nsmc_psi0": 0.1}))
    assert (back.pairing, back.network_names, back.u_max.tolist()) == \
        (ctrl.pairing, ctrl.network_names, ctrl.u_max.tolist())
    assert back.law is not ctrl.law and back.plant is not ctrl.plant


def test_pickling_and_unpickling_mutate_nothing():
    ex = anc.paper_example(T=1.0)
    anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, max_evaluations=BUDGET)   # warm
    before = pickle.dumps(ex.clsys)
    kept = {k: v for k, v in vars(ex.plant).items()}
    one, two = pickle.loads(before), pickle.loads(before)
    assert pickle.dumps(ex.clsys) == before                   # the original is unchanged
    assert vars(ex.plant) == kept
    assert ex.plant._compiled is not None                     # its compiled code kept, too
    one.syslist[1].law._cache = ("touched", None)             # the copies are independent
    assert two.syslist[1].law._cache == (None, None)
    assert pickle.loads(pickle.dumps(one)).syslist[0]._compiled is None


def test_copies_of_a_closed_loop_simulate():
    ex = anc.paper_example(T=1.0)
    for make in (copy.copy, copy.deepcopy, lambda s: s.copy(name="again")):
        clone = make(ex.clsys)
        resp, _ = anc.simulate(clone, ex.timepts, ex.inputs, ex.X0, engine="python-control",
                               max_evaluations=BUDGET)
        assert resp.success


def _state(sys_):
    """What a run must leave as it was: the pickled state and every block's params."""
    return pickle.dumps(sys_), [dict(b.params) for b in [sys_, *getattr(sys_, "syslist", [])]]


@pytest.mark.parametrize("which, engine", [("clsys", "compiled"), ("clsys", "python-control"),
                                           ("fused", "compiled"), ("fused", "python-control")])
def test_four_threads_on_one_shared_loop_agree_and_leave_it_unchanged(which, engine):
    ex = anc.paper_example(T=1.0)
    shared = ex.clsys if which == "clsys" else anc.fused_closed_loop(ex.plant, ex.ctrl)

    def run(_):
        resp, _ = anc.simulate(shared, ex.timepts, ex.inputs, ex.X0, engine=engine,
                               max_evaluations=BUDGET)
        return resp.states, resp.outputs

    serial = run(None)                               # also compiles what the engine needs
    before = _state(shared)
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(run, range(4)))
    assert _state(shared) == before
    for states, outputs in results:
        np.testing.assert_array_equal(states, serial[0])
        np.testing.assert_array_equal(outputs, serial[1])
    # and correct: the tracking error falls, as on the paper's example
    err = np.abs(serial[0][0] - ex.inputs[0])
    assert np.all(np.isfinite(serial[0])) and err[-1] < err[0]


def test_simulate_patches_nothing_on_the_system_it_is_given():
    ex = anc.paper_example(T=1.0)
    before = {id(b): dict(vars(b)) for b in [ex.clsys, *ex.clsys.syslist]}
    anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="python-control",
                 max_evaluations=BUDGET)
    for b in [ex.clsys, *ex.clsys.syslist]:
        assert "_rhs" not in vars(b)
        after = vars(b)
        assert after.keys() == before[id(b)].keys()
        for key, val in before[id(b)].items():
            if key not in ("_cache",):
                assert after[key] is val, (b.name, key)


# -- a user's lambda ------------------------------------------------------------------------

def _lambda_plant(**kw):
    return anc.control_affine_plant(lambda x: -x, lambda x: np.eye(1), 1, name="mine", **kw)


def test_a_lambda_plant_travels_by_value_with_cloudpickle():
    pytest.importorskip("cloudpickle")
    plant = _lambda_plant(truth={"f": lambda x: -x})
    _, cl = _one_state_controller(plant)
    X0 = anc.closed_loop_initial_state(cl, [0.2])
    back = pickle.loads(pickle.dumps(cl))
    a = _simulate(("a", cl, _reference(1), X0, "compiled", None))
    b = _simulate(("b", back, _reference(1), X0, "compiled", None))
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert back.syslist[0].truth["f"](np.array([2.0])).tolist() == [-2.0]
    # a FunctionBasis of a lambda, too (the python-control engine runs it)
    _, cl = _one_state_controller(plant, FunctionBasis(lambda Z: np.hstack([Z ** 0, Z]),
                                                       -2.0, 2.0))
    X0 = anc.closed_loop_initial_state(cl, [0.2])
    a = _simulate(("a", cl, _reference(1), X0, "python-control", None))
    b = _simulate(("b", pickle.loads(pickle.dumps(cl)), _reference(1), X0, "python-control",
                   None))
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


@pytest.fixture
def no_cloudpickle(monkeypatch):
    monkeypatch.setitem(sys.modules, "cloudpickle", None)      # import cloudpickle fails


def _local_def_plant():
    def f(x):
        return -x
    return anc.control_affine_plant(f, G_one, 1, name="local")


def case(id, fn, exc, regex, arg):
    """One row: ``fn()`` must raise ``exc`` matching ``regex``, naming ``arg``."""
    return pytest.param(fn, exc, regex, arg, id=id)


PE = PicklingError
WHAT = r"expected a function pickle can import by name .*; received '.*<lambda>'"

CASES = [
    case("lambda-f", lambda: pickle.dumps(_lambda_plant()), PE,
         rf"^plant 'mine': f: {WHAT}", "f"),
    case("lambda-G", lambda: pickle.dumps(anc.control_affine_plant(
        f_one, lambda x: np.eye(1), 1, name="mine")), PE, rf"^plant 'mine': G: {WHAT}", "G"),
    case("lambda-dynamics", lambda: pickle.dumps(anc.control_affine_plant(
        f_one, G_one, 1, name="mine", dynamics=lambda x, u: dynamics_one(x, u))), PE,
        rf"^plant 'mine': updfcn: {WHAT}", "updfcn"),
    case("lambda-truth", lambda: pickle.dumps(anc.control_affine_plant(
        f_one, G_one, 1, name="mine", truth={"w": lambda s: s})), PE,
        rf"^plant 'mine': truth\['w'\]: {WHAT}", "truth['w']"),
    case("lambda-f-params", lambda: pickle.dumps(anc.control_affine_plant(
        lambda x, params: -x, G_one, 1, name="mine")), PE, rf"^plant 'mine': f: {WHAT}", "f"),
    case("local-def-f", lambda: pickle.dumps(_local_def_plant()), PE,
         r"^plant 'local': f: expected a function pickle can import by name .*; received "
         r"'_local_def_plant.<locals>.f'", "f"),
    case("lambda-in-controller", lambda: pickle.dumps(_one_state_controller(_lambda_plant())[0]),
         PE, rf"^plant 'mine': f: {WHAT}", "plant 'mine'"),
    case("lambda-in-closed-loop", lambda: pickle.dumps(_one_state_controller(_lambda_plant())[1]),
         PE, rf"^plant 'mine': f: {WHAT}", "plant 'mine'"),
    case("lambda-in-fused-loop", lambda: pickle.dumps(anc.fused_closed_loop(
        _lambda_plant(), _one_state_controller(_lambda_plant())[0])), PE,
        rf"^plant 'mine': f: {WHAT}", "plant 'mine'"),
    case("lambda-f0", lambda: pickle.dumps(anc.NeuralSMCController(
        anc.control_affine_plant(f_one, G_one, 1), None, None, [[0.5]], [[2.0]], name="c1",
        f0=lambda x: -x)), PE, rf"^controller 'c1': f0: {WHAT}", "f0"),
    case("lambda-in-function-basis", lambda: pickle.dumps(anc.NeuralSMCController(
        anc.control_affine_plant(f_one, G_one, 1), [anc.Network(FunctionBasis(
            lambda Z: np.hstack([Z ** 0, Z]), -1.0, 1.0), 0)], None, [[0.5]], [[2.0]],
        name="c1")), PE, rf"^controller 'c1': networks\[0\]\['network'\]\.basis\.func: {WHAT}",
        "basis.func"),
    case("lambda-under-effectiveness-loss", lambda: pickle.dumps(
        plant_variants.with_effectiveness_loss(_lambda_plant(), 1.0, 0.5)), PE,
        rf"^plant 'mine': f: {WHAT}", "f"),
    case("lambda-under-scaled-model", lambda: pickle.dumps(
        plant_variants.scaled_model(_lambda_plant(), G_scale=0.5)), PE,
        rf"^plant 'mine_model': f: {WHAT}", "f"),
    case("lambda-model-of-feedforward", lambda: pickle.dumps(
        anc.model_feedforward(_lambda_plant())), PE, rf"^plant 'mine': f: {WHAT}", "f"),
]


@pytest.mark.usefixtures("no_cloudpickle")
@pytest.mark.parametrize("make, exc, regex, arg", CASES)
def test_bad_input_gets_a_specific_message(make, exc, regex, arg):
    check_specific_message(make, exc, regex, arg)
    message = str(raised(make))
    assert "module level" in message and "cloudpickle" in message


@pytest.mark.usefixtures("no_cloudpickle")
@pytest.mark.parametrize("make, exc, regex, arg", CASES)
def test_bad_input_never_escapes_from_numpy_or_scipy(make, exc, regex, arg):
    """A TypeError raised by our own code, not pickle's own message about ``<lambda>``."""
    caught = check_raised_by_the_package(
        make, arg, __file__, foreign=("Can't pickle", "attribute lookup", "Can't get local object"))
    assert isinstance(caught, pickle.PicklingError)

@pytest.mark.usefixtures("no_cloudpickle")
def test_a_lambda_plant_still_copies_and_simulates_without_cloudpickle():
    _, cl = _one_state_controller(_lambda_plant())
    X0 = anc.closed_loop_initial_state(cl, [0.2])
    for clone in (copy.copy(cl), copy.deepcopy(cl), cl.copy(name="again")):
        resp, _ = anc.simulate(clone, T, _reference(1), X0, engine="python-control",
                               max_evaluations=BUDGET)
        assert resp.success
