"""The sweep runner: grids, executors, ordering, errors, progress, exports, Dask."""

import csv
import io
import json
import logging
import math
import multiprocessing
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
from distributed import Client, LocalCluster

from adaptive_nn_control import paper_scenario
from adaptive_nn_control.sim.sweep import SweepError, SweepTable, grid, run_sweep


# -- scenarios: module-level, so process pools can pickle them ------------------

def noisy_scenario(seed, scale=1.0):
    """Cheap, pure, and sensitive to every bit of its floating-point work."""
    rng = np.random.default_rng(seed)
    v = scale * rng.standard_normal(2000)
    return {"mean": float(np.mean(v)), "energy": float(np.sum(np.sin(v) ** 2)),
            "peak": float(np.max(np.abs(v))), "count": int(np.sum(v > 0))}


def sleepy_scenario(index, total):
    """Finishes later the smaller its index; returns when it finished (not pure, on purpose)."""
    time.sleep(0.1 * (total - index))
    return {"finished": time.monotonic()}


def failing_scenario(x):
    if x == 2:
        raise ValueError(f"x = {x} is bad")
    return {"y": 10.0 * x}


class _Unpicklable(Exception):
    def __init__(self, a, b):            # pickle cannot rebuild it from args
        super().__init__(f"{a}-{b}")


def unpicklable_error_scenario(x):
    raise _Unpicklable(x, "oops")


def not_a_mapping_scenario(x):
    return [x]


def clashing_scenario(x):
    return {"x": 1.0}


# -- grid -----------------------------------------------------------------------

def test_grid_is_the_cartesian_product_first_axis_slowest():
    g = grid(a=[1, 2], b=(10, 20, 30))
    assert g == [{"a": 1, "b": 10}, {"a": 1, "b": 20}, {"a": 1, "b": 30},
                 {"a": 2, "b": 10}, {"a": 2, "b": 20}, {"a": 2, "b": 30}]
    assert grid(b=(10, 20), a=[1])[1] == {"b": 20, "a": 1}
    g = grid(eps=np.array([0.5, 1.0]), seed=range(2))
    assert g[2] == {"eps": 1.0, "seed": 0} and type(g[2]["eps"]) is float


@pytest.mark.parametrize("axis, exc, match", [
    (0.5, TypeError, r"nsmc_eps: expected a non-empty sequence .* received float 0.5"),
    ([], ValueError, r"nsmc_eps: expected a non-empty sequence of values; received an empty list"),
    ("RK45", TypeError, r"nsmc_eps: expected a non-empty sequence .* received str 'RK45'"),
    ({0.1, 0.2}, TypeError, r"nsmc_eps: expected a non-empty sequence .* received set"),
    (np.zeros((2, 2)), ValueError, r"nsmc_eps: expected a 1-D array .* shape \(2, 2\)"),
])
def test_grid_rejects_bad_axes_naming_them(axis, exc, match):
    with pytest.raises(exc, match=match):
        grid(seed=[0, 1], nsmc_eps=axis)


def test_grid_needs_an_axis():
    with pytest.raises(ValueError, match="grid: expected at least one axis"):
        grid()


# -- run_sweep: argument checks --------------------------------------------------

@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(scenario=42, param_sets=[{}]), TypeError, r"scenario: expected a callable"),
    (dict(param_sets={"seed": [1, 2]}), TypeError, r"param_sets: .* single dict .* grid"),
    (dict(param_sets=[]), ValueError, r"param_sets: expected at least one parameter set"),
    (dict(param_sets=[{"seed": 1}, 3]), TypeError, r"param_sets\[1\]: expected a dict"),
    (dict(param_sets=[{1: 2}]), TypeError, r"param_sets\[0\]: expected string keys"),
    (dict(param_sets=[{"error": 2}]), ValueError, r"param_sets\[0\]: the name 'error' is reserved"),
    (dict(errors="ignore"), ValueError, r"errors: expected 'record' or 'raise'"),
    (dict(executor="threads"), TypeError, r"executor: expected None .* received str"),
    (dict(executor=4), TypeError, r"executor: expected None .* received int"),
    (dict(executor="serial", max_workers=2), ValueError, r"max_workers: only used"),
    (dict(max_workers=0), ValueError, r"max_workers: expected an integer >= 1"),
    (dict(progress="yes"), TypeError, r"progress: expected None, True, False or a callable"),
    (dict(scenario=lambda seed: {"a": 1.0}), TypeError,
     r"scenario: a process pool needs a picklable, module-level function"),
])
def test_run_sweep_rejects_bad_arguments_naming_them(kwargs, exc, match):
    args = dict(scenario=noisy_scenario, param_sets=[{"seed": 1}])
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        run_sweep(args.pop("scenario"), args.pop("param_sets"), **args)


# -- the same table, whatever runs it -------------------------------------------

