"""The sampled-data controller (issue 12, point 1): a discrete block, a sampled plant, one loop.

- the sampled plant integrates its period exactly (a linear plant's ZOH
  discretization) and pickles;
- exact knowledge on the Euler model gives s(k+1) = (1 - Ts K) s(k) to
  round-off (the discrete form of s' = -K s);
- as Ts shrinks the sampled loop converges to the continuous one, at first
  order (forward Euler and the zero-order hold are both first order);
- the compiled engine runs the sampled loop and agrees with python-control;
- bad input: clear errors naming the argument.

Every simulation has an evaluation budget (``max_evaluations``, in sample
periods for a sampled loop), so a wrong law fails in seconds.
"""

import pickle

import control as ct
import numpy as np
import pytest

import adaptive_nn_control as anc
from conftest import three_state_plant

#: Continuous reference of the convergence test: tight enough that its own
#: error (about 2e-4 against rtol 1e-7 in x over 4 s; the sgn switching
#: makes tighter ones dear) is far below the sampling's (above 2e-2).
TIGHT = {"method": "RK45", "rtol": 1e-8, "atol": 1e-10}


def linear_plant(a=-0.7, b=1.3):
    return anc.control_affine_plant(lambda x: a * x, lambda x: np.array([[b]]), n=1,
                                    name="lin")


# ---------------------------------------------------------------------------
# the sampled plant
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("Ts", [0.05, 0.3])
def test_sampled_plant_is_the_zero_order_hold_discretization(Ts):
    a, b = -0.7, 1.3
    sp = anc.sampled_plant(linear_plant(a, b), Ts)
    assert sp.dt == Ts and sp.isdtime() and sp.state_labels == ["x[0]"]
    rng = np.random.default_rng(12)
    for x, u in rng.normal(size=(5, 2)):
        exact = np.exp(a * Ts) * x + (np.exp(a * Ts) - 1) / a * b * u
        got = sp.updfcn(1.0, np.array([x]), np.array([u]), {})
        assert abs(got[0] - exact) <= 1e-8 * (1 + abs(exact))


def test_sampled_plant_follows_the_plant_params_and_pickles():
    plant = anc.paper_plant()
    sp = anc.sampled_plant(plant, 0.02)
    assert sp.params == plant.params and sp.params is not plant.params
    clone = pickle.loads(pickle.dumps(sp))
    x, u = np.array([0.3, -0.2]), np.array([1.0, -2.0])
    assert np.array_equal(clone.updfcn(0.0, x, u, {}), sp.updfcn(0.0, x, u, {}))
    assert sp.truth.keys() == plant.truth.keys()


# ---------------------------------------------------------------------------
# exact knowledge on the Euler model: s(k+1) = (1 - Ts K) s(k)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("Ts", [0.01, 0.1])
def test_exact_knowledge_on_the_euler_model_gives_geometric_s(Ts):
    """With f and G known (the nominal model, no networks, psi = 0) the law solves
    G u = -K s - f + xd_dot - C e exactly; on the Euler model x(k+1) = x + Ts (f +
    G u) with a ramp reference (xd(k+1) = xd(k) + Ts xd_dot exactly),
    e(k+1) = e - Ts (K s + C e) and eta(k+1) = eta + Ts e, so s(k+1) = (1 - Ts K) s(k)."""
    plant, f, G = three_state_plant()

    def euler(t, x, u, params):
        return x + Ts * (f(x) + G(x) @ u)

    model = ct.nlsys(euler, None, states=plant.state_labels, inputs=plant.input_labels,
                     outputs=plant.state_labels, name="euler_model", dt=Ts)
    k = np.array([1.0, 2.0, 3.0])
    ctrl, loop = anc.create_neural_smc_iosystem(
        model, None, None, np.full((3, 3), -0.15) + 0.85 * np.eye(3),
        np.full((3, 3), 0.15) + 1.15 * np.eye(3), f0=f, G0=G, c=0.5, k=k, gamma_psi=0.0,
        psi0=0.0, dt=Ts)                               # bounds that hold: no clipping
    N = 60
    t = Ts * np.arange(N)
    slope = np.array([0.2, -0.1, 0.05])
    U = np.vstack([0.1 + slope[:, None] * t, np.repeat(slope[:, None], N, axis=1)])
    X0 = anc.closed_loop_initial_state(loop, [0.4, -0.3, 0.2])
    resp, info = anc.simulate(loop, t, U, X0, max_evaluations=2 * N)
    assert info["engine"] == "python-control"          # a nominal model: Python parts
    s = resp.outputs[[loop.output_index[f"s[{j}]"] for j in range(3)]]
    assert np.abs(s[:, 0]).max() > 0.1
    assert not resp.outputs[loop.output_index["G_clipped"]].any()
    predicted = (1 - Ts * k)[:, None] * s[:, :-1]
    assert np.abs(s[:, 1:] - predicted).max() <= 1e-12 * np.abs(s).max()


