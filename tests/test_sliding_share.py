"""The sliding mode's share of the control (issue 11, item 6): summary.json, the study, the lab.

The paper (section 4) says the sliding mode's share falls as the networks learn.
``reproduce`` writes the share per window into ``summary.json``; the study
(``studies/sliding_share.py``) and its lab look for the settings under which it
falls; ``docs/results/sliding_share.json`` is the study's committed full run.
Every assertion reads what the numbers show, never a number copied from a run.
"""

import copy
import importlib.util
import json
import pathlib
import pickle

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.evaluation import share as sh
from adaptive_nn_control.commands import sliding_share as share_command
from adaptive_nn_control.studies import sliding_share as ss
from adaptive_nn_control.commands.reproduce import reproduce, summarize

from conftest import bad_input_tests, case

ROOT = pathlib.Path(__file__).parent.parent
COMMITTED = ROOT / "docs" / "results" / "sliding_share.json"
LAB = ROOT / "examples" / "lab_sliding_share.py"

#: A short run: three windows, the last one shorter ([0, 10], (10, 20], (20, 25]).
T_SHORT = 25.0

#: Budget of one short run of the paper's example (it needs a few hundred per second).
BUDGET = 100_000


def _rms_norm(v):
    """RMS over the samples of the Euclidean norm over the rows, written out again."""
    return np.sqrt(np.mean(np.linalg.norm(v, axis=0) ** 2))


def _run(T=T_SHORT, **kw):
    ex = anc.paper_example(T=T, **kw)
    resp, info = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, solver=ex.solver,
                              max_evaluations=BUDGET)
    return ex, resp, info


def _rows(resp, prefix):
    labels = list(resp.output_labels)
    return np.asarray(resp.outputs)[[i for i, lab in enumerate(labels)
                                     if lab.startswith(prefix + "[")]]


@pytest.fixture(scope="module")
def short_run():
    return _run()


