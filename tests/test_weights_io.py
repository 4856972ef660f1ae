"""Learned weights in and out (issue 12, item 5): export, save, load, start a new controller."""

import pickle

import numpy as np
import pytest

import adaptive_nn_control as anc

from conftest import check_raised_by_the_package, check_specific_message


@pytest.fixture(scope="module")
def learned():
    """The paper's example after 60 s of learning, and what it learned."""
    ex = anc.paper_example(T=60.0)
    resp, _ = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, solver=ex.solver,
                           max_evaluations=200_000)
    return ex, resp, ex.ctrl.export_weights(resp)


def test_export_gives_every_network_and_psi_of_the_last_state(learned):
    ex, resp, w = learned
    xc = ex.ctrl.controller_state(resp)[:, -1]
    assert set(w) == set(ex.ctrl.network_names) | {"psi"}
    for name in ex.ctrl.network_names:
        np.testing.assert_array_equal(w[name], ex.ctrl.weights(name, xc))
    np.testing.assert_array_equal(w["psi"], ex.ctrl.psi(xc))
    w["w3"][:] = 0.0                                   # a copy, not a view of the response
    assert np.any(ex.ctrl.weights("w3", ex.ctrl.controller_state(resp)[:, -1]) != 0.0)


def test_a_file_round_trip_starts_a_controller_from_what_was_learned(learned, tmp_path):
    ex, resp, _ = learned
    path = tmp_path / "learned.npz"
    w = ex.ctrl.export_weights(resp, path=path)
    warm = ex.ctrl.with_weights(path)
    xc = ex.ctrl.controller_state(resp)[:, -1]
    x0 = warm.initial_state()
    np.testing.assert_array_equal(x0[warm.law.sl_theta], xc[ex.ctrl.law.sl_theta])
    np.testing.assert_array_equal(x0[warm.law.sl_psi], xc[ex.ctrl.law.sl_psi])
    assert not np.any(x0[warm.law.sl_eta])             # a fresh integrator
    assert warm.network_names == ex.ctrl.network_names and warm.pairing == ex.ctrl.pairing
    for key, value in ex.ctrl.params.items():          # tunables and rates; psi0 is learned
        if not key.endswith("psi0"):
            np.testing.assert_array_equal(warm.params[key], value)
    np.testing.assert_array_equal(warm.params[warm.param("psi0")], w["psi"])
    pickle.loads(pickle.dumps(warm))
    # what was learned shows: from the same start, the warm controller tracks better at once
    loop = anc.closed_loop(ex.plant, warm)
    X0 = np.concatenate([ex.X0[:2], x0])
    t = ex.timepts[ex.timepts <= 10.0]
    cold, _ = anc.simulate(ex.clsys, t, ex.inputs[:, :t.size], ex.X0, max_evaluations=100_000)
    hot, _ = anc.simulate(loop, t, ex.inputs[:, :t.size], X0, max_evaluations=100_000)
    late = t >= 5.0                                     # after the initial transient
    err = [np.linalg.norm(np.asarray(r.outputs[:2]) - ex.inputs[:2, :t.size], axis=0)
           for r in (cold, hot)]
    rms = [np.sqrt(np.mean(e ** 2)) for e in err]
    rms_late = [np.sqrt(np.mean(e[late] ** 2)) for e in err]
    e_end = np.linalg.norm(np.asarray(resp.outputs[:2]) - ex.inputs[:2], axis=0)
    learned_rms = np.sqrt(np.mean(e_end[ex.timepts >= 40.0] ** 2))   # where the first run ended
    assert rms[1] < rms[0] and rms_late[1] < rms_late[0], (rms, rms_late)
    assert rms_late[1] < 1.5 * learned_rms, (rms_late, learned_rms)


def test_a_new_name_and_the_given_dict_untouched(learned):
    ex, resp, w = learned
    before = {k: v.copy() for k, v in w.items()}
    other = ex.ctrl.with_weights(w, name="warm")
    assert other.name == "warm" and "warm_psi0" in other.params
    for k in w:
        np.testing.assert_array_equal(w[k], before[k])


def case(id, fn, exc, regex, arg):
    return pytest.param(fn, exc, regex, arg, id=id)


def _ctrl():
    return anc.paper_controller(diagnostics=False)


def _w(**changes):
    ctrl = _ctrl()
    w = ctrl.export_weights(ctrl.initial_state())
    w.update(changes)
    return ctrl, {k: v for k, v in w.items() if v is not None}


def _with(**changes):
    ctrl, w = _w(**changes)
    return ctrl.with_weights(w)


VE, TE = ValueError, TypeError

CASES = [
    case("missing-network", lambda: _with(w3=None), VE,
         r"^weights: expected the networks \[.*\] and 'psi'; missing \['w3'\], unknown \[\]",
         "weights"),
    case("unknown-key", lambda: _with(w9=np.zeros(32)), VE, r"unknown \['w9'\]", "weights"),
    case("wrong-shape", lambda: _with(w3=np.zeros(31)), VE,
         r"^weights\['w3'\]: expected shape \(32,\); received \(31,\)", "weights"),
    case("nan", lambda: _with(w3=np.full(32, np.nan)), VE,
         r"^weights\['w3'\]: expected finite values", "weights"),
    case("strings", lambda: _with(w3=np.array(["a"] * 32)), TE,
         r"^weights\['w3'\]: expected real numbers", "weights"),
    case("psi-negative", lambda: _with(psi=-np.ones((2, 3))), VE,
         r"^weights\['psi'\]: expected bounds >= 0", "weights"),
    case("psi-shape", lambda: _with(psi=np.ones(6)), VE,
         r"^weights\['psi'\]: expected shape \(2, 3\); received \(6,\)", "weights"),
    case("not-a-dict", lambda: _ctrl().with_weights([1, 2]), TE,
         r"^weights: expected the dict of export_weights or the path", "weights"),
    case("no-such-file", lambda: _ctrl().with_weights("/nonexistent/w.npz"), VE,
         r"^weights: expected an \.npz file written by export_weights; could not read",
         "weights"),
    case("trajectory", lambda: _ctrl().export_weights(np.zeros((_ctrl().nstates, 3))), VE,
         r"^xc: expected one controller state", "xc"),
    case("nan-state", lambda: _ctrl().export_weights(np.full(_ctrl().nstates, np.nan)), VE,
         r"^xc: expected a finite controller state", "xc"),
    case("path-type", lambda: _ctrl().export_weights(_ctrl().initial_state(), path=3), TE,
         r"^path: expected a file path", "path"),
]


@pytest.mark.parametrize("make, exc, regex, arg", CASES)
def test_bad_input_gets_a_specific_message(make, exc, regex, arg):
    check_specific_message(make, exc, regex, arg)


@pytest.mark.parametrize("make, exc, regex, arg", CASES)
def test_bad_input_never_escapes_from_numpy_or_scipy(make, exc, regex, arg):
    check_raised_by_the_package(make, arg, __file__)