# ---------------------------------------------------------------------------
# Ts -> 0: the sampled loop converges to the continuous one, at first order
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def continuous_paper():
    ex = anc.paper_example(T=4.0, dt=0.0025)
    resp, _ = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, solver=TIGHT,
                           max_evaluations=3_000_000)
    return ex, resp


def sampled_deviation(continuous_paper, Ts):
    ex, cont = continuous_paper
    sx = anc.paper_example(T=4.0, Ts=Ts)
    resp, info = anc.simulate(sx.clsys, sx.timepts, sx.inputs, sx.X0,
                              max_evaluations=sx.timepts.size)
    assert info["engine"] == "compiled"
    x_cont = np.array([np.interp(sx.timepts, ex.timepts, cont.outputs[i]) for i in range(2)])
    return np.abs(resp.outputs[:2] - x_cont).max()


def test_sampled_loop_converges_to_the_continuous_one_at_first_order(continuous_paper):
    dev = [sampled_deviation(continuous_paper, Ts) for Ts in (0.04, 0.02, 0.01, 0.005)]
    print(f"\nmax |x_sampled - x_continuous| over 4 s, Ts = 0.04 ... 0.005: "
          f"{[f'{d:.3g}' for d in dev]}")
    ratios = np.array(dev[:-1]) / np.array(dev[1:])
    assert np.all(dev[-1] < 0.1), dev
    # first order: halving Ts halves the deviation
    assert np.all((ratios > 1.6) & (ratios < 2.5)), ratios


# ---------------------------------------------------------------------------
# the compiled engine runs sampled loops, as python-control does
# ---------------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore:Unused output")      # the loop lists three outputs
@pytest.mark.parametrize("adapt", [False, True])
def test_compiled_sampled_loop_agrees_with_python_control(adapt):
    plant = anc.paper_plant()
    sp = anc.sampled_plant(plant, 0.02)
    ctrl = anc.paper_controller(sp, dt=0.02, adapt_input=adapt)
    # the user's own interconnection, outputs in another order
    refs = ctrl.external_labels
    loop = ct.interconnect([ctrl, sp], inplist=refs, inputs=refs,
                           outlist=["nsmc.u[1]", "plant.x", "nsmc.s[0]"],
                           outputs=["u1", "x0", "s0"], name="user_loop")
    t = np.arange(0, 3.0 + 0.01, 0.02)
    xd, xdd = anc.paper_reference(t)
    U = np.vstack([xd, xdd] + ([0.5 + 0.5 * (t < 1.5)] if adapt else []))
    X0 = np.concatenate([ctrl.initial_state(), [0.5, -0.5]])   # the controller is first
    a, ia = anc.simulate(loop, t, U, X0, engine="compiled", max_evaluations=t.size)
    b, ib = anc.simulate(loop, t, U, X0, engine="python-control", max_evaluations=t.size)
    assert ia["engine"] == "compiled" and ib["engine"] == "python-control"
    assert ia["rhs_evaluations"] == ib["rhs_evaluations"] == t.size    # one per sample
    assert a.output_labels == b.output_labels and a.state_labels == b.state_labels
    assert np.array_equal(a.time, b.time) and np.array_equal(a.inputs, b.inputs)
    assert np.allclose(a.states, b.states, rtol=1e-9, atol=1e-10)
    assert np.allclose(a.outputs, b.outputs, rtol=1e-9, atol=1e-9)


