"""The documentation holds to the package: every public name in the API reference, and
no file of the project pointing to notes outside it."""

import pathlib
import re

import adaptive_nn_control as anc

ROOT = pathlib.Path(__file__).parent.parent


def api_names():
    """The names the API reference documents: its autosummary entries and its constants."""
    text = (ROOT / "docs" / "api.rst").read_text()
    entries = set()
    for block in re.findall(r"\.\. autosummary::\n(?:   :.*\n)*\n((?:   \S.*\n)+)", text):
        entries |= {line.strip() for line in block.splitlines()}
    constants = set(re.findall(r"``([A-Z][A-Z0-9_]+)``", text))
    return entries, constants


def test_every_public_name_is_in_the_api_reference():
    entries, constants = api_names()
    public = set(anc.__all__)
    assert entries | constants == public, {"missing": sorted(public - entries - constants),
                                           "unknown": sorted((entries | constants) - public)}
    for name in constants:                    # constants are data, everything else documented
        obj = getattr(anc, name)
        assert not callable(obj) or isinstance(obj, dict), name


def test_no_file_of_the_project_points_outside_it():
    """Users never see the design notes the developers read: nothing may refer to them."""
    bad = []
    for path in ROOT.rglob("*"):
        if (not path.is_file() or any(part in {".venv", ".git", "out", "build"} or
                                      part.startswith(".") or part.endswith(".egg-info")
                                      or part in {"__pycache__", "generated"}
                                      for part in path.relative_to(ROOT).parts)
                or path.suffix not in {".py", ".md", ".rst", ".toml", ".txt", ".cfg", ""}):
            continue
        text = path.read_text(errors="ignore")
        if re.search(r"\.\./shared|shared/(design|paper)", text):
            bad.append(str(path.relative_to(ROOT)))
    assert not bad, bad
