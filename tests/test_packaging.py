"""What a user sees on install: a BSD-3-Clause LICENSE shipped in the wheel, declared in
pyproject as an SPDX expression (the table form is deprecated by setuptools)."""

import pathlib
import re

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
