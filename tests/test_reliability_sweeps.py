"""Sweeps and comparisons that hang or lose results (issue 10, class 9).

A sweep has a per-run wall-time budget (``max_wall_s``) that fails an
over-budget run as a row; a worker process that dies fails only its own
row, named; every finished row survives any failure of another; the paper
scenario has an evaluation budget by default; a comparison records a
failing controller build as a failed record and goes on.

The first part is a table of bad inputs in the style of
``tests/test_validation.py``; the second checks behaviour. Scenarios are
module-level functions so that worker processes can unpickle them.
"""

import concurrent.futures as cf
import math
import multiprocessing
import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.sim.sweep import SweepError, WorkerDiedError, grid, run_sweep
from adaptive_nn_control.evaluation.compare import run_comparison
from adaptive_nn_control.evaluation.comparison_table import _export, verdict
from adaptive_nn_control.evaluation.specs import ControllerSpec
from adaptive_nn_control.studies.setups.paper import paper_scenarios
from adaptive_nn_control.sim.budget import (EVALUATIONS_PER_SECOND, MIN_EVALUATIONS,
                                            evaluation_budget)

from conftest import bad_input_tests, case

#: Generous for a run that returns at once, even on a loaded machine; short for a hang.
BUDGET_S = 2.0


# -- scenarios ----------------------------------------------------------------------

def healthy(x):
    return {"y": 10.0 * x, "y2": float(x * x)}


def troubled(x):
    """Healthy but for four values: a sleep that never ends, a busy loop, two deaths."""
    if x == 2:
        while True:
            time.sleep(0.05)
    if x == 3:
        while True:
            pass
    if x == 5:
        os.kill(os.getpid(), signal.SIGKILL)
    if x == 6:
        os._exit(1)
    return healthy(x)


def killer(x):
    """Dies for x == 1 (only ever run in worker processes)."""
    if x == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return healthy(x)


def sleeper(x):
    """Sleeps forever for x == 1 (only ever run in worker processes)."""
    if x == 1:
        while True:
            time.sleep(0.05)
    return healthy(x)


_RELEASE = threading.Event()


def held(x):
    """Waits (bounded) for the test to release it when x == 1; for thread executors."""
    if x == 1:
        _RELEASE.wait(30.0)
    return healthy(x)


def slow(x):
    time.sleep(0.3)
    return healthy(x)


def unsendable(x):
    if x == 1:
        return {"f": lambda: x}          # a lambda cannot be pickled back to the parent
    return healthy(x)


# -- the table of bad inputs (as tests/test_validation.py) ---------------------------

VE, TE = ValueError, TypeError


def _sweep(**kw):
    return run_sweep(healthy, grid(x=[1]), executor="serial", **kw)


def _lqr_specs():
    W = dict(Q=[400.0, 400.0], Qi=[400.0, 400.0], R=[1 / 900, 1 / 900])
    return [ControllerSpec("lqr", lambda sc: anc.lqr_baseline(sc.model, **W),
                           {"method": "RK45", "rtol": 1e-6, "atol": 1e-8})]


def _compare(T=0.2, **kw):
    t = np.linspace(0.0, T, int(round(100 * T)) + 1)
    xd, xd_dot = anc.paper_reference(t)
    return run_comparison(paper_scenarios()[:1], kw.pop("specs", None) or _lqr_specs(), t,
                          np.vstack([xd, xd_dot]), [0.5, -0.5], **kw)


