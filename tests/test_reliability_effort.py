"""Reliability of the effort-matched comparison (issue 11): an adversarial pass.

Rows as in ``test_reliability.py``: ``case(id, fn, exc, regex, arg)``; ``fn()`` must
raise ``exc`` with a message matching ``regex`` that names ``arg``, and from inside the
package, never from deep inside numpy, scipy or python-control. Behaviour tests follow:
fronts that compare, zero errors, what a caller hands over is not kept or changed, the
command's list of studies.
"""

import json
import pathlib
import shutil
import pickle

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.bases import HatBasis
from adaptive_nn_control.studies import setups
from adaptive_nn_control.commands.compare import compare_main

from conftest import bad_input_tests, case

VE, TE = ValueError, TypeError
BUDGET = 20_000


# -- a one-state study, with module-level builds so that it pickles ----------------

def _f(x):
    return -x


def _G(x):
    return np.eye(1)


PLANT = anc.control_affine_plant(_f, _G, n=1, name="plant")


def _net():
    return anc.Network(HatBasis(-2.0, 2.0, 5), inputs=0, rate=1.0)


def neural(sc, level):
    ctrl, _ = anc.create_neural_smc_iosystem(sc.plant, [[_net()]], None, [[0.5]], [[2.0]],
                                             c=2.0 * level, k=1.0 * level, name="neural")
    return ctrl


def lqr(sc, level):
    return anc.lqr_baseline(sc.model, Q=[10.0 * level ** 2], Qi=[10.0 * level ** 2], R=[1.0])


def scenario(**kw):
    return anc.Scenario("a", PLANT, PLANT, **kw)


def spec(label="neural", build=neural, **kw):
    return anc.ControllerSpec(label, build, levels=(0.5, 1.0, 2.0), **kw)


def study(**kw):
    args = dict(name="tiny", scenarios=[scenario()],
                controllers=[spec(uses_model=False), spec("lqr", lqr)],
                reference=anc.Sinusoid([0.5], [1.0]), x0=[0.1], T=0.5)
    args.update(kw)
    return anc.Study(**args)


def _ref(xd, xd_dot=None):
    """A reference that returns the given values whatever the grid."""
    return lambda t: (xd(t), (xd if xd_dot is None else xd_dot)(t))


def _table():
    """A hand-made effort table: two controllers in scenario 'a' (no simulation)."""
    rows = []
    for label, scale in (("neural", 1.0), ("lqr", 2.0)):
        for lev in (0.5, 1.0, 2.0):
            rows.append({"study": "tiny", "scenario": "a", "controller": label, "level": lev,
                         "success": True, "control_energy": lev, "peak_control": lev,
                         "chattering_index": lev, "rms_error_last_third": scale / lev,
                         "iae": scale / lev, "shared_run": ""})
    return anc.EffortTable(rows)


def _smooth():
    ctrl, _ = anc.create_neural_smc_iosystem(PLANT, [[_net()]], None, [[0.5]], [[2.0]],
                                             sliding="smooth", name="neural")
    return ctrl


SMOOTH = _smooth()
PSI, UCE = np.ones((2, 5)), np.ones((1, 5))
A, B = anc.Front("a", [1.0, 2.0], [2.0, 1.0]), anc.Front("b", [1.0, 2.0], [3.0, 1.5])


