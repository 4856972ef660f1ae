"""Benchmark: ``python -m adaptive_nn_control bench [--json FILE] [--quick]``.

Prints, and writes as JSON, the figures that decide how fast the method
runs, all measured in one run on this machine (medians of repeats):

- ``rhs_us``: microseconds per closed-loop right-hand side of the paper's
  example: through ``ct.interconnect``; fused (:func:`fused_closed_loop`);
  compiled (the engine's loop); a plain hand-written numpy version of the
  same closed loop; python-control's own cost of the same interconnection
  with trivial blocks; and scipy's ``solve_ivp`` floor (a trivial
  right-hand side of the same size);
- ``paper_run``: the 60 s paper run on every path (``ct.input_output_response``
  on the interconnection and on the fused loop, the compiled engine on
  both), with wall time, evaluations, microseconds per evaluation and the
  ratio of each to the fused python-control path;
- ``startup``: the engine's cold compile (a new process, an empty cache)
  and a second process's time to its first result (the cache on disk);
- ``solvers``: evaluations and accuracy of candidate solver settings
  against a tight reference (how :data:`DEFAULT_SOLVER` was chosen), on the
  compiled engine;
- ``scaling``: cost per evaluation for n in {1, 2, 4, 8} and k in
  {32, 128, 512} basis functions per network, with the fitted exponent;
- ``memory``: peak Python allocations of a run, and the process's peak RSS;
- ``sweep``: a Monte Carlo sweep of the paper's example (seeded
  perturbations of x0 and of the plant), one run after another and on the
  default process pool, with a check that the two tables are identical.

The benchmark measures; it asserts nothing. Timed tests are flaky on shared
machines, so targets are checked by reading these figures.
"""

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc

import control as ct
import numpy as np
import scipy
from numba import njit
from scipy.integrate import solve_ivp

from .._numba import as_struct
from ..sim.loop import rhs as loop_rhs
from . import readme as _readme
from .output import atomic_write_text, check_output_file

__all__ = ["run_benchmark", "main", "performance_table", "update_readme"]

#: The committed figures (``make bench`` writes the first; the second is the
#: same command run on the code before the compiled kernel, commit 259fde0).
RESULTS_NOW = "docs/results/bench.json"
RESULTS_BEFORE = "docs/results/bench_before.json"


def _median_us(fun, number, repeat):
    """Median over ``repeat`` batches of ``number`` calls, in microseconds per call.

    ``fun(i)`` gets the call's index, to vary the time argument so that no
    two evaluations are the same.
    """
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for i in range(number):
            fun(i)
        times.append((time.perf_counter() - t0) / number * 1e6)
    return float(np.median(times))


def _times(t, number):
    return t + 1e-9 * np.arange(number)


def _representative_point(ex, t_end=5.0):
    """A closed-loop state after ``t_end`` s of learning, and the inputs there."""
    from ..sim.simulate import simulate
    k = int(np.searchsorted(ex.timepts, t_end))
    resp, _ = simulate(ex.clsys, ex.timepts[:k + 1], ex.inputs[:, :k + 1], ex.X0,
                       solver=ex.solver)
    return (float(ex.timepts[k]), np.array(resp.states[:, -1], dtype=float),
            np.array(ex.inputs[:, k], dtype=float))


def _trivial_interconnect(clsys):
    """python-control's interconnection cost alone: same block sizes, trivial callbacks."""
    plant, ctrl = clsys.syslist
    p = ct.nlsys(lambda t, x, u, params: -x, None, inputs=plant.input_labels,
                 outputs=plant.output_labels, states=plant.nstates, name="p")
    c = ct.nlsys(lambda t, x, u, params: -x,
                 lambda t, x, u, params: x[:ctrl.noutputs],
                 inputs=ctrl.input_labels, outputs=ctrl.output_labels,
                 states=ctrl.nstates, name="c")
    return ct.interconnect([p, c], inplist=clsys.input_labels, inputs=clsys.input_labels,
                           outlist=list(plant.output_labels), outputs=list(plant.output_labels),
                           check_unused=False)


