"""The benchmark's measurements of what the cost depends on (``bench``'s later figures).

- ``solvers``: evaluations and accuracy of candidate solver settings against
  a tight reference (how :data:`DEFAULT_SOLVER` was chosen);
- ``scaling``: cost per evaluation against the number of states n and of
  basis functions k per network, with the fitted exponent;
- ``memory``: peak Python allocations of a run, and the process's peak RSS;
- ``sweep``: a Monte Carlo sweep of the paper's example, serial and on the
  default process pool, with a check that the two tables are identical.
"""

import os
import resource
import time
import tracemalloc

import numpy as np

from .._checks import flag
from .bench_engine import _compiled_rhs_us, _median_us, _times

__all__ = ["solver_candidates"]


def solver_candidates(quick=False):
    """Solver settings the benchmark compares: a list of ``(label, settings)``.

    Stiff methods (BDF, Radau, LSODA) are left out: the loop is not stiff
    but switching, and without a Jacobian they estimate one by finite
    differences, one evaluation per state (266 here) per estimate.
    """
    quick = flag(quick, "quick")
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