CASES = [
    # Study: what it holds, and its references evaluated at construction
    case("study-description-int", lambda: study(description=3), TE,
         r"^description: expected a string; received int", "description"),
    case("study-extras-list", lambda: study(extras=[1]), TE,
         r"^extras: expected a dict; received list", "extras"),
    case("study-grid-too-large", lambda: study(T=1e9, dt=1e-6), VE,
         r"^dt: expected a grid of at most 1000000 points over T = 1e\+09 s", "dt"),
    case("study-reference-wrong-shape", lambda: study(
        reference=_ref(lambda t: np.zeros((2, t.size)))), VE,
         r"^reference: expected a pair \(xd, xd_dot\) of finite arrays of shape \(1, 51\) "
         r"each for scenario 'a'; received shapes \(2, 51\) and \(2, 51\)", "reference"),
    case("study-reference-nan", lambda: study(
        reference=_ref(lambda t: np.where(t > 0.25, np.nan, 0.0))), VE,
         r"^reference: expected .*; received a non-finite value at t = 0\.26 s", "reference"),
    case("study-reference-one-array", lambda: study(reference=lambda t: np.zeros(t.size)),
         VE, r"^reference: expected a pair .*; received ndarray", "reference"),
    case("study-reference-none", lambda: study(reference=lambda t: None), VE,
         r"^reference: expected a pair .*; received NoneType", "reference"),
    case("study-reference-three", lambda: study(reference=lambda t: (t, t, t)), VE,
         r"^reference: expected a pair .*; received tuple of length 3", "reference"),
    case("study-reference-raises", lambda: study(reference=lambda t: 1 / 0), VE,
         r"^reference: expected a pair .*; calling it on the grid raised ZeroDivisionError",
         "reference"),
    case("study-reference-complex", lambda: study(reference=_ref(lambda t: t + 1j)), TE,
         r"(?s)^reference: expected a pair .*\(complex numbers are not accepted\)",
         "reference"),
    case("study-reference-strings", lambda: study(reference=lambda t: ("a", "b")), TE,
         r"^reference: expected a pair .*\(a string is not converted\)", "reference"),
    case("study-scenario-own-reference", lambda: study(scenarios=[scenario(
        reference=_ref(lambda t: np.zeros((3, t.size))))]), VE,
         r"^reference: expected a pair .* for scenario 'a'; received shapes \(3, 51\)",
         "reference"),
    # ControllerSpec: a bool among the levels is a slip (numpy would make it 1.0)
    case("levels-bool-among-numbers", lambda: anc.ControllerSpec(
        "n", neural, levels=[True, 2.0]), TE,
         r"^levels: expected .*; received \[True, 2\.0\] \(a bool is not a number here\)",
         "levels"),
    case("front-effort-bool-among-numbers", lambda: anc.Front("a", [True, 2.0], [1.0, 0.5]),
         TE, r"^effort: expected .*\(a bool is not a number here\)", "effort"),
    # ControllerSpec.make
    case("make-level-string", lambda: spec().make(scenario(), "2"), TE,
         r"^level: expected a finite level > 0; received '2'", "level"),
    case("make-level-nan", lambda: spec().make(scenario(), np.nan), VE,
         r"^level: expected a finite level > 0; received nan", "level"),
    case("make-level-zero", lambda: spec().make(scenario(), 0.0), VE,
         r"^level: expected a finite level > 0; received 0\.0", "level"),
    case("make-level-bool", lambda: anc.ControllerSpec("c", lambda sc: None).make(
        scenario(), True), TE, r"^level: expected a finite level > 0; received True", "level"),
    case("make-scenario-none", lambda: spec().make(None, 1.0), TE,
         r"^scenario: expected a Scenario; received NoneType", "scenario"),
    # EffortTable
    case("fronts-unknown-scenario", lambda: _table().fronts("zz"), VE,
         r"^scenario: expected one of \['a'\]; received 'zz'", "scenario"),
    case("fronts-unknown-error", lambda: _table().fronts("a", error="bogus"), VE,
         r"^error: expected one of \['rms_error_last_third', .*\]; received 'bogus'", "error"),
    case("front-rows-unknown-scenario", lambda: _table().front_rows("zz"), VE,
         r"^scenario: expected one of \['a'\]; received 'zz'", "scenario"),
    case("verdict-unknown-subject", lambda: _table().verdict("zz"), VE,
         r"^subject: expected one of \['neural', 'lqr'\]; received 'zz'", "subject"),
    case("verdict-empty-table", lambda: anc.EffortTable().verdict("neural"), VE,
         r"^subject: expected one of \[\]; received 'neural'", "subject"),
    case("verdict-rivals-string", lambda: _table().verdict("neural", rivals="lqr"), TE,
         r"^rivals: expected None or a list of controller labels; received the string 'lqr'",
         "rivals"),
    case("verdict-rivals-unknown", lambda: _table().verdict("neural", rivals=["lqrr"]), VE,
         r"^rivals: expected one of \['neural', 'lqr'\]; received 'lqrr'", "rivals"),
    # effort_sweep: the budget is checked once, before any run
    case("sweep-max-evaluations-negative", lambda: anc.effort_sweep(
        study(), executor="serial", max_evaluations=-1), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1", "max_evaluations"),
    case("sweep-max-evaluations-bool", lambda: anc.effort_sweep(
        study(), executor="serial", max_evaluations=True), VE,
         r"^max_evaluations: expected 'auto', None or an integer >= 1", "max_evaluations"),
    # Front and compare_fronts
    case("front-label-none", lambda: anc.Front(None, [1.0], [1.0]), TE,
         r"^label: expected a non-empty string; received None", "label"),
    case("front-label-int", lambda: anc.Front(3, [1.0], [1.0]), TE,
         r"^label: expected a non-empty string; received 3", "label"),
    case("front-error-at-string", lambda: A.error_at("x"), TE,
         r"^effort: expected an effort or an array of efforts", "effort"),
    case("compare-num-zero", lambda: anc.compare_fronts(A, B, num=0), VE,
         r"^num: expected an integer >= 2 \(points of the grid\); received 0", "num"),
    case("compare-num-float", lambda: anc.compare_fronts(A, B, num=1.5), TE,
         r"^num: expected an integer >= 2", "num"),
    case("compare-num-bool", lambda: anc.compare_fronts(A, B, num=True), TE,
         r"^num: expected an integer >= 2 .*a bool is not a number", "num"),
    case("compare-tie-below-one", lambda: anc.compare_fronts(A, B, tie=0.5), VE,
         r"^tie: expected a finite ratio >= 1; received 0\.5", "tie"),
    case("compare-tie-nan", lambda: anc.compare_fronts(A, B, tie=np.nan), VE,
         r"^tie: expected a finite ratio >= 1; received nan", "tie"),
    case("compare-tie-string", lambda: anc.compare_fronts(A, B, tie="x"), TE,
         r"^tie: expected a finite ratio >= 1; received 'x'", "tie"),
    # smooth_residual
    case("residual-psi-wrong-size", lambda: anc.smooth_residual(SMOOTH, np.ones((3, 5)), UCE),
         VE, r"^psi: expected finite values of shape \(2, 5\) matching u_ce; received shape "
             r"\(3, 5\)", "psi"),
    case("residual-psi-string", lambda: anc.smooth_residual(SMOOTH, "a", UCE), TE,
         r"^psi: expected .*a string is not converted", "psi"),
    case("residual-u_ce-string", lambda: anc.smooth_residual(SMOOTH, PSI, "a"), TE,
         r"^u_ce: expected .*a string is not converted", "u_ce"),
    case("residual-u_ce-complex", lambda: anc.smooth_residual(SMOOTH, PSI, UCE + 1j), TE,
         r"^u_ce: expected .*complex numbers are not accepted", "u_ce"),
    case("residual-u_ce-bool", lambda: anc.smooth_residual(SMOOTH, PSI, UCE > 0), TE,
         r"^u_ce: expected .*a bool is not a number", "u_ce"),
    case("residual-u_ce-empty", lambda: anc.smooth_residual(
        SMOOTH, np.ones((2, 0)), np.ones((1, 0))), VE,
         r"^u_ce: expected finite values of shape \(1, T\), T >= 1; received shape \(1, 0\)",
         "u_ce"),
    case("residual-u_ce-3d", lambda: anc.smooth_residual(SMOOTH, PSI, np.ones((1, 5, 1))), VE,
         r"^u_ce: expected .*; received shape \(1, 5, 1\)", "u_ce"),
    case("residual-params-list", lambda: anc.smooth_residual(SMOOTH, PSI, UCE, params=[1]),
         TE, r"^params: expected a dict of overrides; received list", "params"),
    # Sinusoid
    case("sinusoid-t-string", lambda: anc.Sinusoid([1.0], [1.0])("a"), TE,
         r"^t: expected a time or a 1-D array of times", "t"),
    case("sinusoid-t-nan", lambda: anc.Sinusoid([1.0], [1.0])(np.array([0.0, np.nan])), VE,
         r"^t: expected finite values; received \[0\.0, nan\]", "t"),
    # the ready studies
    case("paper-study-quick-string", lambda: anc.paper_study(quick="yes"), TE,
         r"^quick: expected True or False; received 'yes'", "quick"),
    case("paper-study-quick-none", lambda: anc.paper_study(quick=None), TE,
         r"^quick: expected True or False; received None", "quick"),
    # the compare command
    case("compare-studies-string", lambda: compare_main(studies="paper", quiet=True), VE,
         r"^studies: expected a list of names from \[.*\]; received the string 'paper'",
         "studies"),
]


def test_the_table_is_large_and_distinct():
    ids = [p.id for p in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 40


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)


# -- behaviour -----------------------------------------------------------------------

def test_fronts_compare_by_identity_and_can_be_looked_up():
    """``front in fronts`` used to raise (== of two arrays); fronts are keys and members."""
    fronts = _table().fronts("a")
    same = anc.Front("neural", fronts["neural"].effort, fronts["neural"].error)
    assert fronts["neural"] in list(fronts.values())
    assert same not in list(fronts.values()) and same != fronts["neural"]
    assert len({fronts["neural"], fronts["lqr"], fronts["neural"]}) == 2
    cmp_ = anc.compare_fronts(fronts["neural"], fronts["lqr"])
    assert cmp_ == cmp_ and cmp_ in [cmp_]
    assert pickle.loads(pickle.dumps(cmp_)).outcome == cmp_.outcome


def test_a_front_at_zero_error_gives_a_verdict_without_nan():
    """A controller that tracks exactly (error 0) wins; two of them tie, never NaN."""
    exact = anc.Front("exact", [1.0, 2.0], [0.0, 0.0])
    other = anc.Front("other", [1.0, 2.0], [1.0, 0.5])
    both = anc.compare_fronts(exact, anc.Front("exact2", [1.0, 2.0], [0.0, 0.0]))
    assert both.outcome == "tie" and np.all(both.ratio == 1.0)
    assert "nan" not in both.describe()
    for a, b, winner in ((exact, other, "a better"), (other, exact, "b better")):
        cmp_ = anc.compare_fronts(a, b)
        assert cmp_.outcome == winner, cmp_
        assert not np.any(np.isnan(cmp_.ratio))
        text = cmp_.describe()
        assert "nan" not in text and "exact tracks infinitely better" in text, text


def test_a_zero_error_segment_puts_the_crossing_at_its_finite_end():
    a = anc.Front("a", [1.0, 2.0, 4.0], [2.0, 1.0, 0.0])
    b = anc.Front("b", [1.0, 4.0], [1.0, 0.5])
    cmp_ = anc.compare_fronts(a, b)
    assert cmp_.outcome == "cross"
    assert all(np.isfinite(c) and 1.0 <= c <= 4.0 for c in cmp_.crossings), cmp_.crossings


def test_a_spec_keeps_its_own_solver_and_the_records_their_own():
    solver = {"method": "RK45", "rtol": 1e-6}
    s = spec(solver=solver)
    solver["method"] = "BDF"
    assert s.solver == {"method": "RK45", "rtol": 1e-6}
    st = study(controllers=[s])
    table = anc.effort_sweep(st, executor="serial", max_evaluations=BUDGET)
    assert all(r["success"] for r in table), [r["message"] for r in table]
    table[0]["solver"]["method"] = "LSODA"
    assert s.solver["method"] == "RK45"


def test_setting_hands_out_a_copy_of_the_initial_state():
    x0 = np.array([0.1])
    st = study(x0=x0, scenarios=[scenario(), anc.Scenario("b", PLANT, PLANT, x0=[0.2])])
    for sc, want in zip(st.scenarios, (0.1, 0.2)):
        _, _, got = st.setting(sc)
        got[0] = 99.0
        assert st.setting(sc)[2][0] == want
    assert x0[0] == 0.1


def test_the_reference_check_at_construction_accepts_lists_and_scalars_per_row():
    """The check is not stricter than the runs need: (n, T) or flat n*T values, lists too."""
    st = study(reference=lambda t: (list(0.1 * t), np.zeros((1, t.size))))
    t, inputs, _ = st.setting(st.scenarios[0])
    assert inputs.shape == (2, t.size) and np.allclose(inputs[0], 0.1 * t)


def _tiny_study(quick=False, T=0.3):
    return study(T=T, controllers=[spec(uses_model=False)])


def test_compare_runs_a_study_named_twice_once(tmp_path, monkeypatch):
    monkeypatch.setitem(setups.STUDIES, "tiny", _tiny_study)
    out = compare_main(out=tmp_path / "o", studies=["tiny", "tiny"], quiet=True,
                       executor="serial")
    assert list(out["studies"]) == ["tiny"]
    assert out["studies"]["tiny"]["runs"] == 3       # three levels, one scenario
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["studies"] == ["tiny"]            # the record says what was run
    assert summary["run"]["arguments"]["studies"] == ["tiny"]


def test_a_front_from_zero_effort_interpolates_between_its_points():
    """log(0) has no line through it: the first segment is linear, not the far end's error."""
    a = anc.Front("a", [0.0, 1.0, 2.0], [2.0, 1.0, 0.5])
    inside = a.error_at([0.25, 0.5, 0.75])
    assert np.all((inside > 1.0) & (inside < 2.0)) and np.all(np.diff(inside) < 0)
    cmp_ = anc.compare_fronts(a, anc.Front("z", [0.0, 2.0], [3.0, 0.2]))
    assert np.all(np.isfinite(cmp_.ratio)) and cmp_.outcome == "cross"
    assert all(0.0 < c < 2.0 for c in cmp_.crossings), cmp_.crossings
    assert "nan" not in cmp_.describe()


# -- the readme command outside the project's folder -----------------------------------

def _readme_cli(folder, monkeypatch, capsys):
    from adaptive_nn_control.commands.cli import main
    monkeypatch.chdir(folder)
    status = main(["readme"])
    return status, capsys.readouterr().err


def test_readme_in_a_folder_without_readme_is_one_line(tmp_path, monkeypatch, capsys):
    status, err = _readme_cli(tmp_path, monkeypatch, capsys)
    assert status == 2 and err.count("\n") == 1, err
    assert "readme: expected the project's README.md" in err and "project's folder" in err


def test_readme_without_results_or_markers_leaves_the_files_as_they_were(tmp_path,
                                                                         monkeypatch, capsys):
    from adaptive_nn_control.commands.readme import FILES
    for rel in FILES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("my own notes\n")
    status, err = _readme_cli(tmp_path, monkeypatch, capsys)
    assert status == 2 and err.count("\n") == 1 and "root: expected the result file" in err
    results = pathlib.Path(__file__).parent.parent / "docs" / "results"
    shutil.copytree(results, tmp_path / "docs" / "results")
    status, err = _readme_cli(tmp_path, monkeypatch, capsys)
    assert status == 2 and err.count("\n") == 1 and "readme: expected the markers" in err, err
    assert all((tmp_path / rel).read_text() == "my own notes\n" for rel in FILES)


def test_readme_with_a_page_missing_names_it_and_writes_nothing(tmp_path, monkeypatch, capsys):
    """Every file is read before any is written: the README is not left half updated."""
    from adaptive_nn_control.commands.readme import FILES
    root = pathlib.Path(__file__).parent.parent
    shutil.copytree(root / "docs" / "results", tmp_path / "docs" / "results")
    for rel in FILES[:-1]:
        (tmp_path / rel).write_text((root / rel).read_text().replace("| figure |", "| x |"))
    before = {rel: (tmp_path / rel).read_text() for rel in FILES[:-1]}
    status, err = _readme_cli(tmp_path, monkeypatch, capsys)
    assert status == 2 and err.count("\n") == 1, err
    assert f"readme: expected the project's {FILES[-1]}" in err
    assert {rel: (tmp_path / rel).read_text() for rel in FILES[:-1]} == before


def test_effort_runs_json_is_strict_json_when_a_run_never_settles():
    """JSON has no inf or NaN: ``Infinity`` in effort_runs.json broke strict readers; null,
    as in a sweep's table."""
    table = _table()
    table[0]["settling_time"] = float("inf")
    table[1]["settling_time"] = np.float64("nan")

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    rows = json.loads(table.to_json(), parse_constant=refuse)
    assert rows[0]["settling_time"] is None and rows[1]["settling_time"] is None
    assert rows[2]["control_energy"] == table[2]["control_energy"]


def test_a_failing_bound_is_recorded_and_the_finished_runs_are_kept(monkeypatch):
    """guarantee() raising must not lose the study's sweep: the record says why instead."""
    from adaptive_nn_control.commands import compare as compare_command, readme

    def fails(study, T=None):
        raise RuntimeError("the smooth run went over its budget")

    monkeypatch.setattr(compare_command, "guarantee", fails)
    g = compare_command._guarantee_or_error(anc.paper_study(T=1.0, quick=True))
    assert g == {"error": "RuntimeError: the smooth run went over its budget"}
    record = {"studies": {"paper": {"description": "d", "T": 1.0, "controllers": {},
                                    "scenarios": {}, "guarantee": g, "distinct_runs": 0}}}
    text = readme.comparison_verdict_markdown(record)
    assert "Ultimate bound (30): not computed (RuntimeError: the smooth run" in text
