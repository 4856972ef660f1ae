"""Learning modifications and per-network leakage (issue 12, points 3 and 4).

- the kernel's updates (27)-(28) for 'sigma', 'e' and 'none', against the
  formulas, with each network's own sigma;
- the params ``<name>_sigma_<network>``: None inherits ``<name>_sigma``,
  bad values are refused naming the key;
- 'none' is the pure gradient: bit-identical to sigma = 0;
- the ultimate bound with per-network sigma, and its refusal for 'e' and
  'none' (the Lyapunov-envelope test in test_controller.py covers each);
- 600 s of the paper's example: the g networks' weights creep with one
  sigma for all (their leakage time constant 1 / (sigma rate) is 1e6 s);
  with their own sigma they settle.
"""

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.law.analysis import lyapunov_function, uub_bound

from conftest import one_state_plant

G_NETS = ("w2", "w3", "w5", "w6")


def scalar_controller(**kwargs):
    plant, f, G = one_state_plant()
    hat = anc.HatBasis(-4.0, 4.0, 9)
    ctrl = anc.NeuralSMCController(
        plant, [anc.Network(hat, 0, rate=2.0, name="f")],
        [[anc.Network(hat, 0, theta0=1.0, rate=0.05, name="g")]], [[0.5]], [[1.5]],
        eps=0.1, sigma=0.2, gamma_psi=0.5, psi0=0.01, **kwargs)
    return ctrl, f, G


# ---------------------------------------------------------------------------
# the kernel's updates against the formulas
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_modification_leaks_as_its_formula_says(seed):
    rng = np.random.default_rng(seed)
    runs = {m: anc.paper_controller(modification=m) for m in anc.MODIFICATIONS}
    law = runs["sigma"].law
    xc = runs["sigma"].initial_state()
    xc[law.sl_eta] = rng.normal(size=2)
    xc[law.sl_theta] += 0.1 * rng.normal(size=law.n_theta)
    xc[law.sl_psi] = rng.uniform(0.0, 0.5, law.n_psi)
    x, xd, xdd = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
    params = dict(runs["sigma"].params, nsmc_sigma=0.3, nsmc_sigma_w3=7.0, nsmc_sigma_w1x=0.0)
    ev = {m: ctrl.law.evaluate(xc, x, xd, xdd, ctrl.law.parse_params(params))
          for m, ctrl in runs.items()}
    s = ev["sigma"]["s"]
    assert all(np.array_equal(ev[m]["s"], s) for m in ev)          # the law is the same
    P = law.parse_params(params)
    rows = np.repeat([d["row"] for d in law.networks],
                     [d["theta"].stop - d["theta"].start for d in law.networks])
    sig_w = np.array([{"w3": 7.0, "w1x": 0.0}.get(d["name"], 0.3) for d in law.networks])
    assert np.array_equal(P["sigmas"], sig_w)
    leak_theta = P["rate_theta"] * P["sigma_theta"] * (xc[law.sl_theta] - law.theta0)
    leak_psi = P["gamma_psi"].ravel() * 0.3 * xc[law.sl_psi]
    gradient = ev["none"]["dxc"]

    def close(got, want, ref):                       # round-off of the terms summed
        return np.all(np.abs(got - want) <= 1e-13 * (np.abs(ref) + np.abs(want)))

    for m, scale in (("sigma", np.ones(2)), ("e", np.abs(s))):
        d = ev[m]["dxc"] - gradient
        assert np.array_equal(d[law.sl_eta], np.zeros(2))
        assert close(d[law.sl_theta], -scale[rows] * leak_theta, gradient[law.sl_theta])
        assert close(d[law.sl_psi], -np.repeat(scale, 3) * leak_psi, gradient[law.sl_psi])
        assert np.abs(d[law.sl_theta]).max() > 0


def test_per_network_sigma_params_inherit_and_are_checked():
    ctrl, _, _ = scalar_controller()
    law = ctrl.law
    assert ctrl.params["nsmc_sigma_f"] is None and ctrl.params["nsmc_sigma_g"] is None
    assert np.array_equal(law.parse_params({**ctrl.params, "nsmc_sigma": 0.7})["sigmas"],
                          [0.7, 0.7])
    P = law.parse_params({**ctrl.params, "nsmc_sigma": 0.7, "nsmc_sigma_g": 3.0})
    assert np.array_equal(P["sigmas"], [0.7, 3.0]) and P["sigma"] == 0.7
    # a network's own sigma is its default
    plant, _, _ = one_state_plant()
    hat = anc.HatBasis(-4.0, 4.0, 9)
    own = anc.NeuralSMCController(plant, [anc.Network(hat, 0, name="f", sigma=0.05)], None,
                                  [[0.5]], [[1.5]], sigma=0.2)
    assert own.params["nsmc_sigma_f"] == 0.05
    assert own.law.parse_params(own.params)["sigmas"].tolist() == [0.05]
    for bad, exc in ((-1.0, ValueError), (np.nan, ValueError), (True, TypeError),
                     ("0.1", TypeError), ([0.1, 0.2], ValueError)):
        with pytest.raises(exc, match=r"^params\['nsmc_sigma_g'\]: expected"):
            law.parse_params({**ctrl.params, "nsmc_sigma_g": bad})
    with pytest.raises(ValueError, match=r"^sigma: expected None or a finite number >= 0"):
        anc.Network(hat, 0, sigma=-0.1)
    with pytest.raises(ValueError, match=r"^modification: expected one of \('sigma', 'e', "
                                         r"'none'\); received 'leaky'"):
        scalar_controller(modification="leaky")
    with pytest.raises(TypeError, match=r"^adapt_input: expected True or False"):
        scalar_controller(adapt_input=1)