def numpy_closed_loop(ex):
    """The paper's closed loop written by hand with numpy: ``rhs(t, X, U)``.

    What a user would write without the package's kernel: every network's
    features from its basis, the sums (7), the clipped G_hat, the solve of
    (19)-(20), the sliding term of :func:`~adaptive_nn_control.sliding_control`,
    and the updates (27)-(28), array by array. It is the yardstick of the
    ``rhs_us`` figures (and equals the kernel, which tests check elsewhere).
    """
    from ..law.gains import sliding_control
    ctrl, plant = ex.ctrl, ex.plant
    law = ctrl.law
    P = law.parse_params(ctrl.params)
    n = law.n
    nets = [(d["network"].basis, list(d["inputs"]), d["row"], d["channel"], d["theta"])
            for d in law.networks]
    rate = P["rate_theta"]

    def rhs(t, X, U):
        x, xc = X[:n], X[n:]
        xd, xd_dot = U[:n], U[n:]
        theta = xc[law.sl_theta]
        psi = xc[law.sl_psi].reshape(n, n + 1)
        f_hat, G_hat = np.zeros(n), np.zeros((n, n))
        xis = []
        for basis, inputs, j, m, sl in nets:
            xi = basis._evaluate_point(x[inputs])
            xis.append(xi)
            if m == 0:
                f_hat[j] += theta[sl] @ xi
            else:
                G_hat[j, m - 1] += theta[sl] @ xi
        G_hat = np.clip(G_hat, law.G_lower, law.G_upper)
        e = x - xd
        s = e + P["c"] * xc[law.sl_eta]
        u = np.linalg.solve(G_hat, xd_dot - f_hat - P["c"] * e - P["k"] * s)
        q = np.concatenate([[1.0], u])
        u_s = sliding_control(s, q, psi, P["eps"], law.Minv, law.pairing, law.diag_sign)
        sq = np.outer(s, q)
        dtheta = np.concatenate([xi * sq[j, m] for (_, _, j, m, _), xi in zip(nets, xis)])
        dtheta = rate * (dtheta - P["sigma_theta"] * (theta - law.theta0))
        dpsi = P["gamma_psi"] * (sq * np.tanh(sq / P["eps"]) - P["sigma"] * (psi - P["psi0"]))
        dx = plant.f(t, x, {}) + plant.G(t, x, {}) @ (u + u_s)
        return np.concatenate([dx, e, dtheta, dpsi.ravel()])

    return rhs


def _floor_us(nstates, solver, repeat):
    """solve_ivp's own cost per evaluation with a trivial right-hand side."""
    count = [0]

    def rhs(t, y):
        count[0] += 1
        return -y

    kw = {k: v for k, v in solver.items() if k != "method"}
    out = []
    for _ in range(repeat):
        count[0] = 0
        t0 = time.perf_counter()
        solve_ivp(rhs, (0.0, 400.0), np.ones(nstates), method=solver.get("method", "RK45"),
                  **kw)
        out.append((time.perf_counter() - t0) / count[0] * 1e6)
    return float(np.median(out))


def _compiled_rhs_us(sys, t, X, U, number, repeat):
    """The engine's right-hand side, called from compiled code: us per evaluation."""
    from ..sim import engine, loop
    p = engine.plan(sys)
    law = p.ctrl.law
    Pk = law.parse_params(p.ctrl.params)["kernel"]
    L = engine.make_loop(p, np.array([0.0, 1e9]), np.repeat(U[:, None], 2, axis=1))
    W = loop.loop_work(L, law.feature_map, law.spec)
    records = [as_struct(r) for r in (L, law.feature_map, law.spec, Pk)]
    return _timed_loop(_loop_calls, (*records, p.compiled.callback, W, t, X), number * 10,
                       repeat)


@njit
def _loop_calls(L, F, S, P, fn, W, t, X, N):
    """N evaluations of the loop, as the engine makes them."""
    dX = np.empty(X.shape[0])
    for i in range(N):
        loop_rhs(L, F, S, P, fn, W, t + 1e-9 * i, X, dX)


def _timed_loop(fn, args, number, repeat):
    fn(*args, 2)
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args, number)
        out.append((time.perf_counter() - t0) / number * 1e6)
    return float(np.median(out))


