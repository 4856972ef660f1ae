"""Every example script runs from its command line.

The scripts that are not labs run in their fast mode and write their figures. The
labs run in their fast mode in tests/test_labs.py (in process, their claims asserted)
and as notebooks in tests/test_notebooks.py; here their command line is checked
(``--help``), and :func:`run_lab`, their entry point, on its own.
"""

import pathlib
import subprocess
import sys

import pytest

from adaptive_nn_control.commands import labs

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))
SCRIPTS = [p for p in EXAMPLES if not p.name.startswith("lab_")]
LABS = [p for p in EXAMPLES if p.name.startswith("lab_")]


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_example_runs_fast(script, tmp_path):
    r = subprocess.run([sys.executable, str(script), "--fast", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert list(tmp_path.glob("*.png")), r.stdout


@pytest.mark.parametrize("script", LABS, ids=lambda p: p.name)
def test_lab_command_line_says_its_claim(script):
    r = subprocess.run([sys.executable, str(script), "--help"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Claim:" in r.stdout and "--fast" in r.stdout and "--out" in r.stdout


def _echo(fast, out):
    return fast, out


def test_run_lab_is_strict_on_a_command_line_and_tolerant_in_a_host(monkeypatch):
    for var in (labs.FAST_ENV, labs.OUT_ENV):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.delitem(sys.modules, "ipykernel", raising=False)
    assert labs.run_lab(_echo, "d", []) == (False, "out/examples")
    assert labs.run_lab(_echo, "d", ["--fast", "--out", "x"]) == (True, "x")
    with pytest.raises(SystemExit):                   # a typo is an error on a command line
        labs.run_lab(_echo, "d", ["--fsat"])
    # a notebook's kernel or the gallery: their own arguments pass, the environment decides
    monkeypatch.setenv(labs.FAST_ENV, "1")
    monkeypatch.setenv(labs.OUT_ENV, "figs")
    assert labs.run_lab(_echo, "d", ["-f", "/tmp/kernel.json"]) == (True, "figs")
    monkeypatch.setenv(labs.FAST_ENV, "0")
    assert labs.run_lab(_echo, "d", ["-f", "k.json", "--out", "y"]) == (False, "y")