def test_serial_process_pool_and_threads_give_bit_identical_tables():
    sets = grid(seed=[3, 1, 4, 1, 5], scale=[0.5, 2.0])
    serial = run_sweep(noisy_scenario, sets, executor="serial")
    pool = run_sweep(noisy_scenario, sets, max_workers=2)
    with ThreadPoolExecutor(max_workers=3) as ex:
        threads = run_sweep(noisy_scenario, sets, executor=ex)
    with ProcessPoolExecutor(max_workers=2) as ex:
        own_pool = run_sweep(noisy_scenario, sets, executor=ex)
        again = run_sweep(noisy_scenario, sets, executor=ex)     # the executor is left usable
    for other in (pool, threads, own_pool, again):
        assert other == serial
        for name in ("mean", "energy", "peak"):
            assert other.column(name).tobytes() == serial.column(name).tobytes()
    assert serial.columns == ["seed", "scale", "mean", "energy", "peak", "count"]
    assert [r["seed"] for r in serial] == [p["seed"] for p in sets]
    assert serial.failures == [] and len(serial) == 10
    assert not multiprocessing.active_children()       # the default pool was shut down


def test_paper_scenario_is_identical_serially_and_on_the_process_pool():
    sets = [{"T": 1.5, "nsmc_eps": 0.5},
            {"T": 1.5, "nsmc_eps": 1.0, "seed": 7, "x0_spread": 0.2, "plant_spread": 0.05}]
    serial = run_sweep(paper_scenario, sets, executor="serial")
    pool = run_sweep(paper_scenario, sets)
    assert pool == serial and not serial.failures
    m = serial[0]
    assert {"rms_error_last_third", "peak_error", "rhs_evaluations", "max_abs_u"} <= set(m)
    assert 0 < m["rms_error_last_third"] < m["peak_error"] and m["rhs_evaluations"] > 0
    assert serial[0]["rms_error"] != serial[1]["rms_error"]
    assert not multiprocessing.active_children()


# -- ordering ---------------------------------------------------------------------

def test_rows_follow_the_input_order_not_the_completion_order():
    n = 5
    sets = [{"index": i, "total": n} for i in range(n)]
    with ThreadPoolExecutor(max_workers=n) as ex:
        table = run_sweep(sleepy_scenario, sets, executor=ex)
    assert table.column("index").tolist() == list(range(n))
    finished = table.column("finished")
    assert np.all(np.diff(finished) < 0)       # the last one in finished first


# -- errors -----------------------------------------------------------------------

@pytest.mark.parametrize("executor", ["serial", None])
def test_errors_record_puts_the_message_in_the_row(executor):
    table = run_sweep(failing_scenario, grid(x=[1, 2, 3]), executor=executor)
    assert table.columns == ["x", "y", "error"]
    assert table[1] == {"x": 2, "error": "ValueError: x = 2 is bad"}
    assert table[0] == {"x": 1, "y": 10.0} and table[2] == {"x": 3, "y": 30.0}
    y = table.column("y")
    assert y[0] == 10.0 and math.isnan(y[1]) and y[2] == 30.0
    assert table.column("error").tolist() == [None, "ValueError: x = 2 is bad", None]
    (f,) = table.failures
    assert f["index"] == 1 and f["params"] == {"x": 2}
    assert f["error"] == "ValueError: x = 2 is bad"
    assert "failing_scenario" in f["traceback"] and "ValueError" in f["traceback"]
    assert "failed" in repr(table)


@pytest.mark.parametrize("executor", ["serial", None])
def test_errors_raise_names_the_param_set(executor):
    with pytest.raises(SweepError, match=r"run 1 of 3 failed with params \{'x': 2\}: "
                                         r"ValueError: x = 2 is bad") as info:
        run_sweep(failing_scenario, grid(x=[1, 2, 3]), executor=executor, errors="raise")
    assert isinstance(info.value.__cause__, ValueError)
    # the traceback shows where the scenario failed, even in a worker process
    assert "in failing_scenario" in "".join(traceback.format_exception(info.value))
    assert info.value.index == 1 and info.value.params == {"x": 2}
    assert "failing_scenario" in info.value.worker_traceback
    assert not multiprocessing.active_children()


def test_bad_scenario_results_and_unpicklable_errors_are_recorded():
    table = run_sweep(not_a_mapping_scenario, [{"x": 1}], executor="serial")
    assert "expected it to return a mapping" in table[0]["error"]
    table = run_sweep(clashing_scenario, [{"x": 1}], executor="serial")
    assert "collide with parameter names" in table[0]["error"]
    table = run_sweep(unpicklable_error_scenario, [{"x": 1}], max_workers=1)
    assert table[0]["error"] == "_Unpicklable: 1-oops"
    with pytest.raises(SweepError, match="_Unpicklable: 1-oops") as info:
        run_sweep(unpicklable_error_scenario, [{"x": 1}], max_workers=1, errors="raise")
    assert info.value.__cause__ is None


def test_a_bad_paper_run_is_an_error_row():
    table = run_sweep(paper_scenario, [{"T": 1.0, "nsmc_eps": -1.0}], executor="serial")
    assert table[0]["error"].startswith("ValueError: params['nsmc_eps']: expected values > 0")
    with pytest.raises(TypeError, match=r"paper_scenario: unknown parameters \['nsmc_epsilon'\]"):
        paper_scenario(T=0.1, nsmc_epsilon=0.3)