def _rhs_section(ex, number, repeat, echo):
    from ..sim.fused import fused_closed_loop
    t, x, u = _representative_point(ex, t_end=min(5.0, float(ex.timepts[-1]) / 2))
    fused = fused_closed_loop(ex.plant, ex.ctrl)
    ex.clsys._update_params({})
    fused._update_params({})
    trivial = _trivial_interconnect(ex.clsys)
    trivial._update_params({})
    by_hand = numpy_closed_loop(ex)
    ts = _times(t, number)
    floor = _floor_us(ex.clsys.nstates, ex.solver, repeat)
    rhs = {"interconnect_us": _median_us(lambda i: ex.clsys._rhs(ts[i], x, u), number, repeat),
           "fused_us": _median_us(lambda i: fused._rhs(ts[i], x, u), number, repeat),
           "compiled_us": _compiled_rhs_us(ex.clsys, t, x, u, number, repeat),
           "numpy_by_hand_us": _median_us(lambda i: by_hand(ts[i], x, u), number, repeat),
           "interconnect_trivial_blocks_us":
               _median_us(lambda i: trivial._rhs(ts[i], x, u), number, repeat),
           "solve_ivp_floor_us": floor, "solve_ivp_floor_method": ex.solver["method"],
           "nstates": ex.clsys.nstates}
    rhs["interconnect_over_numpy"] = rhs["interconnect_us"] / rhs["numpy_by_hand_us"]
    rhs["fused_over_floor"] = rhs["fused_us"] / floor
    echo(f"right-hand side (paper example, {rhs['nstates']} states), median us/eval:")
    echo(f"  through ct.interconnect         {rhs['interconnect_us']:9.1f}   "
         f"({rhs['interconnect_over_numpy']:.2f}x the numpy version)")
    echo(f"  fused_closed_loop               {rhs['fused_us']:9.1f}   "
         f"({rhs['fused_over_floor']:.2f}x the solve_ivp floor)")
    echo(f"  compiled engine's loop          {rhs['compiled_us']:9.2f}")
    echo(f"  plain numpy, written by hand    {rhs['numpy_by_hand_us']:9.1f}")
    echo(f"  ct.interconnect, trivial blocks {rhs['interconnect_trivial_blocks_us']:9.1f}   "
         "(python-control's own cost)")
    echo(f"  solve_ivp floor (trivial rhs)   {floor:9.1f}   ({ex.solver['method']})")
    return rhs


def _paper_runs(T, sliding, echo):
    """The paper run on every path; rows with wall time and evaluations."""
    from ..sim.fused import fused_closed_loop
    from ..sim.simulate import simulate
    from ..studies.paper import paper_example
    ex = paper_example(T=T, sliding=sliding)
    fused = fused_closed_loop(ex.plant, ex.ctrl)
    rows = []
    for label, sys_, eng in (("ct.input_output_response, ct.interconnect", ex.clsys,
                              "python-control"),
                             ("ct.input_output_response, fused_closed_loop", fused,
                              "python-control"),
                             ("compiled engine, ct.interconnect", ex.clsys, "compiled"),
                             ("compiled engine, fused_closed_loop", fused, "compiled")):
        simulate(sys_, ex.timepts[:3], ex.inputs[:, :3], ex.X0, engine=eng)   # warm up
        walls = []
        for _ in range(1 if eng == "python-control" else 5):
            resp, info = simulate(sys_, ex.timepts, ex.inputs, ex.X0, solver=ex.solver,
                                  engine=eng)
            walls.append(info["wall_time_s"])
        e = resp.states[:2] - ex.inputs[:2]
        third = ex.timepts >= 2 * T / 3
        rows.append({"path": label, "engine": eng, "sliding": sliding, "T": T,
                     "wall_time_s": float(min(walls)),
                     "rhs_evaluations": info["rhs_evaluations"],
                     "evals_per_sim_second": info["rhs_evaluations"] / T,
                     "us_per_evaluation": float(min(walls)) / info["rhs_evaluations"] * 1e6,
                     "rms_error_last_third":
                         float(np.sqrt(np.mean(np.sum(e[:, third] ** 2, 0))))})
    ref = rows[1]["wall_time_s"]
    for r in rows:
        r["speedup_over_fused_python_control"] = ref / r["wall_time_s"]
    echo(f"\npaper run, T = {T:g} s, {sliding} sliding term, solver {ex.solver} "
         "(compiled: best of 5):")
    echo("  path                                           wall s   evals  us/eval  "
         "x fused-pc  rms(last third)")
    for r in rows:
        echo(f"  {r['path']:45s} {r['wall_time_s']:7.3f}  {r['rhs_evaluations']:6d}  "
             f"{r['us_per_evaluation']:7.2f}  {r['speedup_over_fused_python_control']:9.1f}"
             f"  {r['rms_error_last_third']:.4g}")
    return rows


