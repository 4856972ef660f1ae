"""Benchmark: ``python -m adaptive_nn_control bench [--json FILE] [--quick]``.

Prints, and writes as JSON, the figures that decide how fast the method
runs (medians of repeats, all measured in one run on this machine):

- ``rhs_us``: microseconds per closed-loop right-hand-side evaluation of
  the paper's example, through ``ct.interconnect`` and fused
  (:func:`fused_closed_loop`); python-control's own cost of the same
  interconnection with trivial blocks of the same sizes; and the floor,
  scipy's ``solve_ivp`` overhead per evaluation with a trivial right-hand
  side of the same state size;
- ``paper_run``: evaluations per simulated second and wall time of the
  60 s paper run, paper-exact and smooth, with the documented solver;
- ``solvers``: evaluations and accuracy of candidate solver settings
  against a tight reference (how :data:`DEFAULT_SOLVER` was chosen);
- ``scaling``: cost per evaluation for n in {1, 2, 4, 8} and k in
  {32, 128, 512} basis functions per network, with the fitted exponent of
  cost against the number of weights;
- ``memory``: peak Python allocations of a run, and the process's peak RSS;
- ``sweep``: 8 runs one after another against the default process pool.

The benchmark measures; it asserts nothing. Timed tests are flaky on shared
machines, so targets are checked by reading these figures.
"""

import argparse
import json
import os
import platform
import resource
import sys
import time
import tracemalloc

import control as ct
import numpy as np
import scipy
from scipy.integrate import solve_ivp

__all__ = ["run_benchmark", "main"]


def _median_us(fun, number, repeat):
    """Median over ``repeat`` batches of ``number`` calls, in microseconds per call.

    ``fun(i)`` gets the call's index: callers use it to vary the time
    argument, so that no evaluation is a repeat of the previous one (the
    controller reuses an evaluation whose arguments match bit for bit, as
    they do within one python-control step, and a benchmark must not
    measure that cache).
    """
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for i in range(number):
            fun(i)
        times.append((time.perf_counter() - t0) / number * 1e6)
    return float(np.median(times))


def _times(t, number):
    """Distinct time arguments for ``number`` calls."""
    return t + 1e-9 * np.arange(number)


def _representative_point(ex, t_end=5.0):
    """A closed-loop state after ``t_end`` s of learning, and the inputs there."""
    from ..sim.simulate import simulate
    k = int(np.searchsorted(ex.timepts, t_end))
    resp, _ = simulate(ex.clsys, ex.timepts[:k + 1], ex.inputs[:, :k + 1], ex.X0,
                       solver=ex.solver)
    # plain ndarrays, as the solver passes them (resp.states is a NamedSignal,
    # whose slicing alone costs more than the law)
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


def _floor_us(nstates, solver, repeat):
    """solve_ivp's own cost per evaluation with a trivial right-hand side."""
    count = [0]

    def rhs(t, y):
        count[0] += 1
        return -y

    kw = {k: v for k, v in solver.items() if k != "method"}
    if np.ndim(kw.get("atol", 0)) and np.size(kw["atol"]) != nstates:
        kw["atol"] = float(np.min(kw["atol"]))
    out = []
    for _ in range(repeat):
        count[0] = 0
        t0 = time.perf_counter()
        solve_ivp(rhs, (0.0, 400.0), np.ones(nstates), method=solver.get("method", "RK45"),
                  **kw)
        out.append((time.perf_counter() - t0) / count[0] * 1e6)
    return float(np.median(out)), count[0]