def test_sampled_step_is_euler_then_the_projections():
    plant = anc.sampled_plant(linear_plant(), 0.01)
    hat = anc.HatBasis(-2.0, 2.0, 5)             # a partition of unity: G's weights boxed
    ctrl = anc.NeuralSMCController(plant, [anc.Network(hat, 0, rate=2.0)],
                                   [[anc.Network(hat, 0, theta0=1.3, rate=0.5)]], [[1.0]],
                                   [[1.6]], sigma=1.0, gamma_psi=1.0, dt=0.01)
    law = ctrl.law
    rng = np.random.default_rng(3)
    xc = ctrl.initial_state()
    xc[law.sl_psi] = rng.uniform(0.1, 0.2, law.n_psi)
    g = law.networks[law.network_index["g00"]]["theta"]
    xc[law.sl_theta][g] = rng.uniform(1.1, 1.5, 5)    # in the box [1, 1.6], off the prior
    x, r = np.array([0.3]), np.array([0.0, 0.1])
    dxc, y = law.step(xc, x, r, ctrl.params)
    for Ts in (0.01, 1e3):                    # 1e3: the step overshoots every box
        nxt, y2 = law.sampled_step(xc, x, r, ctrl.params, Ts)
        assert np.array_equal(ctrl._updfcn(0.0, xc, np.concatenate([x, r]), ctrl.params),
                              law.sampled_step(xc, x, r, ctrl.params, ctrl.dt)[0])
        assert np.array_equal(y, y2)
        euler = xc + Ts * dxc
        want = euler.copy()
        lo, hi = law.spec.proj_lower, law.spec.proj_upper
        th = want[law.sl_theta]
        th[law.spec.projected] = np.clip(th[law.spec.projected], lo[law.spec.projected],
                                         hi[law.spec.projected])
        want[law.sl_theta] = th
        want[law.sl_psi] = np.maximum(want[law.sl_psi], 0.0)
        assert np.allclose(nxt, want, rtol=1e-15, atol=0.0)
        if Ts == 0.01:
            assert np.array_equal(nxt, euler)       # nothing to project at this rate
        else:
            assert not np.array_equal(nxt, euler)
            assert np.any(nxt[law.sl_psi] == 0.0) and np.any(nxt[law.sl_theta][g] == 1.0)


def test_sampled_loop_budget_and_plant_failure_say_when():
    sx = anc.paper_example(T=2.0, Ts=0.01)
    for engine in ("compiled", "python-control"):
        with pytest.raises(anc.SimulationError, match=r"budget of 20 .* t = 0\.2"):
            anc.simulate(sx.clsys, sx.timepts, sx.inputs, sx.X0, engine=engine,
                         max_evaluations=20)

    def f(x):
        return np.array([np.nan if x[0] > 0.6 else -x[0]])

    plant = anc.control_affine_plant(f, lambda x: np.array([[1.0]]), n=1, name="bad")
    sp = anc.sampled_plant(plant, 0.05)
    ctrl, loop = anc.create_neural_smc_iosystem(sp, G_lower=[[0.5]], G_upper=[[2.0]],
                                                dt=0.05)
    t = np.arange(0, 2.0 + 0.025, 0.05)
    U = np.vstack([0.9 * np.ones_like(t), np.zeros_like(t)])
    X0 = anc.closed_loop_initial_state(loop, [0.0])
    for engine in ("compiled", "python-control"):
        with pytest.raises(anc.SimulationError, match=r"period \[0\.15, 0\.2\] s"):
            anc.simulate(loop, t, U, X0, engine=engine, max_evaluations=t.size)


def test_sampled_controller_pickles_and_runs_the_same():
    sx = anc.paper_example(T=1.0, Ts=0.01)
    loop = pickle.loads(pickle.dumps(sx.clsys))
    a, _ = anc.simulate(sx.clsys, sx.timepts, sx.inputs, sx.X0, max_evaluations=200)
    b, _ = anc.simulate(loop, sx.timepts, sx.inputs, sx.X0, max_evaluations=200)
    assert np.array_equal(a.states, b.states)


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("dt, exc, msg", [
    (-0.1, ValueError, r"^dt: expected 0 \(continuous time\) or a sample period > 0"),
    (np.nan, ValueError, r"^dt: expected 0 \(continuous time\) or a sample period"),
    (np.inf, ValueError, r"^dt: expected 0 \(continuous time\) or a sample period"),
    (True, ValueError, r"^dt: expected .*received True \(python-control's unspecified"),
    (None, ValueError, r"^dt: expected .*received None"),
    ("0.1", TypeError, r"^dt: expected"),
])
def test_bad_sample_period_is_refused(dt, exc, msg):
    with pytest.raises(exc, match=msg):
        anc.paper_controller(dt=dt)