def _sampled_run(T, Ts, echo):
    """The paper's example sampled at ``Ts``, on python-control and on the compiled engine."""
    from ..sim.simulate import simulate
    from ..studies.paper import paper_example
    ex = paper_example(T=T, Ts=Ts)
    out = {"T": T, "Ts": Ts, "samples": int(ex.timepts.size)}
    states = {}
    for eng in ("python-control", "compiled"):
        simulate(ex.clsys, ex.timepts[:3], ex.inputs[:, :3], ex.X0, engine=eng)   # warm up
        walls = []
        for _ in range(1 if eng == "python-control" else 5):
            resp, info = simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine=eng)
            walls.append(info["wall_time_s"])
        out[f"{eng}_s"] = float(min(walls))
        states[eng] = np.asarray(resp.states)
    out["speedup"] = out["python-control_s"] / out["compiled_s"]
    out["max_state_difference"] = float(np.abs(states["compiled"]
                                               - states["python-control"]).max())
    echo(f"\nsampled-data paper run, T = {T:g} s at Ts = {1e3 * Ts:g} ms ({out['samples']} "
         f"samples): python-control {out['python-control_s']:.2f} s, compiled "
         f"{out['compiled_s']:.4f} s (best of 5), x{out['speedup']:.0f}; largest state "
         f"difference {out['max_state_difference']:.2g}")
    return out


_STARTUP_SCRIPT = """
import time
t0 = time.perf_counter()
import adaptive_nn_control as anc
t1 = time.perf_counter()
ex = anc.paper_example(T=60.0)
resp, info = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, engine="compiled")
print(time.perf_counter() - t1, time.perf_counter() - t0)
"""

#: A user's own 2-DOF mechanical plant from numpy functions (compiled when first used).
_USER_PLANT_SCRIPT = """
import time
import numpy as np
import adaptive_nn_control as anc

def f(x):
    q, w = x[:2], x[2:]
    return np.array([-np.sin(q[0]) - 0.1 * w[0] + 0.2 * w[1] ** 2,
                     -0.5 * np.sin(q[0] + q[1]) - 0.1 * w[1]])

def G(x):
    c = np.cos(x[1])
    return np.array([[1.0 / (2.0 + c), 0.0], [0.0, 1.0 / (1.5 + 0.5 * c)]])

plant = anc.mechanical_plant(f, G, 2)
t0 = time.perf_counter()
plant.compiled()
print(time.perf_counter() - t0)
"""