def test_no_modification_is_the_pure_gradient():
    """'none' ignores sigma: the run is bit-identical to sigma-modification at sigma = 0."""
    t = np.linspace(0, 20, 2001)
    U = np.vstack([np.sin(0.4 * t), 0.4 * np.cos(0.4 * t)])
    out = []
    for mod, sigma in (("none", 0.2), ("sigma", 0.0)):
        ctrl, _, _ = scalar_controller(modification=mod)
        loop = anc.closed_loop(ctrl.plant, ctrl)
        X0 = anc.closed_loop_initial_state(loop, [0.5])
        resp, _ = anc.simulate(loop, t, U, X0, params={"nsmc_sigma": sigma},
                               max_evaluations=200_000)
        out.append(resp.states)
    assert np.array_equal(out[0], out[1])


# ---------------------------------------------------------------------------
# the ultimate bound with per-network sigma
# ---------------------------------------------------------------------------
def test_uub_bound_takes_each_networks_sigma():
    ctrl, f, G = scalar_controller()
    lo, hi = [-4.0], [4.0]
    params = {"nsmc_sigma_g": 2.0}
    b = uub_bound(ctrl, f, G, lo, hi, params=params)
    P = ctrl.law.parse_params({**ctrl.params, **params})
    c = min(2.0 * P["k"].min(), 0.2 * 2.0, 2.0 * 0.05, 0.2 * 0.5)
    assert b.c == pytest.approx(c, rel=1e-15)
    law = ctrl.law
    g = law.networks[law.network_index["g"]]["theta"]
    f_ = law.networks[law.network_index["f"]]["theta"]
    lam = (anc.KAPPA * 0.1 * b.psibar_star.sum()
           + 0.5 * (0.2 * np.sum((b.theta_star[f_] - law.theta0[f_]) ** 2)
                    + 2.0 * np.sum((b.theta_star[g] - law.theta0[g]) ** 2)
                    + 0.2 * np.sum((b.psibar_star - 0.01) ** 2)))
    assert b.lam == pytest.approx(lam, rel=1e-12)
    with pytest.raises(ValueError, match=r"sigma and every network's sigma must be > 0"):
        uub_bound(ctrl, f, G, lo, hi, params={"nsmc_sigma_f": 0.0})


@pytest.mark.parametrize("mod", ["e", "none"])
def test_uub_bound_is_sigma_modifications_and_the_lyapunov_function_everyones(mod):
    ctrl, f, G = scalar_controller(modification=mod)
    with pytest.raises(ValueError, match=rf"^ctrl: its modification is '{mod}'; the envelope"):
        uub_bound(ctrl, f, G, [-4.0], [4.0])
    V = lyapunov_function(ctrl, f, G, [-4.0], [4.0])
    assert not hasattr(V, "envelope")


# ---------------------------------------------------------------------------
# 600 s of the paper's example: per-network sigma settles the g networks
# ---------------------------------------------------------------------------
#: The g networks' own leakage: with their rate 1e-4 a time constant
#: 1 / (sigma rate) = 100 s, six of them in the run.
SIGMA_G = 100.0


def long_run(params):
    plant = anc.paper_plant()
    ctrl = anc.paper_controller(plant)
    loop = anc.fused_closed_loop(plant, ctrl)
    t = np.linspace(0.0, 600.0, 6001)
    xd, xdd = anc.paper_reference(t)
    X0 = np.concatenate([[0.5, -0.5], ctrl.initial_state()])
    resp, _ = anc.simulate(loop, t, np.vstack([xd, xdd]), X0, params=params,
                           max_evaluations=1_500_000)
    return ctrl, t, resp, xd


def excursion_by_third(ctrl, t, resp, name):
    law = ctrl.law
    sl = law.networks[law.network_index[name]]["theta"]
    xc = np.asarray(resp.states)[2:]
    dev = np.linalg.norm(xc[law.sl_theta][sl] - law.theta0[sl, None], axis=0)
    return [dev[(t >= a) & (t <= a + 200)].max() for a in (0, 200, 400)]


def test_600s_per_network_sigma_settles_the_g_networks():
    one = long_run(None)
    own = long_run({f"nsmc_sigma_{n}": SIGMA_G for n in G_NETS})
    grow = {}
    for label, run in (("one sigma", one), ("own sigma", own)):
        grow[label] = {n: (lambda e: e[2] / e[1])(excursion_by_third(*run[:3], n))
                       for n in G_NETS}
    e = {label: r[2].outputs[:2] - r[3] for label, r in (("one sigma", one), ("own sigma", own))}
    rms = {label: float(np.sqrt(np.mean(v[:, one[1] >= 400] ** 2))) for label, v in e.items()}
    print(f"\n600 s, max |theta - theta0| of the g networks, last third / middle third: "
          f"{ {k: {n: round(g, 3) for n, g in v.items()} for k, v in grow.items()} }; "
          f"RMS error over the last third {rms}")
    # one sigma (0.01, time constant 1e6 s): three of the four still creep outwards
    assert sum(g > 1.1 for g in grow["one sigma"].values()) >= 3, grow
    # their own sigma (time constant 100 s): none grows by more than 10% any more
    assert all(g <= 1.1 for g in grow["own sigma"].values()), grow
    # and the loop still tracks, within a factor 2 of the creeping one
    assert rms["own sigma"] < 2.0 * rms["one sigma"], rms