def _scaling(ns, ks, number, repeat):
    """Fused right-hand-side cost for n states and k basis functions per network."""
    from ..bases import GaussianRBF
    from ..law.controller import NeuralSMCController
    from ..sim.fused import fused_closed_loop
    from ..law.networks import Network
    from ..plants import control_affine_plant
    rows = []
    for n in ns:
        A = -np.eye(n)
        B = np.eye(n) + 0.1 / n * (np.ones((n, n)) - np.eye(n))
        plant = control_affine_plant(lambda x, A=A: A @ x, lambda x, B=B: B, n, name="p")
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
            us = _median_us(lambda i: fused._rhs(ts[i], x, u), number, repeat)
            rows.append({"n": n, "k": k, "weights": ctrl.law.n_theta,
                         "states": fused.nstates, "rhs_us": us})
    w = np.log([r["weights"] for r in rows])
    c = np.log([r["rhs_us"] for r in rows])
    slope = float(np.polyfit(w, c, 1)[0])
    # the marginal exponent, over the largest sizes, where fixed costs no longer dominate
    big = [r for r in rows if r["weights"] >= np.median([q["weights"] for q in rows])]
    slope_big = float(np.polyfit(np.log([r["weights"] for r in big]),
                                 np.log([r["rhs_us"] for r in big]), 1)[0])
    return {"rows": rows, "exponent_all": slope, "exponent_large": slope_big}


def _paper_run(ex, sliding, fused):
    from ..sim.fused import fused_closed_loop
    from ..sim.simulate import simulate
    sys_ = ex.clsys
    X0 = ex.X0
    if fused:
        sys_ = fused_closed_loop(ex.plant, ex.ctrl)
    resp, info = simulate(sys_, ex.timepts, ex.inputs, X0, solver=ex.solver)
    T = float(ex.timepts[-1])
    e = resp.states[:2] - ex.inputs[:2]
    third = ex.timepts >= 2 * T / 3
    return {"sliding": sliding, "fused": fused, "T": T,
            "rhs_evaluations": info["rhs_evaluations"],
            "evals_per_sim_second": info["rhs_evaluations"] / T,
            "wall_time_s": info["wall_time_s"],
            "rms_error_last_third": float(np.sqrt(np.mean(np.sum(e[:, third] ** 2, 0))))}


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
        rows += [("RK23 rtol 1e-4 atol 1e-7", {"method": "RK23", "rtol": 1e-4, "atol": 1e-7}),
                 ("DOP853 rtol 1e-3 atol 1e-6", {"method": "DOP853", "rtol": 1e-3,
                                                 "atol": 1e-6})]
    return rows


def _solver_study(T, candidates, reference):
    """Evaluations and accuracy of each candidate setting on the paper's example.

    Accuracy: the largest deviation of the plant state from a tight
    reference run, the RMS tracking error over the last third against the
    reference's, and the smallest psi, which the exact solution keeps >= 0
    (a solver that drives it negative has misintegrated the small states).
    """
    from .paper import paper_example
    from ..sim.fused import fused_closed_loop
    from ..sim.simulate import simulate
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
                     "wall_time_s": info["wall_time_s"],
                     "max_state_error": float(np.abs(resp.states[:n] - ref.states[:n]).max()),
                     "rms_last_third": rms,
                     "min_psi": float(ex.ctrl.psi(resp.states[n:]).min())})
    return {"T": T, "reference": dict(reference),
            "reference_evaluations": ref_info["rhs_evaluations"],
            "reference_rms_last_third": ref_rms,
            "reference_min_psi": float(ex.ctrl.psi(ref.states[n:]).min()), "rows": rows}


