"""Reliability, third round (issue 25): a loop's initial state with a baseline's states, and a
sweep stopped by Ctrl-C keeping what finished.

- ``closed_loop_initial_state`` builds X0 for any loop whose blocks know their initial state:
  the neural controllers (their priors), the LQR baselines (integrators at zero) and any
  block with ``initial_state(params=None)``; the plant is the one block that does not.
- ``run_sweep`` on Ctrl-C raises ``KeyboardInterrupt`` with ``exc.table``, the finished
  runs (no default budget: see its docstring).
"""

import pickle

import control as ct
import numpy as np
import pytest

import adaptive_nn_control as anc

from conftest import bad_input_tests, case

VE = ValueError


def _lqr_loop(sched=False):
    ex = anc.paper_example(T=1.0)
    ctrl = (anc.gainsched_lqr_baseline(ex.plant, [[-0.5], [0.5]]) if sched
            else anc.lqr_baseline(ex.plant))
    return ex, ctrl, anc.closed_loop(ex.plant, ctrl)


class _BadState:
    def __init__(self, value):
        self.value = value

    def __call__(self, params=None):
        return self.value


class _Raising:
    def __init__(self, exc):
        self.exc = exc

    def __call__(self, params=None):
        raise self.exc


def _no_params():
    return np.zeros(2)


def _start_with(initial_state):
    """closed_loop_initial_state of an LQR loop whose block's initial_state is this one."""
    ex, ctrl, _ = _lqr_loop()
    ctrl.initial_state = initial_state
    return anc.closed_loop_initial_state(anc.closed_loop(ex.plant, ctrl), [0.5, -0.5])


def _with_own_state(value):
    return _start_with(_BadState(value))


def _two_stateful_blocks():
    ex, ctrl, _ = _lqr_loop()
    filt = ct.ss(-np.eye(2), np.eye(2), np.eye(2), 0, inputs=["r[0]", "r[1]"],
                 outputs=["xd[0]", "xd[1]"], name="filt")
    cl = ct.interconnect([ex.plant, ctrl, filt], inplist=["r[0]", "r[1]", "xd_dot[0]",
                                                          "xd_dot[1]"],
                         outlist=list(ex.plant.output_labels))
    return anc.closed_loop_initial_state(cl, [0.5, -0.5])


CASES = [
    case("own-initial-state-wrong-length", lambda: _with_own_state(np.zeros(3)), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) returned .*; expected 2 finite real",
         "clsys"),
    case("own-initial-state-nan", lambda: _with_own_state(np.array([0.0, np.nan])), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) returned .*nan.*; expected 2 finite",
         "clsys"),
    case("own-initial-state-complex", lambda: _with_own_state(np.array([1j, 0.0])), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) returned .*; expected 2 finite real",
         "clsys"),
    case("own-initial-state-bools", lambda: _with_own_state([True, False]), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) returned .*; expected 2 finite real",
         "clsys"),
    case("own-initial-state-strings", lambda: _with_own_state(["a", "b"]), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) returned .*; expected 2 finite real",
         "clsys"),
    case("own-initial-state-raises", lambda: _start_with(_Raising(RuntimeError("boom"))), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) failed: RuntimeError: boom", "clsys"),
    case("own-initial-state-takes-no-params", lambda: _start_with(_no_params), VE,
         r"^clsys: block 'lqr''s initial_state\(params\) failed: TypeError", "clsys"),
    case("two-blocks-without-initial-state", _two_stateful_blocks, VE,
         r"^clsys: more than one block with states that does not know its initial state",
         "clsys"),
]

test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


@pytest.mark.parametrize("sched", [False, True], ids=["lqr", "gainsched-lqr"])
def test_an_lqr_loop_starts_from_its_plant_state_and_zero_integrators(sched):
    ex, ctrl, cl = _lqr_loop(sched)
    X0 = anc.closed_loop_initial_state(cl, [0.5, -0.5])
    assert X0.shape == (cl.nstates,)
    parts = dict(zip([b.name for b in cl.syslist], np.split(X0, np.cumsum(
        [b.nstates for b in cl.syslist])[:-1])))
    np.testing.assert_array_equal(parts["plant"], [0.5, -0.5])
    np.testing.assert_array_equal(parts[ctrl.name], np.zeros(ctrl.nstates))
    # python-control runs from it (the loop's states, in its order)
    t, U = ex.timepts[:5], ex.inputs[:, :5]
    resp = ct.input_output_response(cl, t, U, X0, return_x=True)
    np.testing.assert_array_equal(resp.states[:, 0], X0)
    assert np.all(np.isfinite(resp.states))