CASES = [
    case("run_sweep-max_wall_s-zero", lambda: _sweep(max_wall_s=0), VE,
         r"^max_wall_s: expected None or a finite number of seconds > 0; received 0$",
         "max_wall_s"),
    case("run_sweep-max_wall_s-negative", lambda: _sweep(max_wall_s=-1.5), VE,
         r"^max_wall_s: expected None or a finite number of seconds > 0; received -1.5$",
         "max_wall_s"),
    case("run_sweep-max_wall_s-nan", lambda: _sweep(max_wall_s=math.nan), VE,
         r"^max_wall_s: expected None or a finite number .*; received nan$", "max_wall_s"),
    case("run_sweep-max_wall_s-inf", lambda: _sweep(max_wall_s=math.inf), VE,
         r"^max_wall_s: expected None or a finite number .*; received inf$", "max_wall_s"),
    case("run_sweep-max_wall_s-string", lambda: _sweep(max_wall_s="10"), TE,
         r"^max_wall_s: expected None or a number of seconds > 0; received str '10'$",
         "max_wall_s"),
    case("run_sweep-max_wall_s-bool", lambda: _sweep(max_wall_s=True), TE,
         r"^max_wall_s: expected None or a number of seconds > 0; received bool True$",
         "max_wall_s"),
    case("paper_scenario-max_evaluations-zero",
         lambda: anc.paper_scenario(T=0.1, max_evaluations=0), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1; received int 0$",
         "max_evaluations"),
    case("paper_scenario-max_evaluations-float",
         lambda: anc.paper_scenario(T=0.1, max_evaluations=1e5), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1; received float",
         "max_evaluations"),
    case("paper_scenario-max_evaluations-word",
         lambda: anc.paper_scenario(T=0.1, max_evaluations="lots"), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1; received str 'lots'",
         "max_evaluations"),
    case("paper_scenario-T-string", lambda: anc.paper_scenario(T="10"), TE,
         r"^T: expected a number of seconds; received str '10'$", "T"),
    case("paper_scenario-dt-none", lambda: anc.paper_scenario(T=1.0, dt=None), TE,
         r"^dt: expected a number of seconds; received NoneType None$", "dt"),
    case("run_comparison-max_evaluations-negative", lambda: _compare(max_evaluations=-1), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1; received int -1$",
         "max_evaluations"),
    case("evaluation_budget-bool", lambda: evaluation_budget(1.0, True), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1; received bool True$",
         "max_evaluations"),
]


def test_the_table_is_distinct():
    ids = [p.id for p in CASES]
    assert len(ids) >= 10 and len(set(ids)) == len(ids)


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- a sweep survives hanging and dying runs -------------------------------------------

def _assert_healthy_rows(table, bad):
    for row in table:
        if row["x"] in bad:
            assert set(row) == {"x", "error"}, row
        else:
            assert row == {"x": row["x"], **healthy(row["x"])}, row


def test_a_hanging_and_a_killed_run_fail_alone_and_named():
    """The check of the issue: every healthy row comes back, the two failures named."""
    xs = [0, 1, 2, 4, 5, 7]
    t0 = time.monotonic()
    table = run_sweep(troubled, grid(x=xs), max_workers=2, max_wall_s=BUDGET_S)
    took = time.monotonic() - t0
    assert [r["x"] for r in table] == xs
    _assert_healthy_rows(table, {2, 5})
    hung, killed = table[2]["error"], table[4]["error"]
    assert hung.startswith("TimeoutError: the run went over its wall-time budget "
                           f"(max_wall_s = {BUDGET_S:g} s")
    assert "its worker process was killed" in hung
    assert killed.startswith("WorkerDiedError: the worker process running this run died: "
                             "it was killed by SIGKILL")
    assert sorted((f["index"], f["params"]["x"]) for f in table.failures) == [(2, 2), (4, 5)]
    assert took < BUDGET_S + 15.0
    assert not multiprocessing.active_children()


def test_a_busy_loop_and_an_exit_fail_alone_every_other_row_survives():
    xs = list(range(8))
    table = run_sweep(troubled, grid(x=xs), max_workers=2, max_wall_s=BUDGET_S)
    _assert_healthy_rows(table, {2, 3, 5, 6})
    errors = table.column("error")
    assert errors[3].startswith("TimeoutError:")
    assert errors[6].startswith("WorkerDiedError:") and "exited with code 1" in errors[6]
    assert sorted(f["index"] for f in table.failures) == [2, 3, 5, 6]
    assert np.isnan(table.column("y")[[2, 3, 5, 6]]).all()
    np.testing.assert_array_equal(table.column("y")[[0, 1, 4, 7]], [0.0, 10.0, 40.0, 70.0])
    assert not multiprocessing.active_children()