def _memory(T):
    from .paper import paper_example
    from ..sim.fused import fused_closed_loop
    from ..sim.simulate import simulate
    ex = paper_example(T=T)
    fused = fused_closed_loop(ex.plant, ex.ctrl)
    tracemalloc.start()
    simulate(fused, ex.timepts, ex.inputs, ex.X0, solver=ex.solver)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {"T": T, "tracemalloc_peak_MiB": peak / 2 ** 20,
            "max_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 10}


def _sweep(n_runs, T):
    try:
        from ..sim.sweep import grid, run_sweep
        from .paper_sweep import paper_scenario
    except ImportError:                       # pragma: no cover - older trees
        return {"skipped": "no sweep module"}
    sets = grid(seed=list(range(n_runs)), T=[T])
    t0 = time.perf_counter()
    serial = run_sweep(paper_scenario, sets, executor="serial", progress=False)
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    pool = run_sweep(paper_scenario, sets, progress=False)
    t_pool = time.perf_counter() - t0
    same = serial.to_json() == pool.to_json()
    return {"runs": n_runs, "T": T, "serial_s": t_serial, "process_pool_s": t_pool,
            "ratio": t_pool / t_serial, "workers": os.cpu_count(), "identical": same}


def run_benchmark(quick=False, echo=print, solvers=True, sweep=True):
    """Run every measurement; returns a JSON-ready dict.

    ``quick`` shrinks every size (a smoke test); ``solvers=False`` and
    ``sweep=False`` skip the solver study and the sweep timing.
    """
    from .paper import paper_example
    from ..sim.fused import fused_closed_loop
    number, repeat = (200, 3) if quick else (2000, 7)
    T = 2.0 if quick else 60.0
    res = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                       "scipy": scipy.__version__, "control": ct.__version__,
                       "cpus": os.cpu_count(), "platform": platform.platform()},
           "quick": bool(quick)}

    ex = paper_example(T=T)
    t, x, u = _representative_point(ex, t_end=min(5.0, T / 2))
    fused = fused_closed_loop(ex.plant, ex.ctrl)
    ex.clsys._update_params({})
    fused._update_params({})
    trivial = _trivial_interconnect(ex.clsys)
    trivial._update_params({})
    floor, _ = _floor_us(ex.clsys.nstates, ex.solver, repeat)
    floor45, _ = _floor_us(ex.clsys.nstates, {"method": "RK45", "rtol": 1e-3, "atol": 1e-6},
                           repeat)
    ts = _times(t, number)
    rhs = {"interconnect_us": _median_us(lambda i: ex.clsys._rhs(ts[i], x, u), number, repeat),
           "fused_us": _median_us(lambda i: fused._rhs(ts[i], x, u), number, repeat),
           "interconnect_trivial_blocks_us":
               _median_us(lambda i: trivial._rhs(ts[i], x, u), number, repeat),
           "solve_ivp_floor_us": floor,
           "solve_ivp_floor_method": ex.solver["method"],
           "solve_ivp_floor_rk45_us": floor45,
           "nstates": ex.clsys.nstates}
    rhs["fused_over_floor"] = rhs["fused_us"] / floor
    res["rhs_us"] = rhs
    echo(f"right-hand side (paper example, {rhs['nstates']} states), median us/eval:")
    echo(f"  through ct.interconnect        {rhs['interconnect_us']:9.1f}")
    echo(f"  fused_closed_loop              {rhs['fused_us']:9.1f}   "
         f"({rhs['fused_over_floor']:.2f}x the solve_ivp floor)")
    echo(f"  ct.interconnect, trivial blocks{rhs['interconnect_trivial_blocks_us']:9.1f}   "
         "(python-control's own cost)")
    echo(f"  solve_ivp floor (trivial rhs)  {floor:9.1f}   ({ex.solver['method']}, the default; "
         f"RK45: {floor45:.1f})")

    runs = []
    for sliding in ("exact", "smooth"):
        exs = ex if sliding == "exact" else paper_example(T=T, sliding="smooth")
        runs.append(_paper_run(exs, sliding, fused=False))
    runs.append(_paper_run(ex, "exact", fused=True))
    res["paper_run"] = runs
    echo(f"\npaper run, T = {T:g} s, solver {ex.solver}:")
    echo("  sliding  block         evals  evals/sim-s  wall s  rms(last third)")
    for r in runs:
        echo(f"  {r['sliding']:7s}  {'fused' if r['fused'] else 'interconnect':12s}"
             f"{r['rhs_evaluations']:7d}  {r['evals_per_sim_second']:11.0f}"
             f"  {r['wall_time_s']:6.2f}  {r['rms_error_last_third']:.4g}")

    if solvers:
        _solver_section(res, quick, echo)
    _scaling_section(res, quick, number, repeat, echo)
    _memory_section(res, T, echo)
    if sweep:
        _sweep_section(res, quick, echo)
    return res