@pytest.fixture(scope="module")
def summary_on_disk(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    reproduce(out=str(out), T=T_SHORT, quiet=True)
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def lab_fast(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("lab_sliding_share", LAB)
    lab = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lab)
    out = tmp_path_factory.mktemp("lab")
    return lab, lab.main(fast=True, out=str(out)), out


# -- summary.json carries the share per window ----------------------------------------

def test_summary_json_carries_the_share_per_window(summary_on_disk):
    share = summary_on_disk["sliding_share"]
    windows = share["windows"]
    # windows of 10 s from 0, the last one ending at the final time
    assert windows[0]["start"] == 0.0
    assert windows[-1]["end"] == summary_on_disk["final_time_s"] == T_SHORT
    assert len(windows) == int(np.ceil(T_SHORT / sh.WINDOW))
    for a, b in zip(windows[:-1], windows[1:]):
        assert a["end"] == b["start"] == a["start"] + sh.WINDOW
    assert share["last_third"]["start"] == pytest.approx(2.0 * T_SHORT / 3.0)
    assert share["last_third"]["end"] == T_SHORT
    for w in [*windows, share["last_third"]]:
        assert w["share"] == pytest.approx(w["rms_u_s"] / w["rms_u_ce"], rel=1e-12)
        assert w["rms_u_ce"] > 0 and w["rms_u_s"] >= 0
    assert share["trend"] == sh.trend(windows[0]["share"], share["last_third"]["share"])
    assert share["paper_claim_reproduced"] == (share["trend"] == "falls")
    assert share["definition"] == sh.DEFINITION


def test_summary_statement_says_whether_the_claim_is_reproduced(summary_on_disk):
    share = summary_on_disk["sliding_share"]
    text = share["statement"]
    assert sh.TREND_VERB[share["trend"]] in text
    assert ("is not reproduced" in text) == (share["trend"] != "falls")
    assert f"{share['windows'][0]['share']:.3g}" in text
    assert f"{share['last_third']['share']:.3g}" in text


def test_the_shares_agree_with_a_recomputation_from_a_response(short_run, summary_on_disk):
    ex, resp, info = short_run
    t = resp.time
    u_ce, u_s = _rows(resp, "u_ce"), _rows(resp, "u_s")
    edges = [0.0, 10.0, 20.0, T_SHORT]
    fresh = summarize(ex, resp, info)["sliding_share"]
    for i, w in enumerate(fresh["windows"]):
        mask = (t >= edges[i]) & (t <= edges[i + 1]) if i == 0 else \
            (t > edges[i]) & (t <= edges[i + 1])
        expect = _rms_norm(u_s[:, mask]) / _rms_norm(u_ce[:, mask])
        assert w["share"] == pytest.approx(expect, rel=1e-12)
        # reproduce ran the same example: its summary.json holds the same shares
        assert summary_on_disk["sliding_share"]["windows"][i]["share"] == \
            pytest.approx(expect, rel=1e-9)
    third = t >= 2.0 * T_SHORT / 3.0
    assert fresh["last_third"]["share"] == pytest.approx(
        _rms_norm(u_s[:, third]) / _rms_norm(u_ce[:, third]), rel=1e-12)


def test_the_control_is_exactly_the_two_parts(short_run):
    """The definition rests on u* = u_ce + u_s (no actuator limit in the paper's example)."""
    ex, resp, _ = short_run
    u = np.asarray(resp.outputs)[[ex.clsys.output_index[lab] for lab in ex.ctrl.control_labels]]
    u_ce, u_s = _rows(resp, "u_ce"), _rows(resp, "u_s")
    np.testing.assert_allclose(u, u_ce + u_s, rtol=1e-12, atol=1e-12 * np.abs(u).max())
    assert np.abs(u_s).max() > 0                       # the sliding term does act


def test_no_diagnostics_no_share():
    ex = anc.paper_example(T=1.0, diagnostics=False)
    resp, info = anc.simulate(ex.clsys, ex.timepts, ex.inputs, ex.X0, max_evaluations=BUDGET)
    assert summarize(ex, resp, info)["sliding_share"] is None


# -- the measure on made-up signals ---------------------------------------------------

def test_window_masks_cover_every_sample_once():
    for T in (0.5, 10.0, 25.0, 60.0):
        t = np.linspace(0.0, T, int(round(T / 0.01)) + 1)
        parts = sh.window_masks(t)
        count = np.sum([m for _, _, m in parts], axis=0)
        assert np.all(count == 1), T
        assert parts[-1][1] == T and parts[0][0] == 0.0
        assert len(parts) == max(1, int(np.ceil(T / sh.WINDOW - 1e-9)))


def test_a_sliding_term_that_decays_falls_and_one_that_grows_grows():
    t = np.linspace(0.0, 30.0, 3001)
    u_ce = np.vstack([np.full_like(t, 3.0), np.full_like(t, 4.0)])       # |u_ce| = 5
    decay = u_ce * np.exp(-t / 10.0)
    assert sh.share_by_window(t, u_ce, decay)["trend"] == "falls"
    assert sh.share_by_window(t, u_ce, u_ce * (1.0 + t / 10.0))["trend"] == "grows"
    steady = sh.share_by_window(t, u_ce, 0.5 * u_ce)
    assert steady["trend"] == "flat"
    for w in steady["windows"]:
        assert w["share"] == pytest.approx(0.5, rel=1e-12)


def test_a_zero_certainty_equivalent_control_gives_no_share_and_no_nan():
    t = np.linspace(0.0, 20.0, 201)
    res = sh.share_by_window(t, np.zeros((2, t.size)), np.ones((2, t.size)))
    assert all(w["share"] is None for w in res["windows"])
    assert res["trend"] == "undefined" and "undefined" in res["statement"]
    json.dumps(res, allow_nan=False)


def test_trend_band():
    band = sh.FLAT_BAND
    assert sh.trend(1.0, 1.0 - 2 * band) == "falls"
    assert sh.trend(1.0, 1.0 + 2 * band) == "grows"
    assert sh.trend(1.0, 1.0 - band / 2) == sh.trend(1.0, 1.0 + band / 2) == "flat"
    assert sh.trend(None, 1.0) == sh.trend(1.0, None) == "undefined"


def test_the_caller_arrays_are_not_changed():
    t = np.linspace(0.0, 20.0, 201)
    u_ce = np.ones((2, t.size))
    u_s = 0.1 * np.ones((2, t.size))
    before = [a.copy() for a in (t, u_ce, u_s)]
    sh.share_by_window(t, u_ce, u_s)
    for a, b in zip((t, u_ce, u_s), before):
        np.testing.assert_array_equal(a, b)


def test_cases_pickle():
    assert pickle.loads(pickle.dumps(ss.CASES)) == ss.CASES


# -- the lab's fast mode: its claim from its own numbers --------------------------------

def test_lab_claim_is_its_docstring_first_paragraph(lab_fast):
    lab, _, _ = lab_fast
    assert lab.CLAIM.startswith("Claim: ")
    from adaptive_nn_control.commands.labs import claim_of
    assert lab.CLAIM == "Claim: " + claim_of(lab.__doc__)


def test_lab_fast_mode_holds_its_claim(lab_fast):
    lab, res, out = lab_fast
    assert list(out.glob("*.png"))
    json.dumps(res, allow_nan=False)
    assert res["fast"] is True and {c["key"] for c in res["cases"]} == set(ss.FAST_CASES)
    assert all(res["checks"].values()), res["checks"]
    cases = {c["key"]: c for c in res["cases"]}
    assert all(c["success"] for c in cases.values())

    def first_last(key, field):
        c = cases[key]
        return c["windows"][0][field], c["last_third"][field]

    # the paper's law: the share grows, with psi, although the networks' need shrinks
    s0, s3 = first_last("default", "share")
    assert s3 > (1 + ss.FLAT_BAND) * s0
    p0, p3 = first_last("default", "psi_g")
    assert p3 / p0 >= s3 / s0                          # psi grows at least as much ...
    t0, t3 = first_last("default", "tanh_g")
    assert t3 < t0                                     # ... while tanh leaves saturation
    n0, n3 = first_last("default", "needed_share")
    assert n3 < n0
    # psi held fixed, eps wide: the share falls, as tanh leaves saturation
    f0, f3 = first_last("fixed, eps=20", "share")
    assert f3 < (1 - ss.FLAT_BAND) * f0
    assert first_last("fixed, eps=20", "psi_g")[0] == pytest.approx(
        first_last("fixed, eps=20", "psi_g")[1], rel=1e-9)
    t0, t3 = first_last("fixed, eps=20", "tanh_g")
    assert t3 < t0
    # and it falls because the networks learn: frozen, it does not fall
    z0, z3 = first_last("fixed, eps=20, frozen", "share")
    assert z3 >= (1 - ss.FLAT_BAND) * z0
    assert cases["fixed, eps=20, frozen"]["control_of"] == "fixed, eps=20"


# -- the committed result and the page's text ----------------------------------------

@pytest.fixture(scope="module")
def committed():
    return json.loads(COMMITTED.read_text())


def test_committed_result_is_a_full_run_with_what_the_markdown_needs(committed):
    assert committed["fast"] is False and committed["T"] == 60.0
    assert [c["key"] for c in committed["cases"]] == [c.key for c in ss.CASES]
    fields = {"share", "rms_u_s", "rms_u_ce", "needed_share", "psi_g", "psi_g_target",
              "tanh_g", "multiplier_fraction", "start", "end"}
    for c in committed["cases"]:
        assert c["success"], c["key"]
        for w in [*c["windows"], c["last_third"]]:
            assert fields <= set(w), c["key"]
        assert c["trend"] == sh.trend(c["windows"][0]["share"], c["last_third"]["share"])
        assert c["key"] in committed[c["trend"]]
        assert {"f", "g"} <= set(c["leak_time_s"])
    for key in ("definition", "paper_claim", "flat_band", "grows", "falls", "flat"):
        assert key in committed


def test_the_committed_full_run_holds_the_lab_claim(committed, lab_fast):
    lab, _, _ = lab_fast
    checks = lab.check_claim(committed)
    assert all(checks.values()), checks


#: The paper-exact law switches with sgn(s), and the solver's step decisions at rtol
#: 1e-3 flip with the last bit of any number, so a run's shares move in the sixth
#: digit when anything changes those bits: another CPU (the C library picks its exp
#: and tanh by the CPU's vector units), another numpy or numba. The committed shares
#: are held to a fresh run within SPREAD_MULTIPLE times the spread that perturbing X0
#: by a few parts in 10^12 produces, measured here, in the same run of the test.
#: Measured on one machine: those perturbations moved the shares by up to 5e-6;
#: glibc's non-FMA exp and tanh (GLIBC_TUNABLES) by up to 7e-7, three CPUs (AVX2,
#: AVX-512, generic) by up to 7e-7 (see docs/performance.md).
SPREAD_MULTIPLE = 10
PERTURBATIONS = (1e-12, -1e-12, 2e-12, -2e-12)


def _shares(T, d=0.0):
    ex, resp, info = _run(T=T, x0=(0.5 * (1 + d), -0.5 * (1 - d)))
    share = summarize(ex, resp, info)["sliding_share"]
    return np.array([w["share"] for w in share["windows"]] + [share["last_third"]["share"]]), \
        share["trend"]


def test_committed_result_is_what_the_code_computes_now(committed):
    """The page's numbers stay in step: the default case run again gives the same shares,
    within a tolerance measured from the run's own sensitivity to its last bits."""
    default = next(c for c in committed["cases"] if c["key"] == "default")
    want = np.array([w["share"] for w in default["windows"]] + [default["last_third"]["share"]])
    fresh, trend = _shares(committed["T"])
    spread = np.max([np.abs(_shares(committed["T"], d)[0] - fresh) for d in PERTURBATIONS], axis=0)
    tol = SPREAD_MULTIPLE * spread + 1e-12 * np.abs(want)
    assert np.all(np.abs(fresh - want) <= tol), (fresh - want, tol)
    assert trend == default["trend"]


def test_markdown_says_what_the_committed_numbers_show(committed):
    text = ss.sliding_share_markdown(committed)
    default = next(c for c in committed["cases"] if c["key"] == "default")
    verdict = "**reproduced**" if default["trend"] == "falls" else "**not reproduced**"
    assert verdict in text
    for w in default["windows"]:
        assert f"{w['share']:.3f} in [{w['start']:g}, {w['end']:g}] s" in text
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == len(committed["cases"])
    for c in committed["cases"]:
        assert f"| `{c['key']}` |" in text and f"| {c['trend']} |" in text


def test_markdown_follows_the_numbers_not_a_script(committed):
    """Flip the default's trend in a copy: the verdict flips with it (the original is kept)."""
    flipped = copy.deepcopy(committed)
    default = next(c for c in flipped["cases"] if c["key"] == "default")
    default["trend"] = "falls" if default["trend"] != "falls" else "grows"
    before = json.dumps(flipped, sort_keys=True)
    a, b = ss.sliding_share_markdown(committed), ss.sliding_share_markdown(flipped)
    assert ("**reproduced**" in a) != ("**reproduced**" in b)
    assert json.dumps(flipped, sort_keys=True) == before


def test_update_readme_replaces_only_the_text_between_the_markers(committed):
    start, end = share_command.README_START, share_command.README_END
    readme = f"before\n{start}\nold text\n{end}\nafter\n"
    new = share_command.update_readme(readme, committed)
    assert new.startswith("before\n" + share_command.README_START + "\n")
    assert new.endswith(share_command.README_END + "\nafter\n")
    assert "old text" not in new and ss.sliding_share_markdown(committed) in new


def test_command_writes_the_json(tmp_path, monkeypatch):
    """``--json`` writes what run_study returns (the study replaced by a stub: the command only)."""
    stub = {"cases": [], "stub": True}
    monkeypatch.setattr(share_command, "run_study", lambda fast: {**stub, "fast": fast})
    path = tmp_path / "share.json"
    assert share_command.main(["--fast", "--json", str(path)]) == 0
    assert json.loads(path.read_text()) == {**stub, "fast": True}


# -- bad input: a specific message naming the argument ---------------------------------

VE, TE = ValueError, TypeError
_T = np.linspace(0.0, 20.0, 201)
_U = np.ones((2, _T.size))

CASES = [
    case("share-t-decreasing", lambda: sh.share_by_window(_T[::-1], _U, _U), VE,
         r"^t: expected increasing times; received", "t"),
    case("share-t-2d", lambda: sh.share_by_window(_U, _U, _U), VE,
         r"^t: expected a 1-D array of at least 2 increasing times; received shape", "t"),
    case("share-t-one-sample", lambda: sh.share_by_window([0.0], _U[:, :1], _U[:, :1]), VE,
         r"^t: expected a 1-D array of at least 2", "t"),
    case("share-t-strings", lambda: sh.share_by_window(["a", "b"], _U[:, :2], _U[:, :2]), TE,
         r"^t: expected a 1-D array of increasing times; received", "t"),
    case("share-t-nan", lambda: sh.share_by_window(np.r_[_T[:-1], np.nan], _U, _U), VE,
         r"^t: expected finite values", "t"),
    case("share-u_ce-1d", lambda: sh.share_by_window(_T, _U[0], _U), VE,
         r"^u_ce: expected shape \(n, 201\) .*received shape \(201,\)", "u_ce"),
    case("share-u_ce-transposed", lambda: sh.share_by_window(_T, _U.T, _U), VE,
         r"^u_ce: expected shape \(n, 201\)", "u_ce"),
    case("share-u_s-other-shape", lambda: sh.share_by_window(_T, _U, _U[:1]), VE,
         r"^u_s: expected the shape of u_ce \(2, 201\); received shape \(1, 201\)", "u_s"),
    case("share-u_s-nan", lambda: sh.share_by_window(_T, _U, np.full_like(_U, np.nan)), VE,
         r"^u_s: expected finite values", "u_s"),
    case("share-u_s-None", lambda: sh.share_by_window(_T, _U, None), TE,
         r"^u_s: expected an \(n, len\(t\)\) array of numbers; received None", "u_s"),
    case("share-width-0", lambda: sh.share_by_window(_T, _U, _U, width=0), VE,
         r"^width: expected a window width in s > 0; received 0", "width"),
    case("share-width-string", lambda: sh.share_by_window(_T, _U, _U, width="10"), TE,
         r"^width: expected a window width in s > 0; received '10'", "width"),
    case("Case-eps-0", lambda: ss.Case("k", "w", eps=0.0), VE,
         r"^eps: expected None or a number > 0; received 0.0", "eps"),
    case("Case-sigma-negative", lambda: ss.Case("k", "w", sigma=-1.0), VE,
         r"^sigma: expected None or a number >= 0; received -1.0", "sigma"),
    case("Case-gamma-scale-None", lambda: ss.Case("k", "w", gamma_psi_scale=None), TE,
         r"^gamma_psi_scale: expected a number >= 0; received None", "gamma_psi_scale"),
    case("Case-gamma-all-string", lambda: ss.Case("k", "w", gamma_psi_all="10"), TE,
         r"^gamma_psi_all: expected None or a number >= 0; received '10'", "gamma_psi_all"),
    case("Case-sliding-unknown", lambda: ss.Case("k", "w", sliding="fast"), VE,
         r"^sliding: expected 'exact' or 'smooth'; received 'fast'", "sliding"),
    case("Case-frozen-string", lambda: ss.Case("k", "w", frozen="yes"), TE,
         r"^frozen: expected True or False; received 'yes'", "frozen"),
    case("Case-key-empty", lambda: ss.Case("", "w"), TE,
         r"^key: expected a non-empty string; received ''", "key"),
    case("run_study-fast-string", lambda: ss.run_study(fast="yes"), TE,
         r"^fast: expected True or False; received 'yes'", "fast"),
    case("run_study-echo-not-callable", lambda: ss.run_study(echo=3), TE,
         r"^echo: expected a callable \(e.g. print\) or None; received 3", "echo"),
    case("run_study-T-one-window", lambda: ss.run_study(T=5.0), VE,
         r"^T: expected a final time above one window \(10 s\)", "T"),
    case("run_study-T-nan", lambda: ss.run_study(T=float("nan")), VE,
         r"^T: expected a final time in s", "T"),
    case("update_readme-no-markers", lambda: share_command.update_readme("# README\n", {}), VE,
         r"^readme: expected the markers", "readme"),
    case("main-json-in-missing-folder",
         lambda: share_command.main(["--json", "/nonexistent-folder-of-this-test/share.json"]), VE,
         r"^--json: expected a file in an existing folder", "--json"),
]


test_bad_input_gets_a_specific_message, \
    test_bad_input_never_escapes_from_numpy_or_scipy = bad_input_tests(CASES, __file__)
