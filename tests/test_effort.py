"""The effort-matched comparison: bookkeeping, the pool, and verdicts that unseen tunings confirm."""

import pathlib
import pickle
import re

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.evaluation.compare import run_one
from adaptive_nn_control.evaluation.pareto import TIE
from adaptive_nn_control.studies.setups.paper import paper_study

PAGE = pathlib.Path(__file__).parent.parent / "docs" / "comparisons.md"


def _page_example():
    """The comparisons page's effort-matched example on a plant of the user's own (run as written)."""
    text = PAGE.read_text()
    code = text.split("<!-- effort example -->", 1)[1]
    return re.search(r"```python\n(.*?)```", code, re.S).group(1)


@pytest.fixture(scope="module")
def own_study():
    scope = {}
    exec(compile(_page_example(), "docs/comparisons.md", "exec"), scope)
    return scope["study"], scope["table"]


@pytest.mark.slow
def test_page_example_runs_every_run(own_study):
    study, table = own_study
    levels = {s.label: s.sweep_levels for s in study.controllers}
    assert [(r["controller"], r["level"]) for r in table] == \
        [(c, lv) for c in levels for lv in levels[c]]
    assert all(r["success"] for r in table), [r["message"] for r in table]


def _check_at_unseen_tunings(study, table, scenario, effort, rival="lqr"):
    """What a reviewer does: run other tunings and compare them at equal effort.

    A rival's run inside the common effort range must not beat the subject's
    front (beyond a tie) where the verdict says the subject tracks better, and
    conversely. The unseen tunings are the geometric midpoints of the levels.
    """
    sc = study.scenario(scenario)
    t, inputs, x0 = study.setting(sc)
    fronts = table.fronts(sc.name, effort)
    [(_, _, cmp_, sentence)] = [v for v in table.verdict("neural", effort=effort)
                                if v[0] == scenario and v[1] == rival]
    assert cmp_.overlap is not None, sentence      # these fronts share a range
    lo, hi = cmp_.overlap
    checked = 0
    for label, other, claim in ((rival, "neural", "a better"), ("neural", rival, "b better")):
        spec = study.controller(label)
        for level in np.sqrt(np.array(spec.sweep_levels[:-1]) * spec.sweep_levels[1:]):
            rec = run_one(sc, spec, t, inputs, x0, 10 ** 6, level=float(level))
            assert rec["success"], rec["message"]
            e = rec[effort]
            if cmp_.outcome == claim and lo <= e <= hi:
                checked += 1
                assert rec["rms_error_last_third"] >= fronts[other].error_at(e) / TIE, \
                    (label, level, e, sentence)
    if cmp_.outcome in ("a better", "b better"):
        assert checked >= 1, sentence               # the claim met at least one unseen run
    else:
        assert cmp_.outcome in ("tie", "cross"), cmp_.outcome


@pytest.mark.slow
@pytest.mark.parametrize("effort", ["control_energy", "peak_control", "chattering_index"])
def test_the_verdict_holds_at_tunings_it_has_not_seen(own_study, effort):
    """On the comparisons page's plant outside the package."""
    study, table = own_study
    _check_at_unseen_tunings(study, table, "model-mismatch", effort)


@pytest.fixture(scope="module")
def paper_mismatch():
    st = paper_study()
    st.scenarios = [st.scenario("model-mismatch")]
    st.controllers = [st.controller("neural"), st.controller("lqr")]
    return st, anc.effort_sweep(st, max_workers=2)


@pytest.mark.slow
@pytest.mark.parametrize("effort", ["control_energy", "peak_control"])
def test_the_papers_verdict_holds_at_tunings_it_has_not_seen(paper_mismatch, effort):
    """On the paper's plant under model mismatch, the verdict the comparisons page reports."""
    study, table = paper_mismatch
    _check_at_unseen_tunings(study, table, "model-mismatch", effort)


def test_shared_runs_and_pool_equal_serial():
    """Controllers that never read the model run once per plant; the pool gives the same numbers."""
    st = paper_study(T=2.0, quick=True)
    st.controllers = [c for c in st.controllers if c.label in ("neural", "lqr")]
    st.scenarios = st.scenarios[:2]                     # truth-known, model-mismatch: one plant
    serial = anc.effort_sweep(st, executor="serial")
    pool = anc.effort_sweep(st, max_workers=2)
    keys = ("rms_error_last_third", "control_energy", "peak_control", "chattering_index")
    for a, b in zip(serial, pool):
        assert (a["scenario"], a["controller"], a["level"]) == \
            (b["scenario"], b["controller"], b["level"])
        assert [a[k] for k in keys] == [b[k] for k in keys]
    shared = [r for r in serial if r["shared_run"]]
    assert {r["controller"] for r in shared} == {"neural"}
    assert all(r["scenario"] == "model-mismatch" and r["shared_run"] == "truth-known"
               for r in shared)
    own = {(r["controller"], r["level"]): r for r in serial if r["scenario"] == "truth-known"}
    for r in shared:
        assert r["rms_error_last_third"] == own[("neural", r["level"])]["rms_error_last_third"]
    lqr = [r for r in serial if r["controller"] == "lqr"]
    assert len({r["rms_error_last_third"] for r in lqr}) == len(lqr)  # the model matters


