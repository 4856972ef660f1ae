"""The performance table of docs/performance.md, from the benchmark's JSON files.

:func:`performance_table` renders it from two ``bench --json`` results (this
code's figures and those of the code before the compiled kernel);
:func:`update_readme` writes it between its markers (:data:`TABLE_START`,
:data:`TABLE_END`). ``python -m adaptive_nn_control readme`` (and ``bench
--table``) render it from the committed files in ``docs/results/``.
"""

from . import blocks as _blocks

__all__ = ["TABLE_START", "TABLE_END", "performance_table", "update_readme"]

#: Markers around the generated performance table (docs/performance.md).
TABLE_START = _blocks.start_marker("performance table")
TABLE_END = _blocks.end_marker("performance table")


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
        if "cold_one_core_compile_s" in st:
            out.append(f"| the same, empty cache, compiled on one core (`ANC_PARALLEL_COMPILE=0`"
                       f"; s) | - | {st['cold_one_core_compile_s']:.1f} |")
        if "user_mechanical_plant_compile_s" in st:
            out.append(f"| a user's 2-DOF mechanical plant compiled, the package's cache warm "
                       f"(s) | - | {st['user_mechanical_plant_compile_s']:.2f} |")
    rp = now.get("reports")
    if rp:
        out.append(f"| 60 s paper run with its progress reports (Ctrl-C) / without (s) | - | "
                   f"{rp['with_reports_s']:.4f} / {rp['without_reports_s']:.4f} |")
    for row in now.get("loops", ()):
        cs = "falls back" if row["compiled_s"] is None else f"{row['compiled_s']:.3f}"
        more = "over " if row.get("python_control_stopped") else ""
        out.append(f"| {row['loop']}: python-control / compiled engine (s) | - | "
                   f"{more}{row['python_control_s']:.2f} / {cs} |")
    sw = now.get("sweep")
    if sw:
        out.append(f"| Monte Carlo sweep, {sw['runs']} paper runs of {sw['T']:g} s: serial / "
                   f"process pool (s) | - | {sw['serial_s']:.1f} / {sw['process_pool_s']:.1f} |")
    return "\n".join(out) + "\n"


def update_readme(readme, now, before=None):
    """``readme``'s text with the performance table between the markers replaced."""
    _blocks.check_markers(readme, "performance table")
    return _blocks.replace_block(readme, "performance table", performance_table(now, before))
