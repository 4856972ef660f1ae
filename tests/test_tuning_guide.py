"""The tuning guide's worked example runs (fast mode) and its claim holds; the guide
shows the example's code itself, not a copy."""

import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).parent.parent
EXAMPLE = ROOT / "examples" / "tuning_worked_example.py"


def load():
    spec = importlib.util.spec_from_file_location("tuning_worked_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def check(nb):
    """The example's claim, from its numbers."""
    assert nb["rho"] < 1.0                                       # the M-matrix condition
    assert nb["good_rms_last_third"] < 0.2 * nb["good_rms_first_third"], nb
    assert nb["good_max_domain_excess"] == 0.0                   # stayed in the domain
    assert nb["bad_psi_end"] > 1.5 * nb["good_psi_end"], nb
    assert nb["bad_rms_last_third"] > nb["good_rms_last_third"], nb


def test_the_worked_example_runs_and_its_claim_holds(tmp_path):
    module = load()
    from adaptive_nn_control.commands.labs import claim_of
    assert claim_of(module.__doc__) == module.CLAIM
    nb = module.main(fast=True, out=tmp_path)
    check(nb)
    assert (tmp_path / "tuning_worked_example.png").exists()


def test_the_check_fails_on_contrary_numbers(tmp_path):
    nb = {"rho": 0.3, "good_rms_first_third": 0.2, "good_rms_last_third": 0.01,
          "good_max_domain_excess": 0.0, "good_psi_end": 1.0, "bad_psi_end": 1.8,
          "bad_rms_last_third": 0.02}
    check(nb)
    import pytest
    for bad in ({"rho": 1.2}, {"good_rms_last_third": 0.1}, {"bad_psi_end": 1.2},
                {"bad_rms_last_third": 0.005}, {"good_max_domain_excess": 0.3}):
        with pytest.raises(AssertionError):
            check({**nb, **bad})


def test_the_guide_includes_the_example_itself():
    text = (ROOT / "docs" / "tuning.md").read_text()
    assert "examples/tuning_worked_example.py" in text
    assert "literalinclude" in text
