"""What a user sees on install: a BSD-3-Clause LICENSE shipped in the wheel, declared in
pyproject as an SPDX expression (the table form is deprecated by setuptools)."""

import pathlib
import tomllib

ROOT = pathlib.Path(__file__).parent.parent


def test_license_is_an_spdx_expression_and_its_file_ships():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    project = meta["project"]
    assert project["license"] == "BSD-3-Clause"            # a string, not {text = ...}
    assert project["license-files"] == ["LICENSE"]
    assert not any(c.startswith("License ::") for c in project.get("classifiers", []))
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    assert "Neither the name of the copyright holder" in text
    # setuptools reads the SPDX form from version 77 on
    assert any(r.replace(" ", "").startswith("setuptools>=") and
               int(r.split(">=")[1].split(".")[0]) >= 77
               for r in meta["build-system"]["requires"])