def _solver_section(res, quick, echo):
    from ..sim.simulate import DEFAULT_SOLVER
    # the paper-exact sliding term switches with sgn(s): a high-order method at
    # tight tolerances crawls through every switch (DOP853 at rtol 1e-8 needs
    # about 500,000 evaluations per simulated second), so the reference is RK45
    # at rtol 1e-5. psi drifts below 0 under RK45 at rtol 1e-3 only after about
    # 100 s, so the study runs 150 s.
    reference = {"method": "RK45", "rtol": 1e-5, "atol": 1e-8}
    Ts = 2.0 if quick else 150.0
    study = _solver_study(Ts, solver_candidates(quick), reference)
    res["solvers"] = study
    echo(f"\nsolver settings, paper example T = {Ts:g} s, against RK45 rtol 1e-5 atol 1e-8 "
         f"({study['reference_evaluations']} evals, rms(last third) "
         f"{study['reference_rms_last_third']:.4g}, min psi {study['reference_min_psi']:.3g}):")
    echo("  setting                      evals/sim-s  wall s  max|dx|   rms(last third)  min psi")
    for r in study["rows"]:
        if "error" in r:
            echo(f"  {r['setting']:28s} failed: {r['error'][:60]}")
            continue
        echo(f"  {r['setting']:28s} {r['evals_per_sim_second']:10.0f}  {r['wall_time_s']:6.1f}"
             f"  {r['max_state_error']:.2e}  {r['rms_last_third']:.4g}           "
             f"{r['min_psi']:.3g}")
    echo(f"  default: {DEFAULT_SOLVER}")



def _scaling_section(res, quick, number, repeat, echo):
    ns, ks = ((1, 2), (32, 128)) if quick else ((1, 2, 4, 8), (32, 128, 512))
    sc = _scaling(ns, ks, max(20, number // 10), repeat)
    res["scaling"] = sc
    echo("\nscaling, fused right-hand side, us/eval:")
    echo("  n    k   weights   us/eval")
    for r in sc["rows"]:
        echo(f"  {r['n']:<3d}{r['k']:4d}  {r['weights']:8d}  {r['rhs_us']:8.1f}")
    echo(f"  fitted exponent of cost in weights: {sc['exponent_all']:.2f} over all sizes, "
         f"{sc['exponent_large']:.2f} over the larger half")



def _memory_section(res, T, echo):
    res["memory"] = _memory(T)
    echo(f"\nmemory: peak Python allocations of a {T:g} s fused run "
         f"{res['memory']['tracemalloc_peak_MiB']:.1f} MiB; process peak RSS "
         f"{res['memory']['max_rss_MiB']:.0f} MiB")



def _sweep_section(res, quick, echo):
    res["sweep"] = _sweep(2 if quick else 8, 1.0 if quick else 10.0)
    if "ratio" in res["sweep"]:
        s = res["sweep"]
        echo(f"\nsweep of {s['runs']} paper runs (T = {s['T']:g} s): serial {s['serial_s']:.1f} s, "
             f"process pool ({s['workers']} workers) {s['process_pool_s']:.1f} s, "
             f"ratio {s['ratio']:.2f}; identical results: {s['identical']}")


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m adaptive_nn_control bench")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--quick", action="store_true", help="small sizes (smoke test)")
    parser.add_argument("--no-solvers", action="store_true", help="skip the solver study")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep timing")
    args = parser.parse_args(argv)
    res = run_benchmark(quick=args.quick, solvers=not args.no_solvers,
                        sweep=not args.no_sweep)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2, default=float)
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":                       # pragma: no cover
    sys.exit(main())