def test_the_initial_state_survives_pickling():
    _, ctrl, _ = _lqr_loop()
    back = pickle.loads(pickle.dumps(ctrl))
    np.testing.assert_array_equal(back.initial_state(), np.zeros(ctrl.nstates))


def test_a_neural_loop_is_unchanged():
    ex = anc.paper_example(T=1.0)
    np.testing.assert_array_equal(anc.closed_loop_initial_state(ex.clsys, [0.5, -0.5]), ex.X0)


# -- Ctrl-C in a sweep -------------------------------------------------------------------

def _square(x):
    return {"x2": x * x}


class _CtrlCAfter:
    """A progress callback that "presses Ctrl-C" in the parent after k finished runs."""

    def __init__(self, k):
        self.k = k

    def __call__(self, done, total, elapsed):
        if done >= self.k:
            raise KeyboardInterrupt


@pytest.mark.parametrize("executor", ["serial", None], ids=["serial", "worker-processes"])
def test_ctrl_c_in_a_sweep_keeps_the_finished_runs(executor):
    sets = anc.sweep.grid(x=list(range(8)))
    with pytest.raises(KeyboardInterrupt) as info:
        anc.run_sweep(_square, sets, executor=executor, progress=_CtrlCAfter(3),
                      **({} if executor else {"max_workers": 2}))
    table = info.value.table
    assert (len(table) == 3) if executor == "serial" else (3 <= len(table) < 8)
    for row in table.rows:
        assert row["x2"] == row["x"] ** 2


# -- the comparison command checks where it writes before it runs -----------------------

@pytest.mark.parametrize("where", ["out-is-a-file", "out-under-a-file", "json-folder-missing",
                                   "json-is-a-folder"])
def test_the_compare_command_refuses_its_output_before_any_run(where, tmp_path, monkeypatch):
    from adaptive_nn_control.commands import compare as command
    from adaptive_nn_control.commands.output import UsageError

    def no_runs(*args, **kwargs):
        raise AssertionError("a run started before the output was checked")

    monkeypatch.setattr(command, "effort_sweep", no_runs)
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    out, json_path = tmp_path / "out", None
    if where == "out-is-a-file":
        out = a_file
    elif where == "out-under-a-file":
        out = a_file / "out"
    elif where == "json-folder-missing":
        json_path = tmp_path / "missing" / "compare.json"
    else:
        json_path = tmp_path
    with pytest.raises(UsageError, match=r"^(out|json_path): expected"):
        command.compare_main(out=out, quick=True, studies=["paper"], quiet=True,
                             json_path=json_path)


# -- a run that ends its worker's Python: one failed row, not a lost sweep ------------------

def _exits(x):
    if x == 1:
        raise SystemExit(3)
    if x == 2:
        raise KeyboardInterrupt           # the run's own, in its worker
    return {"x2": x * x}


def test_sys_exit_or_ctrl_c_inside_one_run_fails_that_run_alone():
    import multiprocessing
    table = anc.run_sweep(_exits, anc.sweep.grid(x=[0, 1, 2, 3]), max_workers=2,
                          progress=False)
    errors = {f["index"]: f["error"] for f in table.failures}
    assert set(errors) == {1, 2}
    # (its exit code is said when pebble has it; under load it may report the death first)
    assert errors[1].startswith("WorkerDiedError: the worker process running this run died: ")
    assert "no other run was affected" in errors[1]
    assert errors[2].startswith("KeyboardInterrupt: raised by the run in its worker process")
    assert [r["x2"] for r in table.rows if r["x"] in (0, 3)] == [0, 9]
    assert not [p for p in multiprocessing.active_children()
                if p.name.startswith("pebble")]