def test_a_failed_run_is_a_record_and_the_rest_are_kept():
    st = paper_study(T=2.0, quick=True)
    st.scenarios = st.scenarios[:1]
    st.controllers = [c for c in st.controllers if c.label in ("neural", "lqr")]
    table = anc.effort_sweep(st, executor="serial", max_evaluations=50)
    assert not any(r["success"] for r in table)
    assert all("evaluation" in r["message"] and "at level" in r["message"] for r in table)
    assert all(len(f) == 0 for f in table.fronts("truth-known").values())
    ok = anc.effort_sweep(st, executor="serial")
    assert all(r["success"] for r in ok)


def test_studies_pickle_and_closures_are_refused_on_the_pool():
    st = paper_study(T=2.0, quick=True)
    assert pickle.loads(pickle.dumps(st)).name == "paper"
    bad = anc.Study("bad", st.scenarios[:1],
                    [anc.ControllerSpec("x", lambda sc, lv: None, levels=(1.0,))],
                    st.reference, st.x0, 1.0)
    with pytest.raises(TypeError, match="executor='serial'"):
        anc.effort_sweep(bad)


def case(id, make, exc, regex, arg):
    return pytest.param(make, exc, regex, arg, id=id)


def _sc():
    p = anc.paper_plant()
    return anc.Scenario("s", p, p)


def _spec(**kw):
    return anc.ControllerSpec("c", lambda sc, lv: None, **kw)


BAD = [
    case("levels-empty", lambda: _spec(levels=()), ValueError, r"levels: expected", "levels"),
    case("levels-no-1", lambda: _spec(levels=(0.5, 2.0)), ValueError, r"1 among them",
         "levels"),
    case("levels-negative", lambda: _spec(levels=(-1.0, 1.0)), ValueError, r"> 0", "levels"),
    case("levels-repeated", lambda: _spec(levels=(1.0, 1.0)), ValueError, r"distinct",
         "levels"),
    case("levels-string", lambda: _spec(levels="1"), TypeError, r"levels", "levels"),
    case("levels-nan", lambda: _spec(levels=(1.0, np.nan)), ValueError, r"levels", "levels"),
    case("knob", lambda: _spec(knob=3), TypeError, r"knob: expected a string", "knob"),
    case("uses_model", lambda: _spec(uses_model=1), TypeError, r"uses_model", "uses_model"),
    case("scenario-reference", lambda: anc.Scenario("s", anc.paper_plant(), None,
                                                    reference=3), TypeError, r"reference",
         "reference"),
    case("scenario-x0", lambda: anc.Scenario("s", anc.paper_plant(), None, x0=[1.0]),
         ValueError, r"x0: expected shape \(2,\)", "x0"),
    case("study-no-scenarios", lambda: anc.Study("s", [], [_spec(levels=(1.0,))],
                                                 anc.paper_reference, [0, 0], 1.0),
         ValueError, r"scenarios: expected at least one", "scenarios"),
    case("study-duplicate", lambda: anc.Study("s", [_sc(), _sc()], [_spec(levels=(1.0,))],
                                              anc.paper_reference, [0, 0], 1.0),
         ValueError, r"distinct names", "scenarios"),
    case("study-reference", lambda: anc.Study("s", [_sc()], [_spec(levels=(1.0,))], None,
                                              [0, 0], 1.0), TypeError, r"reference", "reference"),
    case("study-T", lambda: anc.Study("s", [_sc()], [_spec(levels=(1.0,))],
                                      anc.paper_reference, [0, 0], 0.0), ValueError, r"T",
         "T"),
    case("study-dt", lambda: anc.Study("s", [_sc()], [_spec(levels=(1.0,))],
                                       anc.paper_reference, [0, 0], 1.0, dt=2.0), ValueError,
         r"dt: expected a step smaller", "dt"),
    case("study-x0", lambda: anc.Study("s", [_sc()], [_spec(levels=(1.0,))],
                                       anc.paper_reference, [0, 0, 0], 1.0), ValueError,
         r"x0: expected shape \(2,\)", "x0"),
    case("study-type", lambda: anc.effort_sweep("paper"), TypeError, r"study: expected a Study",
         "study"),
    case("single-tuning-level", lambda: anc.ControllerSpec("c", lambda sc: None).make(None, 2.0),
         ValueError, r"single tuning", "level"),
    case("fronts-effort", lambda: anc.EffortTable().fronts("s", effort="energy"), ValueError,
         r"effort: expected one of", "effort"),
]


@pytest.mark.parametrize("make, exc, regex, arg", BAD)
def test_bad_input_gets_a_specific_message(make, exc, regex, arg):
    with pytest.raises(exc, match=regex) as info:
        make()
    assert arg in str(info.value)