@pytest.mark.parametrize("dt, msg", [
    (0.0, r"^dt: expected a sample period > 0 in seconds; received 0\.0"),
    (-1.0, r"^dt: expected a sample period > 0 in seconds"),
    (float("inf"), r"^dt: expected a sample period > 0 in seconds"),
])
def test_sampled_plant_refuses_bad_periods(dt, msg):
    with pytest.raises(ValueError, match=msg):
        anc.sampled_plant(anc.paper_plant(), dt)


def test_sampled_plant_refuses_a_discrete_plant_and_bad_solvers():
    sp = anc.sampled_plant(anc.paper_plant(), 0.1)
    with pytest.raises(ValueError, match=r"^plant: expected a continuous-time block"):
        anc.sampled_plant(sp, 0.1)
    with pytest.raises(TypeError, match=r"^plant: expected a continuous-time"):
        anc.sampled_plant("plant", 0.1)
    with pytest.raises(ValueError, match=r"^solver\['method'\]"):
        anc.sampled_plant(anc.paper_plant(), 0.1, solver={"method": "Euler"})


def test_mixing_continuous_and_discrete_blocks_is_refused():
    plant = anc.paper_plant()
    sp = anc.sampled_plant(plant, 0.01)
    with pytest.raises(ValueError, match=r"^dt: the controller is sampled at dt = 0\.01 s, "
                                         r"but plant 'plant' is continuous.*sampled_plant"):
        anc.paper_controller(plant, dt=0.01)
    with pytest.raises(ValueError, match=r"^dt: the controller is continuous, but plant "
                                         r"'plant' is sampled at dt = 0\.01 s"):
        anc.paper_controller(sp)
    with pytest.raises(ValueError, match=r"^dt: .*sampled at dt = 0\.02 s, but plant "
                                         r"'plant' is sampled at dt = 0\.01 s"):
        anc.paper_controller(sp, dt=0.02)
    ctrl = anc.paper_controller(plant)                   # continuous, same labels
    with pytest.raises(ValueError, match=r"^ctrl: controller 'nsmc' is continuous, but "
                                         r"plant 'plant' is sampled"):
        anc.closed_loop(sp, ctrl)
    with pytest.raises(ValueError, match=r"^plant: a fused loop is continuous"):
        anc.fused_closed_loop(sp, anc.paper_controller(sp, dt=0.01))


def test_time_points_off_the_samples_are_refused():
    sx = anc.paper_example(T=1.0, Ts=0.01)
    t = np.linspace(0, 1.0, 51)                          # every 0.02 s
    U = np.vstack(anc.paper_reference(t))
    with pytest.raises(ValueError, match=r"^timepts: 'paper_loop' is sampled at dt = 0\.01 s"
                                         r", so the time points must be one per sample"):
        anc.simulate(sx.clsys, t, U, sx.X0)
    with pytest.raises(ValueError, match=r"^t_eval: 'paper_loop' is sampled at dt = 0\.01"):
        anc.simulate(sx.clsys, sx.timepts, sx.inputs, sx.X0, t_eval=t)
    with pytest.raises(ValueError, match=r"^Ts: expected a period that divides T = 1\.0"):
        anc.paper_example(T=1.0, Ts=0.3)


def test_the_kernel_clips_the_adaptation_switch():
    """adapt scales the learning; outside [0, 1] it is clipped, NaN shows as NaN."""
    ctrl = anc.paper_controller(adapt_input=True)
    law = ctrl.law
    xc = ctrl.initial_state()
    x, xd, xdd = np.array([0.7, -1.1]), np.array([0.0, 0.5]), np.array([1.0, -0.3])
    P = law.parse_params(ctrl.params)
    d = {a: law.evaluate(xc, x, xd, xdd, P, adapt=a)["dxc"] for a in (-1, 0, 0.25, 1, 2)}
    learn = slice(law.n, law.nstates)                    # theta and psi
    assert np.array_equal(d[0][learn], np.zeros(law.nstates - law.n))
    assert np.array_equal(d[-1], d[0]) and np.array_equal(d[2], d[1])
    assert np.allclose(d[0.25][learn], 0.25 * d[1][learn], rtol=1e-15, atol=0)
    for a in (0, 0.25, 2):
        assert np.array_equal(d[a][:law.n], d[1][:law.n])          # eta keeps integrating
    assert np.all(np.isnan(law.evaluate(xc, x, xd, xdd, P, adapt=np.nan)["dxc"][learn]))
