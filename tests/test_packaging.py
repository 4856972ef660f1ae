"""What a user sees on install: a BSD-3-Clause LICENSE shipped in the wheel, declared in
pyproject as an SPDX expression (the table form is deprecated by setuptools)."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).parent.parent


def test_license_is_an_spdx_expression_and_its_file_ships():
    text = (ROOT / "pyproject.toml").read_text()     # read as text: tomllib needs 3.11
    assert re.search(r'^license = "BSD-3-Clause"$', text, re.M)   # not {text = ...}
    assert re.search(r'^license-files = \["LICENSE"\]$', text, re.M)
    assert "License ::" not in text
    lic = (ROOT / "LICENSE").read_text()
    assert lic.startswith("BSD 3-Clause License")
    assert "Neither the name of the copyright holder" in lic
    # setuptools reads the SPDX form from version 77 on
    need = re.search(r'^requires = \["setuptools>=(\d+)', text, re.M)
    assert need and int(need.group(1)) >= 77


@pytest.mark.slow
def test_an_editable_install_prints_no_setuptools_warning(tmp_path):
    """`make demo` installs the package editable: in a fresh environment that prints no
    deprecation warning (the SPDX license) and no BuildBackendWarning (the src layout: a
    flat layout makes setuptools warn that folders of the working directory may shadow the
    package)."""
    import subprocess
    import sys
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = venv / ("Scripts" if sys.platform == "win32" else "bin") / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--disable-pip-version-check",
                        "-e", str(ROOT)], capture_output=True, text=True, timeout=600)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert not re.search(r"BuildBackendWarning|SetuptoolsDeprecationWarning|[Dd]eprecat", out), out
    assert (ROOT / "src" / "adaptive_nn_control" / "__init__.py").is_file()
    assert not (ROOT / "adaptive_nn_control").exists()         # the package lives in src/ only


def test_every_console_script_of_the_install_loads():
    """The console scripts point at functions that exist (they moved with the commands)."""
    import importlib.metadata as md
    scripts = [ep for ep in md.distribution("adaptive-nn-control").entry_points
               if ep.group == "console_scripts"]
    assert [ep.name for ep in scripts] == ["adaptive-nn-control"]
    for ep in scripts:
        assert callable(ep.load()), ep.value
