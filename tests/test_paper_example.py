"""The paper's example with its default settings: the acceptance criteria of the issue."""

import json
import subprocess
import sys

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.studies.reproduce import reproduce


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    summary = reproduce(out=str(out), quiet=True)
    return out, summary


def test_writes_figures_and_summary(full_run):
    out, summary = full_run
    for name in ("fig1_tracking.png", "fig2_w3_approximation.png", "summary.json"):
        assert (out / name).stat().st_size > 0
    on_disk = json.loads((out / "summary.json").read_text())
    for key in ("rms_error_first_10s", "rms_error_last_third", "w3_max_error_initial",
                "w3_max_error_final", "rhs_evaluations", "wall_time_s", "solver"):
        assert key in on_disk
    assert on_disk["solver"]["method"] and "rtol" in on_disk["solver"]


def test_learning_shows_in_the_tracking_error(full_run):
    _, s = full_run
    assert s["success"]
    assert s["rms_error_last_third"] <= 0.05
    assert s["rms_error_last_third"] <= s["rms_error_first_10s"] / 3


def test_w3_is_learned_from_a_poor_start(full_run):
    _, s = full_run
    # the prior is genuinely poor: about twice the truth's variation on [-3, 3]
    xg = np.linspace(-3, 3, 601)
    variation = np.ptp(anc.paper_plant().truth["w3"](xg))
    assert s["w3_max_error_initial"] >= 0.02
    assert s["w3_max_error_initial"] >= 1.5 * variation
    assert s["w3_max_error_final"] <= 0.5 * s["w3_max_error_initial"]


def test_cli_no_arguments_writes_into_out(tmp_path):
    r = subprocess.run([sys.executable, "-m", "adaptive_nn_control", "reproduce", "--T", "2"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "summary.json").exists()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["final_time_s"] == 2.0 and summary["rhs_evaluations"] > 0


def test_example_object_has_what_input_output_response_needs():
    ex = anc.paper_example(T=1.0)
    assert ex.inputs.shape == (ex.clsys.ninputs, ex.timepts.size)
    assert ex.X0.shape == (ex.clsys.nstates,)
    np.testing.assert_allclose(ex.X0[:2], [0.5, -0.5])
    xd, xd_dot = anc.paper_reference(ex.timepts)
    np.testing.assert_allclose(ex.inputs, np.vstack([xd, xd_dot]))
    assert set(ex.truth) == {"w1x", "w1z", "w2", "w3", "w4x", "w4z", "w5", "w6"}
    # the priors are poor approximations, inside the bounds
    L, U = anc.paper_bounds()
    _, G_hat = ex.ctrl.estimates([1.0, -1.0])
    assert np.all((G_hat >= L) & (G_hat <= U))
    assert ex.ctrl.pairing == (1, 0)