def test_errors_raise_stops_at_an_over_budget_run_and_leaves_no_process():
    t0 = time.monotonic()
    with pytest.raises(SweepError, match=r"run 1 of 2 failed with params \{'x': 1\}: "
                                         r"TimeoutError: the run went over") as info:
        run_sweep(sleeper, grid(x=[0, 1]), max_workers=2, max_wall_s=0.5, errors="raise")
    assert isinstance(info.value.__cause__, TimeoutError)
    assert time.monotonic() - t0 < 15.0
    assert not multiprocessing.active_children()


def test_errors_raise_on_a_dead_worker_names_it_and_keeps_the_finished_rows():
    with pytest.raises(SweepError, match=r"params \{'x': 1\}: WorkerDiedError") as info:
        run_sweep(killer, grid(x=[0, 1, 2]), max_workers=1, errors="raise")
    assert isinstance(info.value.__cause__, WorkerDiedError)
    assert "SIGKILL" in str(info.value.__cause__)
    # one worker: run 0 finished before run 1 killed it, and run 2 never started
    done = info.value.table
    assert [r["x"] for r in done] == [0, 1] and done[0] == {"x": 0, **healthy(0)}
    assert done[1]["error"].startswith("WorkerDiedError:") and done.failures[0]["index"] == 1
    back = pickle.loads(pickle.dumps(info.value))
    assert (back.index, back.params, back.table, str(back)) == (1, {"x": 1}, done,
                                                                 str(info.value))
    assert not multiprocessing.active_children()


def test_a_broken_user_process_pool_fails_only_the_culprit():
    xs = [0, 1, 2, 3]
    with cf.ProcessPoolExecutor(max_workers=2) as ex:
        table = run_sweep(killer, grid(x=xs), executor=ex)
    _assert_healthy_rows(table, {1})
    assert table[1]["error"].startswith("WorkerDiedError:") and "SIGKILL" in table[1]["error"]
    assert [f["index"] for f in table.failures] == [1]


def test_a_thread_executor_stops_waiting_for_an_over_budget_run():
    _RELEASE.clear()
    with cf.ThreadPoolExecutor(max_workers=2) as ex:
        t0 = time.monotonic()
        table = run_sweep(held, grid(x=[0, 1, 2]), executor=ex, max_wall_s=0.5)
        took = time.monotonic() - t0
        _RELEASE.set()                      # let the thread end before the pool shuts down
    assert took < 10.0
    _assert_healthy_rows(table, {1})
    assert table[1]["error"].startswith("TimeoutError: the run went over its wall-time budget")
    assert "stopped waiting for it" in table[1]["error"]


class _SilentExecutor(cf.Executor):
    """Futures that never report running (as Dask's): the clock starts at submission."""

    def __init__(self):
        self.threads = cf.ThreadPoolExecutor(max_workers=3)

    def submit(self, fn, *args, **kwargs):
        out = cf.Future()

        def relay(inner):
            out.set_result(inner.result())

        self.threads.submit(fn, *args, **kwargs).add_done_callback(relay)
        return out

    def shutdown(self, wait=True, **kw):
        self.threads.shutdown(wait=wait)


def test_an_executor_that_never_reports_running_has_the_budget_from_submission():
    _RELEASE.clear()
    ex = _SilentExecutor()
    try:
        table = run_sweep(held, grid(x=[0, 1, 2]), executor=ex, max_wall_s=0.5)
    finally:
        _RELEASE.set()
        ex.shutdown()
    _assert_healthy_rows(table, {1})
    assert table[1]["error"].startswith("TimeoutError:")


def test_serially_the_wall_budget_is_not_enforced_and_the_result_is_kept():
    table = run_sweep(slow, grid(x=[1, 2]), executor="serial", max_wall_s=0.1)
    _assert_healthy_rows(table, set())
    assert not table.failures


def test_an_unsendable_result_is_an_error_row_not_a_lost_sweep():
    table = run_sweep(unsendable, grid(x=[0, 1, 2]), max_workers=2, max_wall_s=BUDGET_S)
    _assert_healthy_rows(table, {1})
    assert "could not be sent back from its worker process" in table[1]["error"]
    assert not multiprocessing.active_children()


