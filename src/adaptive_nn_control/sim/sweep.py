"""Parameter sweeps and Monte Carlo runs: one scenario, many parameter sets, one table.

A *scenario* is a top-level function ``scenario(**params) -> {metric: value}``
that builds a closed loop from its keyword arguments, simulates it and
returns its metrics. :func:`run_sweep` calls it once per parameter set, on
any :class:`concurrent.futures.Executor`, and collects the results into a
:class:`SweepTable` ordered as the parameter sets, whatever the order in
which the runs finished. :func:`grid` makes the cartesian product of named
axes, and :func:`paper_scenario` is a ready-made scenario for the paper's
example.

>>> def scenario(a, b):
...     return {"sum": a + b, "product": a * b}
>>> table = run_sweep(scenario, grid(a=[1, 2], b=[10, 20]), executor="serial")
>>> table.columns
['a', 'b', 'sum', 'product']
>>> table.column("product").tolist()
[10, 20, 20, 40]

Executors
---------
- ``executor=None`` (default): ``max_workers`` worker processes of the
  sweep's own (default ``os.cpu_count()``, at most one per run), each
  holding one run at a time, started for the sweep and stopped afterwards.
  The scenario and each parameter set are sent to the workers by pickle,
  so the scenario must be a module-level function (not a lambda or a
  closure) and the parameters plain values. With the ``fork`` start method
  (the default on Linux up to Python 3.13) the workers inherit the imported
  modules; with ``spawn`` or ``forkserver`` each worker imports the
  scenario's module once (about 2 s for this package), so the workers pay
  off on sweeps of several seconds.
- ``executor="serial"``: one run after another in this process, no pickling.
  For debugging (breakpoints and tracebacks work as usual) and for timing
  the sequential baseline.
- any :class:`concurrent.futures.Executor` (a ``ThreadPoolExecutor``, your
  own ``ProcessPoolExecutor``, Dask's ``client.get_executor()``) is used as
  it is and left running.

Failures and budgets
--------------------
A failed run is a row with its parameters and an ``error`` column, and an
entry of :attr:`SweepTable.failures`; every other row keeps its result,
whatever happened to that run:

- the scenario raised: ``"ValueError: ..."``, with the worker's traceback;
- it went over the wall-time budget ``max_wall_s``: ``"TimeoutError: ..."``;
  with the default workers its worker process is killed (a hung run, a
  loop that never ends, a simulation that crawls), elsewhere the sweep
  stops waiting for it (see :func:`run_sweep`);
- its worker process died (``os._exit``, a signal, a segfault in compiled
  code): ``"WorkerDiedError: ... killed by SIGKILL"``, for that run alone;
  the default workers replace the dead one, and a user's process pool that
  breaks has the runs it lost run again on the sweep's own workers.

``errors="raise"`` turns the first failure into a :class:`SweepError`
instead. A budget of right-hand-side evaluations belongs to the scenario:
:func:`~adaptive_nn_control.paper_scenario` has one by default, and it is
the only budget a serial run obeys.

Running a sweep on a Dask cluster needs the optional ``dask`` extra
(``pip install adaptive-nn-control[dask]``, which installs ``distributed``).
``client.get_executor()`` is a :class:`concurrent.futures.Executor`, so the
same call runs on a local cluster or a remote one::

    from distributed import Client, LocalCluster
    from adaptive_nn_control import paper_scenario
    from adaptive_nn_control.sim.sweep import grid, run_sweep

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        table = run_sweep(paper_scenario, grid(nsmc_eps=[0.2, 0.5]),
                          executor=client.get_executor())

Dask's submit is ``pure`` by default: two identical parameter sets share one
task (and one result), which is right for a pure scenario. On a cluster the
workers must be able to import ``adaptive_nn_control`` (and your scenario's
module, unless it is defined in the script that runs the sweep).

Purity
------
Each row must be a pure function of its parameter set: the same parameters
give the same metrics, bit for bit, serially, in threads, in processes or on
a cluster, in any order. So a scenario must not use global random state,
wall-clock time or anything left over from a previous run. Pass randomness
in as a parameter, a seed, and make the generator inside the scenario::

    def my_scenario(seed, noise=0.1):
        rng = np.random.default_rng(seed)      # never np.random.seed / np.random.rand
        ...

and sweep the seed like any other axis: ``grid(nsmc_eps=[0.2, 0.5], seed=range(20))``
gives 20 Monte Carlo runs per eps (distinct seeds give independent streams).
The table holds no timings for the same reason; :attr:`SweepTable.elapsed_s`
records the wall time of the whole sweep.

Progress
--------
``progress=True`` writes one updating line to stderr,
``sweep: 5/8 runs done, 12.3 s elapsed, ~7 s left``; ``progress=None`` (the
default) does the same when stderr is a terminal and the sweep has been
running for more than 2 s; ``progress=False`` is silent; a callable is called
as ``progress(done, total, elapsed_s)`` after each run.
"""

from ._pool import WorkerDiedError
from ._sweep_errors import SweepError
from ._sweep_params import grid
from ._sweep_progress import AUTO_PROGRESS_AFTER_S  # noqa: F401 - public constant
from ._sweep_run import run_sweep
from ._table import SweepTable

__all__ = ["SweepError", "SweepTable", "WorkerDiedError", "grid", "run_sweep"]
