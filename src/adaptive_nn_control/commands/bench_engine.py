"""The benchmark's measurements of the closed loop itself (``bench``'s first figures).

- ``rhs_us``: the cost of one closed-loop right-hand side of the paper's
  example on every path (``ct.interconnect``, :func:`fused_closed_loop`, the
  compiled engine's loop, a hand-written numpy version, python-control's own
  interconnection cost, scipy's ``solve_ivp`` floor);
- ``paper_run``: the 60 s paper run on every path; ``sampled``: the same
  example sampled at ``Ts``;
- ``startup``: the engine's cold compile and cached start, in new processes;
- ``reports``: what the compiled run's progress reports (its Ctrl-C checks) cost.

The helpers :func:`_median_us`, :func:`_times` and :func:`_compiled_rhs_us`
are shared with :mod:`~adaptive_nn_control.commands.bench_scaling`.
"""

import os
import subprocess
import sys
import tempfile
import time

import control as ct
import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from .._numba import as_structs
from ..sim.loop import rhs as loop_rhs

__all__ = ["numpy_closed_loop"]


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
    L, F, S, P, W = as_structs(L, law.feature_map, law.spec, Pk,
                               loop.loop_work(L, law.feature_map, law.spec))
    fn = p.compiled.callback
    law_fn = loop.pointers(L, F, S, P, fn, W)[1]
    return _timed_loop(_loop_calls, (L, F, S, P, fn, W, law_fn, t, X), number * 10, repeat)


@njit
def _loop_calls(L, F, S, P, fn, W, law, t, X, N):
    """N evaluations of the loop, as the engine makes them (the law through its pointer)."""
    dX = np.empty(X.shape[0])
    for i in range(N):
        loop_rhs(L, F, S, P, fn, W, t + 1e-9 * i, X, dX, law)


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


def _first_run(env):
    """The startup script in a new process: its times (s)."""
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", _STARTUP_SCRIPT], env=env,
                         capture_output=True, text=True, check=True)
    first, with_import = map(float, res.stdout.strip().splitlines()[-1].split())
    return {"process_s": time.perf_counter() - t0, "first_result_s": first,
            "with_import_s": with_import}


def _startup(echo):
    """The first compiled 60 s paper run in a new process: with an empty cache (cold), and
    with the cache on disk; cold again with the integrator compiled in this process, not in
    a helper on the second core; then a user's plant compiled with the package's cache warm."""
    from ..sim._parallel_compile import ENV
    base = {k: v for k, v in os.environ.items() if k != ENV}
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as alone:
        env = dict(base, NUMBA_CACHE_DIR=cache)
        out = [_first_run(env), _first_run(env),
               _first_run(dict(base, NUMBA_CACHE_DIR=alone, **{ENV: "0"}))]
        res = subprocess.run([sys.executable, "-c", _USER_PLANT_SCRIPT], env=env,
                             capture_output=True, text=True, check=True)
        user_plant = float(res.stdout.strip().splitlines()[-1])
    st = {"cold_compile_s": out[0]["first_result_s"],
          "cold_with_import_s": out[0]["with_import_s"],
          "cached_first_result_s": out[1]["first_result_s"],
          "cold_one_core_compile_s": out[2]["first_result_s"],
          "cold_process_s": out[0]["process_s"], "cached_process_s": out[1]["process_s"],
          "user_mechanical_plant_compile_s": user_plant}
    echo(f"\nstart-up: a new process with an empty cache reaches its first compiled 60 s paper "
         f"run in {st['cold_compile_s']:.1f} s after the import ({st['cold_with_import_s']:.1f} "
         f"s with it; {st['cold_one_core_compile_s']:.1f} s compiling on one core, {ENV}=0); "
         f"a second process, with the cache on disk, in "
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
