"""The paper's example with its default settings: the acceptance criteria of the issue."""

import json
import subprocess
import sys

import numpy as np
import pytest

import adaptive_nn_control as anc
from adaptive_nn_control.commands.reproduce import reproduce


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


@pytest.mark.slow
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


def test_paper_bounds_widen_outwards_whatever_the_sign_of_an_entry():
    """The margin moves each side away from the range: a negative entry's interval widens too."""
    rng = np.random.default_rng(20261215)
    xs = np.linspace(-8.0, 8.0, 1601)
    entries = ((0, 0, "w2"), (0, 1, "w3"), (1, 0, "w5"), (1, 1, "w6"))
    for _ in range(8):
        scale = rng.choice([-1.0, 1.0], size=(2, 2)) * rng.uniform(0.5, 2.0, size=(2, 2))
        plant = anc.paper_plant(G_scale=scale)
        for margin in (0.0, 0.2, (0.35, 0.1)):
            m_lo, m_hi = (margin, margin) if np.ndim(margin) == 0 else margin
            L, U = anc.paper_bounds(margin, plant=plant)
            for j, k, nm in entries:
                v = plant.truth[nm](xs)
                assert L[j, k] <= v.min() and U[j, k] >= v.max()          # contains the range
                assert np.isclose(v.min() - L[j, k], m_lo * abs(v.min()))  # outwards, by m |g|
                assert np.isclose(U[j, k] - v.max(), m_hi * abs(v.max()))
    # the paper's own entries are positive: the bounds are (1 - m) min and (1 + m) max
    L, U = anc.paper_bounds(0.2)
    for j, k, nm in entries:
        v = anc.paper_plant().truth[nm](xs)
        assert np.isclose(L[j, k], 0.8 * v.min()) and np.isclose(U[j, k], 1.2 * v.max())
