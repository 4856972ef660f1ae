"""The benchmark runs and reports every figure (issue 5); it asserts no timings."""

import json
import math

from adaptive_nn_control.studies.bench import main, run_benchmark


def _numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _numbers(v)
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield obj


def test_quick_benchmark_reports_every_figure(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    res = json.loads(out.read_text())
    rhs = res["rhs_us"]
    for key in ("interconnect_us", "fused_us", "interconnect_trivial_blocks_us",
                "solve_ivp_floor_us", "solve_ivp_floor_rk45_us", "fused_over_floor"):
        assert rhs[key] > 0, key
    assert {r["sliding"] for r in res["paper_run"]} == {"exact", "smooth"}
    for r in res["paper_run"]:
        assert r["rhs_evaluations"] > 0 and r["evals_per_sim_second"] > 0
    assert all("error" not in r for r in res["solvers"]["rows"])
    assert len(res["scaling"]["rows"]) == 4
    assert math.isfinite(res["scaling"]["exponent_all"])
    assert res["memory"]["tracemalloc_peak_MiB"] > 0
    assert res["sweep"]["identical"] is True
    assert all(math.isfinite(v) for v in _numbers(res))
    for words in ("through ct.interconnect", "fused_closed_loop", "solve_ivp floor",
                  "evals/sim-s", "fitted exponent", "peak", "sweep of"):
        assert words in printed


def test_benchmark_parts_can_be_skipped():
    res = run_benchmark(quick=True, echo=lambda *a: None, solvers=False, sweep=False)
    assert "solvers" not in res and "sweep" not in res and "scaling" in res