def test_progress_counts_failed_runs_and_a_table_with_failures_pickles():
    calls = []
    table = run_sweep(killer, grid(x=[0, 1, 2]), max_workers=2,
                      progress=lambda *a: calls.append(a[:2]))
    assert calls == [(1, 3), (2, 3), (3, 3)]
    back = pickle.loads(pickle.dumps(table))
    assert back == table and back.failures == table.failures
    err = pickle.loads(pickle.dumps(WorkerDiedError("gone")))
    assert isinstance(err, WorkerDiedError) and str(err) == "gone"


# -- the paper scenario's evaluation budget ------------------------------------------

def test_the_default_evaluation_budget_follows_its_rule():
    assert evaluation_budget(1.0) == MIN_EVALUATIONS
    assert evaluation_budget(60.0) == 60 * EVALUATIONS_PER_SECOND
    assert evaluation_budget(60.0, None) is None and evaluation_budget(1.0, 123) == 123


def test_a_diverging_paper_run_fails_on_its_budget_in_seconds():
    t0 = time.monotonic()
    with pytest.raises(anc.SimulationError, match=r"the budget of 100000 right-hand-side "
                                                  r"evaluations \(max_evaluations\) was spent"):
        anc.paper_scenario(T=2.0, G_scale=-1.0)
    assert time.monotonic() - t0 < 20.0
    # in a sweep it is an error row, and the healthy run beside it is unaffected
    table = run_sweep(anc.paper_scenario, [{"T": 1.0, "G_scale": -1.0}, {"T": 1.0}],
                      executor="serial")
    assert table[0]["error"].startswith("SimulationError: the budget of")
    m = table[1]
    assert 50 * m["rhs_evaluations"] < evaluation_budget(1.0)   # the documented headroom
    assert m["rms_error"] > 0 and "error" not in m


def test_a_small_explicit_budget_is_obeyed():
    with pytest.raises(anc.SimulationError, match=r"budget of 50 right-hand-side"):
        anc.paper_scenario(T=1.0, max_evaluations=50)


# -- run_comparison keeps every finished run -----------------------------------------

def _raises_type_error(sc):
    raise TypeError("no such gain 'kp'")


def test_a_failing_build_is_a_record_and_the_other_runs_survive():
    specs = _lqr_specs() + [ControllerSpec("broken", _raises_type_error),
                            ControllerSpec("none", lambda sc: None)] + \
        [ControllerSpec("lqr-again", _lqr_specs()[0].build, _lqr_specs()[0].solver)]
    table = _compare(specs=specs)
    assert [r["controller"] for r in table] == ["lqr", "broken", "none", "lqr-again"]
    assert [r["success"] for r in table] == [True, False, False, True]
    broken = table[1]["message"]
    assert broken == ("TypeError: no such gain 'kp' (while building controller 'broken' for "
                      "scenario 'truth-known')")
    assert "while building controller 'none' for scenario 'truth-known'" in table[2]["message"]
    assert "_raises_type_error" in table[1]["_traceback"]
    assert table[0]["rms_error_last_third"] > 0 and table[3]["rms_error_last_third"] > 0
    # the exports and the verdict work with failed records
    clean = _export(table)
    md = clean.to_markdown()
    assert "- broken / truth-known failed: TypeError: no such gain 'kp'" in md
    assert "_traceback" not in clean.to_json()
    assert len(clean.to_csv().splitlines()) == 5
    lines = verdict(clean, subject="broken")
    assert lines == ["- truth-known: broken has no successful run"]
    assert "lqr" in verdict(clean, subject="lqr")[0]


def test_a_run_over_its_evaluation_budget_is_a_record():
    table = _compare(max_evaluations=20)
    (rec,) = table
    assert not rec["success"]
    assert rec["message"].startswith("SimulationError: the budget of 20 right-hand-side")
    assert rec["message"].endswith("(while running controller 'lqr' on scenario "
                                   "'truth-known')")
    assert "rms_error" not in rec and rec["wall_time_s"] >= 0


def test_the_progress_line_of_a_failed_run_says_why():
    lines = []
    _compare(specs=[ControllerSpec("broken", _raises_type_error)], progress=lines.append)
    (line,) = lines
    assert "broken: FAILED: TypeError: no such gain 'kp'" in line