def _startup(echo):
    """The first compiled 60 s paper run in a new process: with an empty cache (cold), and
    with the cache on disk; then a user's plant compiled with the package's cache warm."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = []
        for _ in range(2):
            t0 = time.perf_counter()
            res = subprocess.run([sys.executable, "-c", _STARTUP_SCRIPT], env=env,
                                 capture_output=True, text=True, check=True)
            first, with_import = map(float, res.stdout.strip().splitlines()[-1].split())
            out.append({"process_s": time.perf_counter() - t0, "first_result_s": first,
                        "with_import_s": with_import})
        res = subprocess.run([sys.executable, "-c", _USER_PLANT_SCRIPT], env=env,
                             capture_output=True, text=True, check=True)
        user_plant = float(res.stdout.strip().splitlines()[-1])
    st = {"cold_compile_s": out[0]["first_result_s"],
          "cold_with_import_s": out[0]["with_import_s"],
          "cached_first_result_s": out[1]["first_result_s"],
          "cold_process_s": out[0]["process_s"], "cached_process_s": out[1]["process_s"],
          "user_mechanical_plant_compile_s": user_plant}
    echo(f"\nstart-up: a new process with an empty cache reaches its first compiled 60 s paper "
         f"run in {st['cold_compile_s']:.1f} s after the import ({st['cold_with_import_s']:.1f} "
         f"s with it); a second process, with the cache on disk, in "
         f"{st['cached_first_result_s']:.2f} s; a user's 2-DOF mechanical plant compiles in "
         f"{user_plant:.2f} s")
    return st


def _report_cost(T, echo):
    """What the compiled run's progress reports (its Ctrl-C checks) cost: the 60 s paper
    run with them (as simulate runs it) and without (the engine called with no watch)."""
    from ..sim import engine
    from ..sim.progress import Watch, watching
    from ..studies.paper import paper_example
    ex = paper_example(T=T)
    p = engine.plan(ex.clsys)
    U = np.asarray(ex.inputs, dtype=float)

    def once(watched):
        t0 = time.perf_counter()
        with watching(Watch(ex.timepts[0], ex.timepts[-1], progress=False)
                      if watched else None, sigint=watched) as token:
            engine.run(p, ex.timepts, U, ex.X0, None, dict(ex.solver), None, token=token)
        return time.perf_counter() - t0

    once(True)
    walls = {False: [], True: []}
    for _ in range(7):                   # alternated, so that a drift in load hits both
        for watched in (False, True):
            walls[watched].append(once(watched))
    best = {w: min(v) for w, v in walls.items()}
    out = {"T": T, "without_reports_s": best[False], "with_reports_s": best[True],
           "overhead": best[True] / best[False] - 1.0}
    echo(f"\nprogress reports (where Ctrl-C stops a compiled run): the {T:g} s paper run "
         f"takes {best[True]:.4f} s with them, {best[False]:.4f} s without (best of 7): "
         f"{100 * out['overhead']:+.1f}%")
    return out


def solver_candidates(quick=False):
    """Solver settings the benchmark compares: a list of ``(label, settings)``.

    Stiff methods (BDF, Radau, LSODA) are left out: the loop is not stiff
    but switching, and without a Jacobian they estimate one by finite
    differences, one evaluation per state (266 here) per estimate.
    """
    rows = [("RK23 rtol 1e-3 atol 1e-6", {"method": "RK23", "rtol": 1e-3, "atol": 1e-6}),
            ("RK45 rtol 1e-3 atol 1e-6", {"method": "RK45", "rtol": 1e-3, "atol": 1e-6}),
            ("RK23 rtol 1e-2 atol 1e-5", {"method": "RK23", "rtol": 1e-2, "atol": 1e-5}),
            ("RK45 rtol 1e-4 atol 1e-7", {"method": "RK45", "rtol": 1e-4, "atol": 1e-7})]
    if not quick:
        rows += [("RK23 rtol 1e-4 atol 1e-7", {"method": "RK23", "rtol": 1e-4, "atol": 1e-7})]
    return rows


def _solver_study(T, candidates, reference):
    """Evaluations and accuracy of each candidate setting on the paper's example.

    Accuracy: the largest deviation of the plant state from a tight
    reference run, the RMS tracking error over the last third against the
    reference's, and the smallest psi, which the exact solution keeps >= 0.
    """
    from ..sim.fused import fused_closed_loop
    from ..sim.simulate import simulate
    from ..studies.paper import paper_example
    ex = paper_example(T=T)
    fused = fused_closed_loop(ex.plant, ex.ctrl)
    n = 2
    third = ex.timepts >= 2 * T / 3

    def run(solver):
        resp, info = simulate(fused, ex.timepts, ex.inputs, ex.X0, solver=solver)
        e = resp.states[:n] - ex.inputs[:n]
        return resp, info, float(np.sqrt(np.mean(np.sum(e[:, third] ** 2, 0))))

    ref, ref_info, ref_rms = run(reference)
    rows = []
    for name, solver in candidates:
        try:
            resp, info, rms = run(solver)
        except Exception as exc:       # a setting that fails is a result too
            rows.append({"setting": name, "error": str(exc)})
            continue
        rows.append({"setting": name, "rhs_evaluations": info["rhs_evaluations"],
                     "evals_per_sim_second": info["rhs_evaluations"] / T,
                     "wall_time_s": info["wall_time_s"], "engine": info["engine"],
                     "max_state_error": float(np.abs(resp.states[:n] - ref.states[:n]).max()),
                     "rms_last_third": rms,
                     "min_psi": float(ex.ctrl.psi(resp.states[n:]).min())})
    return {"T": T, "reference": dict(reference),
            "reference_evaluations": ref_info["rhs_evaluations"],
            "reference_rms_last_third": ref_rms, "reference_engine": ref_info["engine"],
            "reference_min_psi": float(ex.ctrl.psi(ref.states[n:]).min()), "rows": rows}


def _solver_section(quick, echo):
    from ..sim.simulate import DEFAULT_SOLVER
    reference = {"method": "RK45", "rtol": 1e-5, "atol": 1e-8}
    Ts = 2.0 if quick else 150.0
    study = _solver_study(Ts, solver_candidates(quick), reference)
    echo(f"\nsolver settings, paper example T = {Ts:g} s, against RK45 rtol 1e-5 atol 1e-8 "
         f"({study['reference_evaluations']} evals, rms(last third) "
         f"{study['reference_rms_last_third']:.4g}, min psi {study['reference_min_psi']:.3g}; "
         f"{study['reference_engine']} engine):")
    echo("  setting                      evals/sim-s  wall s  max|dx|   rms(last third)  min psi")
    for r in study["rows"]:
        if "error" in r:
            echo(f"  {r['setting']:28s} failed: {r['error'][:60]}")
            continue
        echo(f"  {r['setting']:28s} {r['evals_per_sim_second']:10.0f}  {r['wall_time_s']:6.2f}"
             f"  {r['max_state_error']:.2e}  {r['rms_last_third']:.4g}           "
             f"{r['min_psi']:.3g}")
    echo(f"  default: {dict(DEFAULT_SOLVER)}")
    return study


def _linear(A, B):
    """``f(x) = A x``, ``G(x) = B`` (closures numba compiles)."""
    def f(x):
        return A @ x

    def G(x):
        return B

    return f, G


def _scaling(ns, ks, number, repeat):
    """Right-hand-side cost for n states and k basis functions per network."""
    from ..bases import GaussianRBF
    from ..law.controller import NeuralSMCController
    from ..law.networks import Network
    from ..plants import control_affine_plant
    from ..sim.fused import fused_closed_loop
    rows = []
    for n in ns:
        A = -np.eye(n)
        B = np.eye(n) + 0.1 / n * (np.ones((n, n)) - np.eye(n))
        plant = control_affine_plant(*_linear(A, B), n, name="p")
        lower = np.where(np.eye(n) > 0, 0.5, -0.2 / n)
        upper = np.where(np.eye(n) > 0, 1.5, 0.2 / n)
        for k in ks:
            basis = GaussianRBF(np.linspace(-4, 4, k)[:, None], 8.0 / k, lower=[-4], upper=[4])
            f_nets = [Network(basis, [j], rate=1.0) for j in range(n)]
            G_nets = [[Network(basis, [j], theta0=np.full(k, B[j, m] / k), rate=1e-3)
                       for m in range(n)] for j in range(n)]
            ctrl = NeuralSMCController(plant, f_nets, G_nets, lower, upper, eps=0.5,
                                       pairing=list(range(n)), name="nsmc")
            fused = fused_closed_loop(plant, ctrl)
            rng = np.random.default_rng(n * 1000 + k)
            x = np.concatenate([rng.uniform(-1, 1, n), ctrl.initial_state()])
            u = rng.uniform(-1, 1, 2 * n)
            fused._update_params({})
            ts = _times(0.0, number)
            rows.append({"n": n, "k": k, "weights": ctrl.law.n_theta, "states": fused.nstates,
                         "fused_us": _median_us(lambda i: fused._rhs(ts[i], x, u), number,
                                                repeat),
                         "compiled_us": _compiled_rhs_us(fused, 0.0, x, u, number, repeat)})
    out = {"rows": rows}
    for key in ("fused_us", "compiled_us"):
        w = np.log([r["weights"] for r in rows])
        out[f"exponent_{key[:-3]}"] = float(np.polyfit(w, np.log([r[key] for r in rows]), 1)[0])
    return out


def _scaling_section(quick, number, repeat, echo):
    ns, ks = ((1, 2), (32, 128)) if quick else ((1, 2, 4, 8), (32, 128, 512))
    sc = _scaling(ns, ks, max(20, number // 10), repeat)
    echo("\nscaling, right-hand side, us/eval:")
    echo("  n    k   weights   fused (python-control)   compiled")
    for r in sc["rows"]:
        echo(f"  {r['n']:<3d}{r['k']:4d}  {r['weights']:8d}  {r['fused_us']:14.1f}"
             f"  {r['compiled_us']:16.2f}")
    echo(f"  fitted exponent of cost in weights: fused {sc['exponent_fused']:.2f}, "
         f"compiled {sc['exponent_compiled']:.2f}")
    return sc


def _memory(T):
    from ..sim.fused import fused_closed_loop
    from ..sim.simulate import simulate
    from ..studies.paper import paper_example
    ex = paper_example(T=T)
    fused = fused_closed_loop(ex.plant, ex.ctrl)
    out = {"T": T}
    for eng in ("python-control", "compiled"):
        tracemalloc.start()
        simulate(fused, ex.timepts, ex.inputs, ex.X0, solver=ex.solver, engine=eng)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        out[f"tracemalloc_peak_MiB_{eng}"] = peak / 2 ** 20
    out["max_rss_MiB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 10
    return out


def _memory_section(T, echo):
    m = _memory(T)
    echo(f"\nmemory: peak Python allocations of a {T:g} s fused run: python-control "
         f"{m['tracemalloc_peak_MiB_python-control']:.1f} MiB, compiled "
         f"{m['tracemalloc_peak_MiB_compiled']:.1f} MiB; process peak RSS "
         f"{m['max_rss_MiB']:.0f} MiB")
    return m


def _sweep(n_runs, T):
    from ..sim.sweep import grid, run_sweep
    from ..studies.paper_sweep import paper_scenario
    sets = grid(seed=list(range(n_runs)), T=[T], x0_spread=[0.1], plant_spread=[0.05])
    t0 = time.perf_counter()
    serial = run_sweep(paper_scenario, sets, executor="serial", progress=False)
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    pool = run_sweep(paper_scenario, sets, progress=False)
    t_pool = time.perf_counter() - t0
    engines = sorted({r.get("engine") for r in pool.rows})
    return {"runs": n_runs, "T": T, "x0_spread": 0.1, "plant_spread": 0.05,
            "serial_s": t_serial, "process_pool_s": t_pool, "ratio": t_pool / t_serial,
            "workers": os.cpu_count(), "identical": serial.to_json() == pool.to_json(),
            "failed": len(pool.failures), "engines": engines}


def _sweep_section(quick, echo):
    s = _sweep(8 if quick else 1000, 2.0 if quick else 60.0)
    echo(f"\nsweep of {s['runs']} paper runs (T = {s['T']:g} s, x0 and plant perturbed, "
         f"engine {', '.join(map(str, s['engines']))}): serial {s['serial_s']:.1f} s, process "
         f"pool ({s['workers']} workers) {s['process_pool_s']:.1f} s; identical results: "
         f"{s['identical']}; failed runs: {s['failed']}")
    return s


def run_benchmark(quick=False, echo=print, solvers=True, sweep=True, startup=True):
    """Run every measurement; returns a JSON-ready dict.

    ``quick`` shrinks every size (a smoke test); ``solvers``, ``sweep`` and
    ``startup`` False skip the solver study, the sweep and the start-up
    timing.
    """
    from ..studies.paper import paper_example
    number, repeat = (200, 3) if quick else (2000, 7)
    T = 2.0 if quick else 60.0
    res = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                       "scipy": scipy.__version__, "control": ct.__version__,
                       "cpus": os.cpu_count(), "platform": platform.platform()},
           "quick": bool(quick)}
    res["rhs_us"] = _rhs_section(paper_example(T=T), number, repeat, echo)
    res["paper_run"] = _paper_runs(T, "exact", echo) + _paper_runs(T, "smooth", echo)
    res["sampled"] = _sampled_run(T, 0.01, echo)
    res["reports"] = _report_cost(T, echo)
    if startup:
        res["startup"] = _startup(echo)
    if solvers:
        res["solvers"] = _solver_section(quick, echo)
    res["scaling"] = _scaling_section(quick, number, repeat, echo)
    res["memory"] = _memory_section(T, echo)
    if sweep:
        res["sweep"] = _sweep_section(quick, echo)
    return res


#: Markers around the generated performance table (docs/performance.md).
TABLE_START = _readme.start_marker("performance table")
TABLE_END = _readme.end_marker("performance table")


def _f(v, fmt):
    return "-" if v is None else format(v, fmt)


def performance_table(now, before=None):
    """The performance table (markdown, docs/performance.md) from two ``bench --json`` files.

    ``now``: this code's figures; ``before``: the same benchmark's figures
    of the code before the compiled kernel (their keys are a subset).
    """
    b = before or {}
    rb, rn = b.get("rhs_us", {}), now["rhs_us"]
    runs = {r["path"]: r for r in now["paper_run"] if r["sliding"] == "exact"}
    old = {("fused" if r["fused"] else "interconnect"): r for r in b.get("paper_run", [])
           if r.get("sliding") == "exact"}
    pc_ic = runs["ct.input_output_response, ct.interconnect"]
    pc_fu = runs["ct.input_output_response, fused_closed_loop"]
    cc_ic = runs["compiled engine, ct.interconnect"]
    cc_fu = runs["compiled engine, fused_closed_loop"]
    old_fused = old.get("fused", {}).get("wall_time_s")
    rows = [
        ("right-hand side through `ct.interconnect` (us)", rb.get("interconnect_us"),
         rn["interconnect_us"], ".1f"),
        ("right-hand side, `fused_closed_loop` (us)", rb.get("fused_us"), rn["fused_us"], ".1f"),
        ("right-hand side, compiled engine's loop (us)", None, rn["compiled_us"], ".2f"),
        ("the same closed loop in plain numpy, written by hand (us)", None,
         rn["numpy_by_hand_us"], ".1f"),
        ("python-control's interconnection alone, trivial blocks (us)",
         rb.get("interconnect_trivial_blocks_us"), rn["interconnect_trivial_blocks_us"], ".1f"),
        ("`solve_ivp` floor, RK23, trivial right-hand side (us)", rb.get("solve_ivp_floor_us"),
         rn["solve_ivp_floor_us"], ".1f"),
        ("`ct.interconnect` / plain numpy", None, rn["interconnect_over_numpy"], ".2f"),
        ("`fused_closed_loop` / `solve_ivp` floor", rb.get("fused_over_floor"),
         rn["fused_over_floor"], ".2f"),
        ("60 s paper run, `ct.input_output_response` on `ct.interconnect` (s)",
         old.get("interconnect", {}).get("wall_time_s"), pc_ic["wall_time_s"], ".2f"),
        ("60 s paper run, `ct.input_output_response` on `fused_closed_loop` (s)", old_fused,
         pc_fu["wall_time_s"], ".2f"),
        ("60 s paper run, compiled engine on `ct.interconnect` (s)", None,
         cc_ic["wall_time_s"], ".3f"),
        ("60 s paper run, compiled engine on `fused_closed_loop` (s)", None,
         cc_fu["wall_time_s"], ".3f"),
        ("compiled engine: microseconds per evaluation", None, cc_fu["us_per_evaluation"], ".2f"),
        ("compiled engine against `fused_closed_loop` of the same code (x)", None,
         pc_fu["wall_time_s"] / cc_fu["wall_time_s"], ".1f"),
        ("compiled engine against `fused_closed_loop` before (x)", None,
         None if old_fused is None else old_fused / cc_fu["wall_time_s"], ".1f"),
        ("60 s paper run: right-hand-side evaluations (python-control / compiled)", None,
         None, ""),
    ]
    out = ["| figure | before | now |", "|---|---|---|"]
    for label, vb, vn, fmt in rows:
        if label.startswith("60 s paper run: right-hand-side"):
            out.append(f"| {label} | {old.get('fused', {}).get('rhs_evaluations', '-')} | "
                       f"{pc_fu['rhs_evaluations']} / {cc_fu['rhs_evaluations']} |")
            continue
        out.append(f"| {label} | {_f(vb, fmt)} | {_f(vn, fmt)} |")
    sp = now.get("sampled")
    if sp:
        out.append(f"| {sp['T']:g} s sampled-data paper run at Ts = {1e3 * sp['Ts']:g} ms: "
                   f"python-control / compiled engine (s) | - | {sp['python-control_s']:.2f} / "
                   f"{sp['compiled_s']:.4f} |")
    st = now.get("startup")
    if st:
        out.append(f"| first compiled 60 s paper run in a new process: empty cache / cache on "
                   f"disk (s, after the import) | - | "
                   f"{st['cold_compile_s']:.1f} / {st['cached_first_result_s']:.2f} |")
        if "user_mechanical_plant_compile_s" in st:
            out.append(f"| a user's 2-DOF mechanical plant compiled, the package's cache warm "
                       f"(s) | - | {st['user_mechanical_plant_compile_s']:.2f} |")
    rp = now.get("reports")
    if rp:
        out.append(f"| 60 s paper run with its progress reports (Ctrl-C) / without (s) | - | "
                   f"{rp['with_reports_s']:.4f} / {rp['without_reports_s']:.4f} |")
    sw = now.get("sweep")
    if sw:
        out.append(f"| Monte Carlo sweep, {sw['runs']} paper runs of {sw['T']:g} s: serial / "
                   f"process pool (s) | - | {sw['serial_s']:.1f} / {sw['process_pool_s']:.1f} |")
    return "\n".join(out) + "\n"


def update_readme(readme, now, before=None):
    """``readme``'s text with the performance table between the markers replaced."""
    _readme.check_markers(readme, "performance table")
    return _readme.replace_block(readme, "performance table", performance_table(now, before))


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m adaptive_nn_control bench")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--quick", action="store_true", help="small sizes (smoke test)")
    parser.add_argument("--no-solvers", action="store_true", help="skip the solver study")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep timing")
    parser.add_argument("--no-startup", action="store_true",
                        help="skip the start-up timing (cold compile, cached start)")
    parser.add_argument("--table", action="store_true",
                        help="measure nothing: write the performance table (docs/performance.md) "
                             "and the README's headline from docs/results/")
    args = parser.parse_args(argv)
    if args.table:
        files = _readme.update(".")            # the table, and the README's headline from it
        print(f"wrote the generated blocks of {', '.join(files)}")
        return 0
    if args.json:                                # before the benchmark's minutes, not after
        check_output_file(args.json, "--json")
    res = run_benchmark(quick=args.quick, solvers=not args.no_solvers,
                        sweep=not args.no_sweep, startup=not args.no_startup)
    if args.json:
        atomic_write_text(args.json, json.dumps(res, indent=2, default=float))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":                       # pragma: no cover
    sys.exit(main())