# -- progress ---------------------------------------------------------------------

@pytest.mark.parametrize("executor", ["serial", None, "threads"])
def test_progress_callable_sees_every_run(executor):
    calls = []
    sets = grid(seed=range(6))
    if executor == "threads":
        with ThreadPoolExecutor(2) as ex:
            run_sweep(noisy_scenario, sets, executor=ex, progress=lambda *a: calls.append(a))
    else:
        run_sweep(noisy_scenario, sets, executor=executor, progress=lambda *a: calls.append(a))
    assert [c[0] for c in calls] == [1, 2, 3, 4, 5, 6]
    assert all(c[1] == 6 for c in calls)
    elapsed = [c[2] for c in calls]
    assert elapsed == sorted(elapsed) and elapsed[0] >= 0


def test_progress_line_on_stderr(capsys):
    run_sweep(failing_scenario, grid(x=[1, 2, 3]), executor="serial", progress=True)
    err = capsys.readouterr().err
    assert err.splitlines()[-1].startswith("sweep: 3/3 runs done (1 failed), ")
    assert "elapsed" in err
    for progress in (False, None):      # None: stderr is not a terminal here
        run_sweep(noisy_scenario, grid(seed=[1, 2]), executor="serial", progress=progress)
        assert capsys.readouterr().err == ""


# -- the table --------------------------------------------------------------------

def test_table_exports_round_trip(tmp_path):
    table = run_sweep(failing_scenario, grid(x=[1, 2, 3]), executor="serial")
    md = table.to_markdown()
    assert md.splitlines()[:2] == ["| x | y | error |", "|---|---|---|"]
    assert "| 2 |  | ValueError: x = 2 is bad |" in md
    text = table.to_csv(tmp_path / "t.csv")
    assert (tmp_path / "t.csv").read_text() == text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert rows[0] == {"x": "1", "y": "10.0", "error": ""}
    table.to_json(tmp_path / "t.json")
    back = json.loads((tmp_path / "t.json").read_text())
    assert back == table.rows

    noisy = run_sweep(noisy_scenario, grid(seed=[1, 2]), executor="serial")
    back = list(csv.DictReader(io.StringIO(noisy.to_csv())))
    assert [float(r["energy"]) for r in back] == noisy.column("energy").tolist()
    assert json.loads(noisy.to_json()) == noisy.rows
    inf = SweepTable([{"a": np.float64(math.inf), "b": np.arange(2)}])
    assert json.loads(inf.to_json()) == [{"a": None, "b": [0, 1]}]
    with pytest.raises(KeyError, match=r"no column 'z'; columns: \['seed'"):
        noisy.column("z")
    assert noisy != table and noisy == SweepTable(noisy.rows)
    assert SweepTable([{"a": math.nan}]) == SweepTable([{"a": float("nan")}])


# -- paper scenario -----------------------------------------------------------------

def test_paper_scenario_seed_drives_the_randomness_and_nothing_else():
    a = paper_scenario(T=0.5, seed=1, x0_spread=0.3)
    b = paper_scenario(T=0.5, seed=1, x0_spread=0.3)
    c = paper_scenario(T=0.5, seed=2, x0_spread=0.3)
    assert a == b and a != c
    # without randomness the seed is irrelevant, and G_scale changes the truth plant
    assert paper_scenario(T=0.5, seed=1) == paper_scenario(T=0.5, seed=2)
    assert paper_scenario(T=0.5, G_scale=0.7) != paper_scenario(T=0.5)
    with pytest.raises(ValueError, match=r"G_scale: expected a finite number or a 2 x 2 array"):
        paper_scenario(T=0.5, G_scale=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"T: expected a final time > 0; received -1"):
        paper_scenario(T=-1)


# -- Dask ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dask_client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def test_dask_executor_gives_the_serial_table(dask_client):
    sets = grid(seed=[3, 1, 4, 1, 5], scale=[0.5, 2.0])
    calls = []
    table = run_sweep(noisy_scenario, sets, executor=dask_client.get_executor(),
                      progress=lambda *a: calls.append(a[0]))
    assert table == run_sweep(noisy_scenario, sets, executor="serial")
    assert calls == list(range(1, 11))
    failed = run_sweep(failing_scenario, grid(x=[1, 2]), executor=dask_client.get_executor())
    assert failed[1]["error"] == "ValueError: x = 2 is bad"


@pytest.mark.slow
def test_dask_runs_the_paper_scenario():
    # a cluster of worker processes, as on a real cluster
    sets = [{"T": 1.0, "nsmc_eps": 0.5}, {"T": 1.0, "seed": 2, "x0_spread": 0.2}]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        table = run_sweep(paper_scenario, sets, executor=client.get_executor())
    assert table == run_sweep(paper_scenario, sets, executor="serial")
    assert not table.failures
